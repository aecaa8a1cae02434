//! `quadsitl export-vectors` from the outside: the README's lines run as written; the vectors
//! replayed through the autopilot's controllers bit for bit and chained loop to loop; the C
//! rate controller of `examples/firmware-c/`, compiled with `cc -ffp-contract=off`, against
//! them; recording changes nothing the flight computes; each refusal is one line and exit
//! code 2.

mod common;
mod vector_replay;

use std::path::Path;
use std::process::Command;

use common::TempPath;
use common::cli::{readme_sh_lines, run_in};
use quadsitl::feed::NoFeed;
use quadsitl::vectors_cmd::{flight, record::Recorder};
use sim_plant::sensors::SensorPreset;
use vector_replay::{Bits, Row};
use workbench::vectors::{self, Header, Table};

/// The README's `export-vectors` lines, exactly as written there.
fn readme_lines() -> Vec<String> {
    readme_sh_lines("## The control engineer's workbench: test vectors")
}

/// A scratch directory for one test, removed on drop.
fn scratch(test: &str) -> TempPath {
    let p = TempPath::new(&format!("vectors-{test}"));
    std::fs::create_dir_all(p.path()).expect("scratch directory");
    p
}

/// Runs `line` in `dir`, requires success, and reads back the set it wrote to `out`.
fn export(dir: &Path, line: &str, out: &str) -> (Header, Vec<Table>) {
    let o = run_in(dir, line);
    assert!(
        o.status.success(),
        "{line}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    vectors::read(&dir.join(out)).unwrap_or_else(|e| panic!("{line}: {e}"))
}

fn table<'a>(tables: &'a [Table], name: &str) -> &'a Table {
    tables
        .iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no {name} table"))
}

#[test]
fn the_readme_lines_run_as_written_and_write_readable_sets() {
    let scratch = scratch("readme");
    let lines = readme_lines();
    assert!(!lines.is_empty());
    for line in &lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        let out = words
            .iter()
            .position(|w| *w == "--out")
            .and_then(|i| words.get(i + 1))
            .unwrap_or_else(|| panic!("{line}: names its --out"));
        let o = run_in(scratch.path(), line);
        assert!(
            o.status.success(),
            "{line}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (header, tables) =
            vectors::read(&scratch.path().join(out)).unwrap_or_else(|e| panic!("{line}: {e}"));
        assert_eq!(header.tables.len(), 4, "{line}");
        assert!(tables.iter().all(|t| !t.rows.is_empty()), "{line}");
        // The summary names every file; with --json as one document.
        let summary = String::from_utf8_lossy(&o.stdout);
        if line.contains("--json") {
            let doc: serde_json::Value =
                serde_json::from_str(&summary).unwrap_or_else(|e| panic!("{line}: {e}: {summary}"));
            let rows: Vec<u64> = doc["tables"]
                .as_array()
                .expect("tables")
                .iter()
                .map(|t| t["rows"].as_u64().expect("rows"))
                .collect();
            let want: Vec<u64> = tables.iter().map(|t| t.rows.len() as u64).collect();
            assert_eq!(rows, want, "{line}");
        } else {
            for t in &tables {
                assert!(summary.contains(&t.file_name()), "{line}: {summary}");
            }
        }
    }
}

#[test]
fn every_loop_replays_bit_for_bit_through_the_controllers() {
    let scratch = scratch("replay");
    for (airframe_name, sensors) in [("quad-x", "default"), ("hexa-x", "ideal")] {
        let out = format!("{airframe_name}-{sensors}");
        let line = format!(
            "quadsitl export-vectors --airframe {airframe_name} --sensors {sensors} --out {out}"
        );
        let (header, tables) = export(scratch.path(), &line, &out);
        let airframe = airframe::resolve(airframe_name).unwrap().airframe;
        let params = vector_replay::control_params(&header, &airframe);
        let mut bits = Bits::default();
        vector_replay::rate(table(&tables, "rate"), &params, &mut bits);
        vector_replay::attitude(table(&tables, "attitude"), &params, &mut bits);
        vector_replay::velocity(table(&tables, "velocity"), &params, &mut bits);
        vector_replay::allocation(table(&tables, "allocation"), &header, &airframe, &mut bits);
        // 10 s at 250 Hz and at 50 Hz.
        let rows: Vec<usize> = tables.iter().map(|t| t.rows.len()).collect();
        assert_eq!(rows, [2500, 2500, 500, 2500], "{line}");
        println!("{line}: {} values replayed bit for bit", bits.checked);
        chained(&tables, &line);
        exercised(&tables, &header, &line);
    }
}

/// Each loop's output is the next loop's input, bit for bit: the files are one flight.
fn chained(tables: &[Table], line: &str) {
    let (rate, att, vel, alloc) = (
        table(tables, "rate"),
        table(tables, "attitude"),
        table(tables, "velocity"),
        table(tables, "allocation"),
    );
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    for k in 0..rate.rows.len() {
        let (r, a, al) = (
            Row { table: rate, k },
            Row { table: att, k },
            Row { table: alloc, k },
        );
        assert!(same(r.get("time_us"), a.get("time_us")), "{line}: row {k}");
        for ax in ["x", "y", "z"] {
            let sp = format!("rate_sp_{ax}_radps");
            assert!(same(r.get(&sp), a.get(&sp)), "{line}: row {k} {sp}");
            let tq = format!("torque_{ax}_norm");
            assert!(same(r.get(&tq), al.get(&tq)), "{line}: row {k} {tq}");
            // The rate loop's anti-windup reads the previous allocation's report.
            for what in [format!("sat_pos_{ax}"), format!("unallocated_{ax}_norm")] {
                let before = if k == 0 {
                    0.0
                } else {
                    Row {
                        table: alloc,
                        k: k - 1,
                    }
                    .get(&what)
                };
                assert!(same(r.get(&what), before), "{line}: row {k} {what}");
            }
        }
    }
    // The velocity loop's attitude setpoint is what the attitude loop followed.
    for k in 0..vel.rows.len() {
        let v = Row { table: vel, k };
        let row = (0..att.rows.len())
            .find(|&j| same(att.value(j, "time_us"), v.get("time_us")))
            .expect("the velocity step's frame");
        for c in ["w", "x", "y", "z"] {
            let q = format!("q_sp_{c}");
            assert!(
                same(v.get(&q), att.value(row, &q)),
                "{line}: velocity row {k}"
            );
        }
    }
}

/// The flight works the limits a firmware port most often gets wrong: the yaw-rate limit,
/// the allocator's saturation and the anti-windup it drives, the integrators.
fn exercised(tables: &[Table], header: &Header, line: &str) {
    let rate = table(tables, "rate");
    let yaw_max = header.parameters["MC_YAWRATE_MAX"].to_radians();
    let col = |t: &Table, name: &str| -> Vec<f64> {
        (0..t.rows.len()).map(|k| t.value(k, name)).collect()
    };
    let at_limit = col(rate, "rate_sp_z_radps")
        .iter()
        .filter(|v| (v.abs() - yaw_max).abs() < 1e-12)
        .count();
    assert!(
        at_limit > 10,
        "{line}: {at_limit} steps at the yaw-rate limit"
    );
    let saturated: usize = [
        "sat_pos_x",
        "sat_pos_y",
        "sat_pos_z",
        "sat_neg_x",
        "sat_neg_y",
        "sat_neg_z",
    ]
    .iter()
    .map(|c| col(rate, c).iter().filter(|v| **v != 0.0).count())
    .sum();
    assert!(saturated > 0, "{line}: no step saturated");
    let largest = col(rate, "integral_z_norm")
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        largest > 0.01,
        "{line}: the yaw integrator reached only {largest}"
    );
    println!("{line}: {at_limit} steps at the yaw-rate limit, {saturated} saturated axis-steps");
}

#[test]
fn recording_changes_nothing_the_flight_computes() {
    let airframe = airframe::quad_x();
    let params = autopilot::params::VehicleParams::for_airframe(&airframe)
        .unwrap()
        .flight;
    let plain = flight::fly(
        &airframe,
        params.clone(),
        3,
        SensorPreset::Default,
        &mut NoFeed,
    )
    .expect("the flight");
    let channels: Vec<usize> = airframe.rotors.iter().map(|r| r.channel).collect();
    let mut recorder = Recorder::new(&channels, 250.0, 50.0);
    let recorded = flight::fly(&airframe, params, 3, SensorPreset::Default, &mut recorder)
        .expect("the flight");
    assert!(recorder.broken.is_none());
    assert_eq!(recorder.rate.rows.len(), 2500);
    assert_eq!(
        format!("{:?}", plain.true_state()),
        format!("{:?}", recorded.true_state())
    );
    assert_eq!(
        format!("{:?}", plain.core().trace()),
        format!("{:?}", recorded.core().trace())
    );
    // And the last row holds what the flight core did on its last frame.
    let last = recorder.rate.rows.len() - 1;
    let torque = plain.core().trace().torque_norm;
    assert_eq!(
        recorder.rate.value(last, "torque_x_norm").to_bits(),
        torque.x.to_bits()
    );
}

/// What `examples/firmware-c/` is compiled with: C99, warnings as errors, and no fused
/// multiply-add, so each operation rounds as Rust's does.
const CC_FLAGS: [&str; 5] = ["-std=c99", "-O2", "-Wall", "-Werror", "-ffp-contract=off"];

#[test]
fn the_c_rate_controller_agrees_with_the_vectors() {
    let cc = Command::new("cc").arg("--version").output();
    assert!(
        cc.is_ok_and(|o| o.status.success()),
        "a C compiler (`cc`) is needed: apt-get install gcc"
    );
    let scratch = scratch("firmware-c");
    let src = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/firmware-c"));
    let exe = scratch.path().join("replay_rate");
    let o = Command::new("cc")
        .args(CC_FLAGS)
        .arg("-o")
        .arg(&exe)
        .arg(src.join("rate_control.c"))
        .arg(src.join("replay_rate.c"))
        .arg("-lm")
        .output()
        .expect("cc runs");
    assert!(
        o.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&o.stderr)
    );

    for (airframe_name, sensors) in [("quad-x", "default"), ("hexa-x", "noisy")] {
        let out = format!("{airframe_name}-{sensors}");
        let line = format!(
            "quadsitl export-vectors --airframe {airframe_name} --sensors {sensors} --out {out}"
        );
        let (_, tables) = export(scratch.path(), &line, &out);
        let rate = table(&tables, "rate");
        let dir = scratch.path().join(&out);
        let o = Command::new(&exe)
            .arg(dir.join(vectors::HEADER_FILE))
            .arg(dir.join("rate.csv"))
            .output()
            .expect("replay_rate runs");
        assert!(
            o.status.success(),
            "replay_rate: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let text = String::from_utf8(o.stdout).expect("text");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), rate.rows.len(), "one line per step");
        let names = ["torque", "integral", "rate_dot"].map(|p| {
            let unit = match p {
                "rate_dot" => "_radps2",
                _ => "_norm",
            };
            ["x", "y", "z"].map(|a| format!("{p}_{a}{unit}"))
        });
        let (mut worst_rel, mut checked, mut exact) = (0.0f64, 0usize, 0usize);
        for (k, l) in lines.iter().enumerate() {
            let got: Vec<f64> = l
                .split_whitespace()
                .map(|v| v.parse().unwrap_or_else(|e| panic!("step {k}: {v}: {e}")))
                .collect();
            assert_eq!(got.len(), 9, "step {k}: {l}");
            for (g, name) in got.iter().zip(names.iter().flatten()) {
                let want = rate.value(k, name);
                let err = (g - want).abs();
                // 1e-12 relative, or 1e-15 absolute near zero.
                assert!(
                    err <= (1e-12 * want.abs()).max(1e-15),
                    "{line}: step {k}, {name}: C {g:e}, Rust {want:e}"
                );
                if want != 0.0 {
                    worst_rel = worst_rel.max(err / want.abs());
                }
                exact += usize::from(g.to_bits() == want.to_bits());
                checked += 1;
            }
        }
        println!(
            "{line}: C agrees on {checked} values, worst relative error {worst_rel:e}, \
             {exact} bit for bit"
        );
    }
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let scratch = scratch("refusals");
    std::fs::write(scratch.path().join("a-file"), "not a directory").unwrap();
    let cases = [
        (
            "quadsitl export-vectors --out a-file/vectors",
            "a-file/vectors",
        ),
        (
            "quadsitl export-vectors --out /proc/vectors",
            "/proc/vectors",
        ),
        ("quadsitl export-vectors", "--out"),
        (
            "quadsitl export-vectors --out v --seed minus-one",
            "minus-one",
        ),
        ("quadsitl export-vectors --out v --sensors loud", "loud"),
        (
            "quadsitl export-vectors --out v --airframe octo-z",
            "octo-z",
        ),
        ("quadsitl export-vectors --out v --rate 250", "--rate"),
    ];
    for (line, named) in cases {
        let o = run_in(scratch.path(), line);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{line}: one line, got {err}"
        );
        assert!(err.contains(named), "{line}: names {named}: {err}");
        assert!(o.stdout.is_empty(), "{line}: nothing on stdout");
    }
    assert!(
        !scratch.path().join("v").exists(),
        "nothing written for a refused line"
    );
}
