//! `quadsitl fly` as a user's CI runs it: the real executable, its exit codes, its JSON
//! report. Each example plan flies over the two processes and in process, armed when the
//! first was (`--arm-at`), and the two give the same verdict, the items in the same order and
//! path distances within 10 % of each other. The instances (180..) are this file's own.

mod common;

use std::process::{Command, Output};

use missions::{
    Altitude, Fence, FenceRegion, FenceShape, GlobalPosition, LatLon, Mission, MissionItem, Plan,
};
use nalgebra::Vector3;
use serde_json::Value;

const EXAMPLES: [&str; 5] = ["square", "survey", "figure_eight", "delivery", "fenced"];

fn quadsitl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadsitl"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("quadsitl runs")
}

/// The exit code, the report (when there is one) and stderr.
fn fly(args: &[&str]) -> (i32, Option<Value>, String) {
    let mut all = vec!["fly"];
    all.extend(args);
    let out = quadsitl(&all);
    let report = serde_json::from_slice(&out.stdout).ok();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code().expect("exited"), report, stderr)
}

fn items_reached(r: &Value) -> Vec<u64> {
    r["items_reached"]
        .as_array()
        .expect("items_reached")
        .iter()
        .map(|i| i["seq"].as_u64().unwrap())
        .collect()
}

fn path_m(r: &Value, what: &str) -> f64 {
    r["path_error"][what].as_f64().expect("path figures")
}

/// The simulated time the vehicle said "Armed".
fn armed_s(r: &Value) -> f64 {
    r["messages"]
        .as_array()
        .expect("messages")
        .iter()
        .find(|m| m["text"] == "Armed")
        .and_then(|m| m["t_s"].as_f64())
        .expect("an Armed message")
}

#[test]
fn every_example_completes_the_same_way_in_process_and_over_two_processes() {
    for (k, name) in EXAMPLES.iter().enumerate() {
        let file = format!("missions/examples/{name}.plan");
        let instance = (180 + k).to_string();
        let (code_two, two, err_two) = fly(&[&file, "--instance", &instance]);
        let two = two.expect(&err_two);
        // Over MAVLink at `--speed max` the vehicle arms when its client hears the time, a
        // round trip late, longer on a loaded machine: the flight in process arms then too,
        // so both fly the same sensor noise.
        let arm_at = format!("{:.3}", armed_s(&two));
        let (code_in, inp, err_in) = fly(&[&file, "--in-process", "--arm-at", &arm_at]);
        let inp = inp.expect(&err_in);
        let (armed_in, armed_two) = (armed_s(&inp), armed_s(&two));
        assert!(
            (armed_in - armed_two).abs() <= 0.1,
            "{name}: armed at {armed_in:.3} s in process, {armed_two:.3} s over two processes"
        );
        println!(
            "{name}: in process {} items, {:.2} m at most, {:.2} m RMS, {:.1} s simulated in \
             {:.3} s; two processes {} items, {:.2} m, {:.2} m RMS, {:.1} s in {:.3} s",
            items_reached(&inp).len(),
            path_m(&inp, "max_m"),
            path_m(&inp, "rms_m"),
            inp["sim_time_s"].as_f64().unwrap(),
            inp["wall_time_s"].as_f64().unwrap(),
            items_reached(&two).len(),
            path_m(&two, "max_m"),
            path_m(&two, "rms_m"),
            two["sim_time_s"].as_f64().unwrap(),
            two["wall_time_s"].as_f64().unwrap()
        );
        assert_eq!(inp["schema"], "quadsitl-fly/1");
        assert_eq!((code_in, code_two), (0, 0), "{name}: {err_in}\n{err_two}");
        assert_eq!(inp["completed"], true);
        assert_eq!(two["completed"], true);
        assert_eq!(
            items_reached(&inp),
            items_reached(&two),
            "{name}: items in order"
        );
        for what in ["max_m", "rms_m"] {
            let (a, b) = (path_m(&inp, what), path_m(&two, what));
            assert!(
                (a - b).abs() <= 0.1 * a.max(b),
                "{name}: path {what} {a:.3} in process, {b:.3} over two processes"
            );
        }
    }
}

#[test]
fn in_process_the_same_seed_gives_the_same_report() {
    let run = || {
        let (code, r, err) = fly(&[
            "missions/examples/survey.plan",
            "--in-process",
            "--seed",
            "5",
        ]);
        assert_eq!(code, 0, "{err}");
        let mut r = r.expect("a report");
        r["wall_time_s"] = Value::Null;
        r
    };
    assert_eq!(run(), run());
}

#[test]
fn a_lost_motor_ends_in_exit_1_with_the_failsafe_in_the_report() {
    for (path, instance) in [("--in-process", None), ("--instance", Some("186"))] {
        let mut args = vec!["missions/examples/square.plan", "--fault", "motor1-off@20"];
        args.push(path);
        args.extend(instance);
        let (code, r, err) = fly(&args);
        let r = r.expect(&err);
        println!("{path}: {}", r["failure"]);
        assert_eq!(code, 1, "{err}");
        assert_eq!(r["completed"], false);
        assert!(r["failure"].as_str().unwrap().contains("failsafe"), "{r}");
        assert!(
            r["failsafes"][0]["text"]
                .as_str()
                .unwrap()
                .contains("motor"),
            "{r}"
        );
    }
}

/// 100 m-square inclusion with an exclusion circle of 8 m radius at 20 m north, 20 m east,
/// and a mission whose points are all allowed but whose one leg crosses the circle.
fn plan_through_the_exclusion() -> Plan {
    let home = airframe::frames::DEFAULT_HOME;
    let at = |n: f64, e: f64| {
        let g = home.offset_ned(&Vector3::new(n, e, 0.0));
        LatLon {
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
        }
    };
    let wp = |n, e| common::flight::waypoint(&home, n, e, 10.0);
    Plan {
        mission: Mission {
            items: vec![
                MissionItem::Takeoff {
                    alt: Altitude::AboveHome(10.0),
                    lat_lon_deg: None,
                    yaw_deg: None,
                },
                wp(40.0, 40.0),
                MissionItem::ReturnToLaunch,
            ],
        },
        fence: Fence {
            regions: vec![
                FenceRegion {
                    inclusion: true,
                    shape: FenceShape::Polygon(vec![
                        at(-50.0, -50.0),
                        at(50.0, -50.0),
                        at(50.0, 50.0),
                        at(-50.0, 50.0),
                    ]),
                },
                FenceRegion {
                    inclusion: false,
                    shape: FenceShape::Circle {
                        center: at(20.0, 20.0),
                        radius_m: 8.0,
                    },
                },
            ],
        },
        rally: Vec::new(),
        planned_home: Some(GlobalPosition {
            lat_deg: home.lat_deg,
            lon_deg: home.lon_deg,
            alt: Altitude::Amsl(home.alt_amsl_m),
        }),
    }
}

#[test]
fn a_plan_the_vehicle_refuses_ends_in_exit_1_with_its_reason() {
    let file = common::TempPath::new("fly-refused.plan");
    let text = missions::plan_file::write_plan(&plan_through_the_exclusion()).expect("writes");
    std::fs::write(file.path(), text).expect("written");
    let file = file.path().to_str().unwrap().to_string();
    for (path, instance) in [("--in-process", None), ("--instance", Some("187"))] {
        let mut args = vec![file.as_str(), path];
        args.extend(instance);
        let (code, r, err) = fly(&args);
        let r = r.expect(&err);
        let why = r["failure"].as_str().unwrap();
        let said: Vec<&str> = r["messages"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["text"].as_str().unwrap())
            .collect();
        println!("{path}: {why}; the vehicle said {said:?}");
        assert_eq!(code, 1, "{err}");
        assert!(why.contains("refused"), "{why}");
        assert!(
            why.contains("geofence") || said.iter().any(|t| t.contains("geofence")),
            "the reason is in the report: {why}; {said:?}"
        );
        assert!(r["touchdown"].is_null(), "it never flew");
    }
}

#[test]
fn bad_files_and_arguments_are_exit_2_with_a_located_line() {
    let dir = common::TempPath::new("fly-bad");
    std::fs::create_dir_all(dir.path()).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let malformed = write("malformed.plan", "{\"fileType\": \"Plan\", ");
    let truncated = write("truncated.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\n");
    for (args, says) in [
        (vec![malformed.as_str()], "malformed.plan"),
        (vec![truncated.as_str()], "truncated.waypoints:2"),
        (vec!["no/such/file.plan"], "no/such/file.plan"),
        (
            vec!["missions/examples/square.plan", "--speed", "0"],
            "--speed",
        ),
        (
            vec!["missions/examples/square.plan", "--time-limit", "0"],
            "time limit",
        ),
        (
            vec!["missions/examples/square.plan", "--arm-at=-1"],
            "arming time",
        ),
        (
            vec![
                "missions/examples/square.plan",
                "--fault",
                "motor9-off@1",
                "--in-process",
            ],
            "motor9",
        ),
    ] {
        let (code, report, err) = fly(&args);
        println!("{args:?}: exit {code}: {}", err.trim());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(report.is_none(), "no report for bad input");
        assert!(err.contains(says), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    }
}

#[test]
fn a_sitl_that_cannot_start_is_exit_3() {
    // The instance's API port taken: the flight cannot listen where the vehicle streams.
    let port = quadsitl::ports::api_remote_port(188);
    let _taken = std::net::UdpSocket::bind(("127.0.0.1", port)).expect("bind");
    let (code, report, err) = fly(&["missions/examples/square.plan", "--instance", "188"]);
    println!("exit {code}: {}", err.trim());
    assert_eq!(code, 3, "{err}");
    assert!(report.is_none());
    assert!(err.contains("did not start"), "{err}");
}

/// The README's `fly` lines, as written (the binary for `target/release/quadsitl`; the
/// redirect and the echo left to the shell's part this test plays): the survey and the
/// fenced plan complete, the motor loss is exit 1.
#[test]
fn the_readme_fly_lines_run_as_written() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).expect("README");
    let lines: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("target/release/quadsitl fly "))
        // The flight-log section's line runs with its `plot` line (test_flight_logs.py).
        .filter(|l| !l.contains("--log"))
        .collect();
    assert_eq!(lines.len(), 4, "{lines:?}");
    for line in lines {
        let command = line.split(['>', ';']).next().unwrap();
        let args: Vec<&str> = command.split_whitespace().skip(2).collect();
        let (code, report, err) = fly(&args);
        let want = if line.contains("motor1-off") { 1 } else { 0 };
        println!(
            "{line}\n  exit {code}: {}",
            err.lines().last().unwrap_or("")
        );
        assert_eq!(code, want, "{line}: {err}");
        let report = report.unwrap_or_else(|| panic!("{line}: a report"));
        if let Some(at) = args.iter().position(|a| *a == "--arm-at") {
            let asked: f64 = args[at + 1].parse().expect("a time");
            let armed = armed_s(&report);
            assert!(
                (asked..asked + 0.1).contains(&armed),
                "{line}: armed at {armed} s"
            );
        }
    }
}
