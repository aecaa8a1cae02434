//! `quadsitl bench` from the outside: one short flight of each kind completes and reports its
//! figures. No timing threshold is asserted (machines are noisy; the figures go to the
//! README); instance 191 keeps the bench's children apart from other tests' ports.

use std::process::Command;

const EXE: &str = env!("CARGO_BIN_EXE_quadsitl");

#[test]
fn one_short_flight_of_each_kind_completes_and_reports_its_figures() {
    let out = Command::new(EXE)
        .args(["bench", "--runs", "1", "--hold-s", "2", "--instance", "191"])
        .output()
        .expect("run quadsitl bench");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{stdout}\nstderr:\n{stderr}",
        out.status
    );
    let line = |start: &str| {
        stdout
            .lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no line starting {start:?} in:\n{stdout}"))
    };
    let figure = |l: &str| -> f64 {
        let after = l.split_once("): ").map_or("", |(_, rest)| rest);
        let number = after.split_whitespace().next().unwrap_or("");
        number
            .parse()
            .unwrap_or_else(|_| panic!("no figure in {l:?}"))
    };
    let rtf = figure(line("real-time factor, two processes (median of 1): "));
    let cpu = figure(line(
        "CPU per simulated second, both processes (median of 1): ",
    ));
    assert!(rtf.is_finite() && rtf > 0.0, "{rtf}");
    assert!(cpu.is_finite() && cpu > 0.0, "{cpu}");
    // The total split by process: the median flight's plant and autopilot add up to it.
    let split = line("  split of the median flight (per simulated second): plant ");
    let ms: Vec<f64> = split
        .split(" ms")
        .filter_map(|s| s.rsplit(' ').next()?.parse().ok())
        .collect();
    let [plant, autopilot, total, bench] = ms[..] else {
        panic!("plant, autopilot, total and the bench's own in {split:?}");
    };
    assert!(plant > 0.0 && autopilot > 0.0 && bench >= 0.0, "{split}");
    assert!(
        (total - cpu).abs() < 1e-9,
        "{total} in the split, {cpu} above"
    );
    // Each printed to 0.01 ms: within two half-units of rounding.
    assert!((plant + autopilot - total).abs() <= 0.01 + 1e-9, "{split}");
    assert!(
        split.contains("; not counted: the bench's own process"),
        "{split}"
    );
    line("in process, the same flight (median of 1): real-time factor ");
    // The flight was flown through: the hold and the landing took simulated time.
    let sim_s: f64 = line("     1 ")
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("a simulated-seconds column");
    assert!(sim_s > 2.0, "{sim_s} simulated s");
}

/// `--airframe FILE` flies that airframe in both kinds of flight: the README's three-IMU
/// quad-x, made from quad-x's own file as the README makes it.
#[test]
fn the_bench_flies_the_airframe_it_is_given() {
    let quad = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/airframe/airframes/quad-x.toml"
    ))
    .expect("quad-x's file");
    assert!(
        quad.contains("\nimu_count = 1\n"),
        "quad-x says its IMU count"
    );
    let path = std::env::temp_dir().join(format!("quad-x-3imu-{}.toml", std::process::id()));
    std::fs::write(
        &path,
        quad.replace("\nimu_count = 1\n", "\nimu_count = 3\n"),
    )
    .unwrap();
    let out = Command::new(EXE)
        .args([
            "bench",
            "--runs",
            "1",
            "--hold-s",
            "2",
            "--instance",
            "192",
            "--airframe",
        ])
        .arg(&path)
        .output()
        .expect("run quadsitl bench");
    let _ = std::fs::remove_file(&path);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "exit {:?}\n{stdout}", out.status);
    let header = stdout.lines().next().unwrap_or("");
    assert!(header.contains("(3 IMUs)"), "{header}");
    assert!(
        stdout.contains("in process, the same flight (median of 1)"),
        "{stdout}"
    );
}

#[test]
fn bad_arguments_are_refused_with_exit_code_2() {
    for args in [
        &["bench", "--runs", "0"][..],
        &["bench", "--hold-s", "-1"],
        &["bench", "--hold-s", "nan"],
        &["bench", "--instance", "200"],
        &["bench", "--airframe", "/nonexistent/frame.toml"],
        &["bench", "--airframe", "octo-x"],
    ] {
        let out = Command::new(EXE).args(args).output().expect("run quadsitl");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("error"), "{args:?}: {stderr}");
    }
}
