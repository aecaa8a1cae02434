//! Parameter identification (issue 16 §4), as a user runs it: the README's lines fly the
//! identification manoeuvre in process on a plant dispersed from quad-x (kT +15 %, Izz −20 %,
//! τ_m +40 %, both drag terms +30 %: `examples/identify/quad-x-dispersed.toml`) with the
//! autopilot on the nominal quad-x and default sensors, and `identify` fits from the log.
//! Every fitted value must be within 5 % of the dispersed plant's truth; then the flight
//! core, on the written airframe as its model, must meet its step and hold targets (those of
//! `tests/flight_quality.rs`) on that plant, as it must on the plant's own file. The same
//! manoeuvre flown over the two-process SITL fits within 5 % too. Bad input is one line and
//! exit code 2.

mod common;

use std::path::Path;

use autopilot::control::TrajectorySetpoint;
use autopilot::flight::Setpoint;
use autopilot::params::VehicleParams;
use common::TempPath;
use common::cli::{readme_sh_lines, run_in, run_ok};
use common::judge::GpsError;
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::sensors::{SensorConfig, SensorPreset};

const REPO: &str = env!("CARGO_MANIFEST_DIR");
const DISPERSED: &str = "examples/identify/quad-x-dispersed.toml";
const PLAN: &str = "missions/examples/identify.plan";

/// A scratch directory holding the plan and the dispersed airframe at their repository
/// paths, so the README's lines run there as written.
fn scratch(test: &str) -> TempPath {
    let p = TempPath::new(&format!("identify-{test}"));
    for file in [DISPERSED, PLAN] {
        let to = p.path().join(file);
        std::fs::create_dir_all(to.parent().expect("a parent")).expect("scratch directory");
        std::fs::copy(Path::new(REPO).join(file), &to).expect("copied");
    }
    p
}

fn load(path: &Path) -> airframe::Airframe {
    airframe::load(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .airframe
}

#[test]
fn the_readme_lines_fit_a_dispersed_plant_within_5_percent_and_the_fit_flies_it() {
    let scratch = scratch("readme");
    let dir = scratch.path();
    let lines = readme_sh_lines("## The control engineer's workbench: parameter identification");
    let fly = lines
        .iter()
        .find(|l| l.starts_with("quadsitl fly") && l.contains("--excite"))
        .expect("a fly --excite line");
    let identify = lines
        .iter()
        .find(|l| l.starts_with("quadsitl identify"))
        .expect("an identify line");
    assert!(
        fly.contains(&format!("--plant-airframe {DISPERSED}")),
        "{fly}"
    );
    assert!(!fly.contains("--sensors"), "{fly}: default sensors");
    for line in &lines {
        run_ok(dir, line);
    }
    // The --json form of the README's identify line, for the figures.
    let json: serde_json::Value =
        serde_json::from_str(&run_ok(dir, &format!("{identify} --json"))).expect("JSON");
    let written = dir.join(json["airframe_file"].as_str().expect("a file name"));
    let truth = load(&dir.join(DISPERSED));
    fits_within_5_percent(&json, &truth);
    // The written file is an airframe, and the flight core flies the plant on it.
    let model = load(&written);
    // The 10 m step within 0.5 m in 4 s, the flight core's target. The autopilot takes its
    // drag from the model (EKF2_MCOEF, MPC_XY_VEL_FF): on quad-x's the estimator ran ahead
    // of the truth through the step and it settled only after 5.2 s on the fit, 5.8 s on
    // the truth.
    let truth_s = flies_to_the_flight_core_targets(&truth, &truth, "the truth");
    let fit_s = flies_to_the_flight_core_targets(&truth, &model, "the fit");
    println!(
        "10 m step within 0.5 m from {fit_s:.2} s on the fit, {truth_s:.2} s on the truth \
         (target 4 s)"
    );
    assert!(fit_s < 4.0, "the fit's step settles after {fit_s} s");
    assert!(truth_s < 4.0, "the truth's step settles after {truth_s} s");
}

/// The manoeuvre over the two-process SITL: `quadsitl fly` without `--in-process` starts
/// `quadsitl plant` and `quadsitl autopilot --excite …` as `quadsitl sitl` does (instance 70),
/// flies the plan as a ground station over MAVLink, and the autopilot process writes the log;
/// `identify` on that log fits within 5 % as in process.
#[test]
fn over_the_two_process_sitl_the_fit_is_within_5_percent_too() {
    let scratch = scratch("two-process");
    let dir = scratch.path();
    let report: serde_json::Value = serde_json::from_str(&run_ok(
        dir,
        &format!(
            "quadsitl fly {PLAN} --instance 70 --plant-airframe {DISPERSED} \
             --excite multisine --axis roll,pitch,yaw,thrust --log ident"
        ),
    ))
    .expect("a JSON report");
    assert_eq!(report["path"], "two-process", "{report}");
    assert_eq!(report["completed"], true, "{report}");
    let json: serde_json::Value = serde_json::from_str(&run_ok(
        dir,
        "quadsitl identify ident --out quad-x-identified.toml --json",
    ))
    .expect("JSON");
    fits_within_5_percent(&json, &load(&dir.join(DISPERSED)));
}

/// Every value `identify --json` printed within 5 % of `truth`, each with a finite
/// interval; the figures printed.
fn fits_within_5_percent(json: &serde_json::Value, truth: &airframe::Airframe) {
    let id = &json["identified"];
    let nominal = airframe::quad_x();
    // The file says what the tests say it is.
    let ratio = |t: f64, n: f64| t / n;
    assert!((ratio(truth.rotor.kt, nominal.rotor.kt) - 1.15).abs() < 1e-9);
    assert!((ratio(truth.inertia_kgm2[(2, 2)], nominal.inertia_kgm2[(2, 2)]) - 0.8).abs() < 1e-9);
    assert!((ratio(truth.rotor.tau_motor_s, nominal.rotor.tau_motor_s) - 1.4).abs() < 1e-9);
    assert!((ratio(truth.linear_drag_n_per_mps, nominal.linear_drag_n_per_mps) - 1.3).abs() < 1e-9);
    let rho = id["density_ratio"].as_f64().expect("density ratio");
    let truths = [
        ("kt_n_per_radps2", truth.rotor.kt),
        ("kq_nm_per_radps2", truth.rotor.kq),
        ("ixx_kgm2", truth.inertia_kgm2[(0, 0)]),
        ("iyy_kgm2", truth.inertia_kgm2[(1, 1)]),
        ("izz_kgm2", truth.inertia_kgm2[(2, 2)]),
        (
            "horizontal_drag_n_per_mps",
            truth.hover_horizontal_drag_n_per_mps(rho),
        ),
        ("tau_motor_s", truth.rotor.tau_motor_s),
    ];
    let mut worst = 0.0f64;
    for (name, t) in truths {
        let v = id[name]["value"].as_f64().unwrap_or(f64::NAN);
        let ci = id[name]["ci95"].as_f64().unwrap_or(f64::NAN);
        let err = v / t - 1.0;
        println!(
            "{name:<26} fitted {v:.5e} ± {ci:.1e}, truth {t:.5e}: {:+.2} %",
            100.0 * err
        );
        assert!(ci.is_finite() && ci > 0.0, "{name}: interval {ci}");
        assert!(
            err.abs() < 0.05,
            "{name}: {:+.2} % from the truth",
            100.0 * err
        );
        worst = worst.max(err.abs());
    }
    println!("worst {:.2} %", 100.0 * worst);
}

/// The flight core on `model` flying the plant `plant`, default sensors, calm air: the
/// targets of `tests/flight_quality.rs` — 100 °/s roll and pitch rate steps rising (10–90 %)
/// in under 50 ms, a 60 °/s yaw step within 10 % from 150 ms on and within 5 % from 230 ms,
/// all under 10 % overshoot without sustained oscillation; a 60 s hover within 0.2 m RMS
/// horizontally and 0.15 m vertically of the estimator's origin, judged as there (the truth
/// moved by the GPS's slow error); a 10 m step north overshooting under 5 %. Returns when the
/// step was within 0.5 m from on, s (the target, 4 s, is judged by the caller).
fn flies_to_the_flight_core_targets(
    plant: &airframe::Airframe,
    model: &airframe::Airframe,
    label: &str,
) -> f64 {
    let params = VehicleParams::for_airframe(model).expect("valid").flight;
    let hovering = || {
        let options = SimOptions {
            sensors: SensorConfig::preset(SensorPreset::Default),
            start_altitude_m: Some(10.0),
            ..SimOptions::default()
        };
        let mut sim = Sim::with_options(plant, model, params.clone(), 3, options);
        sim.set_setpoint(hold(Vector3::zeros()));
        sim.run_for(5.0);
        sim
    };
    for (axis, step_dps) in [(0, 100.0), (1, 100.0), (2, 60.0)] {
        let mut sim = hovering();
        let mut rate = Vector3::zeros();
        rate[axis] = f64::to_radians(step_dps);
        sim.set_setpoint(Setpoint::Rates {
            rate_radps: rate,
            thrust_norm: model.hover_thrust_fraction(),
        });
        let duration = if axis == 2 { 0.5 } else { 0.25 };
        let t0 = sim.time_s();
        let mut y = Vec::new();
        while sim.time_s() - t0 < duration {
            sim.step();
            y.push((
                sim.time_s() - t0,
                sim.truth().state.rate_body_radps[axis] / rate[axis],
            ));
        }
        let first = |f: f64| y.iter().find(|s| s.1 >= f).map_or(f64::NAN, |s| s.0);
        let rise = first(0.9) - first(0.1);
        let overshoot = y.iter().map(|s| s.1).fold(f64::MIN, f64::max) - 1.0;
        let last_outside = |band: f64| {
            y.iter()
                .rposition(|s| (s.1 - 1.0).abs() > band)
                .map_or(0.0, |i| y.get(i + 1).map_or(f64::INFINITY, |s| s.0))
        };
        let tail: Vec<f64> = y
            .iter()
            .filter(|s| s.0 > duration - 0.1)
            .map(|s| s.1)
            .collect();
        let spread = tail.iter().cloned().fold(f64::MIN, f64::max)
            - tail.iter().cloned().fold(f64::MAX, f64::min);
        println!(
            "rate step axis {axis} ({step_dps} °/s) on {label}: rise {:.1} ms, within 10 % from \
             {:.0} ms, within 5 % from {:.0} ms, overshoot {:.1} %, spread {:.1} %",
            rise * 1e3,
            last_outside(0.10) * 1e3,
            last_outside(0.05) * 1e3,
            overshoot.max(0.0) * 100.0,
            spread * 100.0
        );
        if axis == 2 {
            assert!(last_outside(0.10) < 0.15, "yaw within 10 % too late");
            assert!(last_outside(0.05) < 0.23, "yaw within 5 % too late");
        } else {
            assert!(rise < 0.05, "axis {axis}: rise {rise}");
        }
        assert!(overshoot < 0.10, "axis {axis}: overshoot {overshoot}");
        assert!(spread < 0.05, "axis {axis}: sustained oscillation");
    }

    // Judged as `tests/flight_quality.rs` judges a default-sensor hover: the truth moved by
    // the GPS's slow error, after 10 s to settle.
    let mut sim = hovering();
    let mut gps = GpsError::default_sensors();
    let settle_end = sim.time_s() + 10.0;
    while sim.time_s() < settle_end {
        gps.step(&mut sim);
    }
    let origin = sim.local_origin_in_plant_ned().expect("an origin");
    let (mut h2, mut v2, mut n) = (0.0, 0.0, 0.0);
    for _ in 0..(60 * 250) {
        gps.step(&mut sim);
        let d = gps.judged_pos_ned_m(&sim) - origin;
        h2 += d.xy().norm_squared();
        v2 += d.z * d.z;
        n += 1.0;
    }
    let (h, v) = ((h2 / n).sqrt(), (v2 / n).sqrt());
    println!("60 s hover on {label}: {h:.3} m horizontal RMS, {v:.3} m vertical RMS");
    assert!(h < 0.2 && v < 0.15, "hover {h} m, {v} m");

    // The step as `tests/flight_quality.rs` flies it: from a fresh hover after 10 s.
    let mut sim = hovering();
    let mut gps = GpsError::default_sensors();
    let settle_end = sim.time_s() + 10.0;
    while sim.time_s() < settle_end {
        gps.step(&mut sim);
    }
    let target = sim.local_origin_in_plant_ned().expect("an origin") + Vector3::new(10.0, 0.0, 0.0);
    let start = gps.judged_pos_ned_m(&sim);
    sim.set_setpoint(hold(Vector3::new(10.0, 0.0, 0.0)));
    let t0 = sim.time_s();
    let (mut peak, mut last_outside) = (0.0f64, 0.0);
    while sim.time_s() - t0 < 12.0 {
        gps.step(&mut sim);
        let off = gps.judged_pos_ned_m(&sim) - target;
        peak = peak.max(off.x);
        if off.norm() > 0.5 {
            last_outside = sim.time_s() - t0;
        }
    }
    let overshoot = peak.max(0.0) / (target - start).x;
    println!(
        "10 m step on {label}: overshoot {:.2} %, within 0.5 m from {last_outside:.2} s",
        overshoot * 100.0
    );
    assert!(overshoot < 0.05, "overshoot {overshoot}");
    last_outside
}

fn hold(pos_ned_m: Vector3<f64>) -> Setpoint {
    Setpoint::Trajectory(TrajectorySetpoint::position(pos_ned_m, 0.0))
}

/// Each refusal: exit code 2 and one line naming the thing and the reason.
#[test]
fn bad_input_is_one_line_and_exit_2() {
    let scratch = scratch("refusals");
    let dir = scratch.path();
    std::fs::write(dir.join("not-a-log.ulg"), "hello").expect("written");
    std::fs::create_dir_all(dir.join("empty")).expect("a directory");
    // A log of a flight without --excite: its motor commands are at 50 Hz, not every frame.
    run_ok(
        dir,
        &format!("quadsitl fly {PLAN} --in-process --log plain"),
    );
    let cases = [
        ("quadsitl identify not-a-log.ulg", "not a ULog"),
        ("quadsitl identify missing.ulg", "missing.ulg"),
        (
            "quadsitl identify plain",
            "motor command on every IMU sample",
        ),
        (
            "quadsitl identify plain --airframe nowhere.toml",
            "nowhere.toml",
        ),
        ("quadsitl identify empty", "no .ulg file"),
    ];
    for (line, says) in cases {
        let o = run_in(dir, line);
        let err = String::from_utf8_lossy(&o.stderr);
        println!("{line}: {}", err.trim_end());
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{line}: {err}");
        assert!(err.contains(says), "{line}: {err}");
    }
}
