//! The LQR flight controller (`--controller lqr`) in process, against the cascade's own step
//! and hold targets (tests/flight_quality.rs): the gain designed by the workbench for the
//! airframe, read through the gain file's checks, flown from the estimate to rotor speeds.

mod common;

use autopilot::control::{LqrGain, TrajectorySetpoint};
use autopilot::flight::{FlightParams, Setpoint};
use common::judge::GpsError;
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::environment::{Gusts, WindConfig};
use sim_plant::sensors::{SensorConfig, SensorPreset};
use workbench::analysis::design::{default_q_diag, default_r_diag, diag};
use workbench::analysis::gain_file::{FORMAT, GainFile, GainTrim, GainWeights, VERSION};
use workbench::analysis::linearize::linearize;
use workbench::analysis::plant_point::AnalysisPlant;
use workbench::analysis::riccati_care::lqr;
use workbench::analysis::trim::trim;

/// The gain file `analyze lqr` writes with its default weights, as the flight reads it.
fn gain_file(airframe: &airframe::Airframe) -> GainFile {
    let plant = AnalysisPlant::new(airframe);
    let hover = trim(&plant, Vector3::zeros(), 0.0).unwrap();
    let ss = linearize(&plant, &hover, false);
    let (q, r) = (default_q_diag(12), default_r_diag(ss.b.ncols()));
    let design = lqr(&ss.a, &ss.b, &diag(&q), &diag(&r)).unwrap();
    let att = hover.attitude.quaternion();
    GainFile {
        format: FORMAT.into(),
        version: VERSION,
        airframe: airframe.name.clone(),
        discretization: "continuous".into(),
        rate_hz: 250.0,
        states: ss.states.clone(),
        inputs: ss.inputs.clone(),
        k: (0..design.k.nrows())
            .map(|i| design.k.row(i).iter().copied().collect())
            .collect(),
        trim: GainTrim {
            velocity_ned_mps: [0.0; 3],
            attitude_wxyz: [att.w, att.i, att.j, att.k],
            rotor_radps: hover.rotor_radps.clone(),
        },
        weights: GainWeights {
            q_diag: q,
            r_diag: r,
        },
    }
}

fn gain(airframe: &airframe::Airframe) -> LqrGain {
    quadsitl::lqr_gain::of_file(&gain_file(airframe), airframe, Some(250.0)).unwrap()
}

fn windy() -> WindConfig {
    WindConfig {
        mean_ned_mps: Vector3::new(0.0, 5.0, 0.0),
        gusts: Gusts::Moderate,
    }
}

fn hovering(sensors: SensorPreset, wind: WindConfig, seed: u64) -> Sim {
    let a = airframe::quad_x();
    let options = SimOptions {
        sensors: SensorConfig::preset(sensors),
        start_altitude_m: Some(10.0),
        wind,
        ..SimOptions::default()
    };
    let mut sim = Sim::with_options(&a, &a, FlightParams::default(), seed, options);
    sim.fly_lqr(gain(&a));
    sim
}

fn hold(p: Vector3<f64>) -> Setpoint {
    Setpoint::Trajectory(TrajectorySetpoint::position(p, 0.0))
}

fn judged(sim: &Sim, gps: &GpsError, sensors: SensorPreset) -> Vector3<f64> {
    match sensors {
        SensorPreset::Ideal => sim.truth().state.pos_ned_m,
        _ => gps.judged_pos_ned_m(sim),
    }
}

/// Hover and a 10 m step north, four ways, judged as `tests/flight_quality.rs` judges the
/// cascade (its targets: hover RMS under 0.2 m horizontal and 0.15 m vertical with default
/// sensors in calm air, 0.5 m and 0.3 m in the gusty crosswind; the step within 0.5 m (1 m in
/// wind) from 4 s on with under 5 % overshoot). The LQR meets the hover targets and misses the
/// step's: a 10 m step is far outside the linear design, and the law flies it on a position
/// error limited to 3 m with no trajectory shaped ahead of it (the README's table). The step's
/// bounds here are regression guards, about 1.3× the worst measured, stated as such.
#[test]
fn lqr_holds_a_hover_and_flies_a_step() {
    // (sensors, wind, name, hover targets h and v, step band, guards: overshoot, settled by)
    let cases = [
        (
            SensorPreset::Ideal,
            WindConfig::default(),
            "calm",
            0.02,
            0.02,
            0.5,
            0.10,
            9.0,
        ),
        (
            SensorPreset::Default,
            WindConfig::default(),
            "calm",
            0.2,
            0.15,
            0.5,
            0.13,
            9.0,
        ),
        (
            SensorPreset::Ideal,
            windy(),
            "windy",
            0.5,
            0.3,
            1.0,
            0.21,
            8.0,
        ),
        (
            SensorPreset::Default,
            windy(),
            "windy",
            0.5,
            0.3,
            1.0,
            0.24,
            8.0,
        ),
    ];
    for (sensors, wind, name, target_h, target_v, band, guard_overshoot, guard_settle_s) in cases {
        let mut sim = hovering(sensors, wind, 3);
        sim.set_setpoint(hold(Vector3::zeros()));
        let mut gps = GpsError::default_sensors();
        let settle_end = sim.time_s() + 10.0;
        while sim.time_s() < settle_end {
            gps.step(&mut sim);
        }
        assert!(sim.core().lqr().is_some());
        let origin = sim.local_origin_in_plant_ned().unwrap();
        let (mut h2, mut v2, mut n) = (0.0, 0.0, 0.0);
        for _ in 0..(30 * 250) {
            gps.step(&mut sim);
            let d = judged(&sim, &gps, sensors) - origin;
            h2 += d.xy().norm_squared();
            v2 += d.z * d.z;
            n += 1.0;
        }
        let (h, v) = ((h2 / n).sqrt(), (v2 / n).sqrt());
        let target = origin + Vector3::new(10.0, 0.0, 0.0);
        let start = judged(&sim, &gps, sensors);
        sim.set_setpoint(hold(Vector3::new(10.0, 0.0, 0.0)));
        let t0 = sim.time_s();
        let (mut peak, mut last_outside) = (0.0f64, 0.0);
        while sim.time_s() - t0 < 12.0 {
            gps.step(&mut sim);
            let off = judged(&sim, &gps, sensors) - target;
            peak = peak.max(off.x);
            if off.norm() > band {
                last_outside = sim.time_s() - t0;
            }
        }
        let overshoot = peak.max(0.0) / (target - start).x;
        println!(
            "LQR, {sensors:?} sensors, {name}: hover RMS {h:.3} m horizontal, {v:.3} m vertical; \
             10 m step overshoot {:.2} %, within {band} m from {last_outside:.2} s on",
            overshoot * 100.0
        );
        let what = format!("{sensors:?}, {name}");
        assert!(h < target_h, "{what}: hover horizontal RMS {h}");
        assert!(v < target_v, "{what}: hover vertical RMS {v}");
        assert!(
            overshoot < guard_overshoot,
            "{what}: overshoot {overshoot} past its guard"
        );
        assert!(
            last_outside < guard_settle_s,
            "{what}: outside {band} m at {last_outside} s, past its guard"
        );
        assert!(last_outside < 11.9, "{what}: never settled");
    }
}

/// A gain for another airframe, for the motors' states, or for another rate is refused by
/// name.
#[test]
fn a_gain_file_that_does_not_fit_is_refused() {
    let quad = airframe::quad_x();
    let file = gain_file(&quad);
    let hexa = airframe::resolve("hexa-x").unwrap().airframe;
    let refused = |f: &GainFile, a: &airframe::Airframe, rate: f64| {
        quadsitl::lqr_gain::of_file(f, a, Some(rate)).expect_err("refused")
    };
    assert!(refused(&file, &hexa, 250.0).contains("not \"hexa-x\""));
    assert!(refused(&file, &quad, 500.0).contains("500 Hz"));
    let mut moving = file.clone();
    moving.trim.velocity_ned_mps = [5.0, 0.0, 0.0];
    assert!(refused(&moving, &quad, 250.0).contains("hover"));
    let mut motors = file.clone();
    motors.states.push("omega_M1_radps".into());
    assert!(refused(&motors, &quad, 250.0).contains("no rotor states"));
    let mut nan = file.clone();
    nan.k[2][7] = f64::NAN;
    assert!(refused(&nan, &quad, 250.0).contains("k[2][7]"));
}

/// The README's LQR lines run as written: the gain designed, then a plan flown on it.
#[test]
fn the_readme_lines_run_as_written() {
    let dir = common::scratch_dir("lqr-readme");
    let lines = common::cli::readme_sh_lines("### An LQR flight controller: --controller lqr");
    assert_eq!(lines.len(), 3, "{lines:?}");
    for line in &lines {
        // The README's paths are from the checkout's root; the gain file is written in the
        // scratch directory.
        let line = line.replace(
            "missions/",
            concat!(env!("CARGO_MANIFEST_DIR"), "/missions/"),
        );
        let o = common::cli::run_in(dir.path(), &line);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{line}: {}{out}",
            String::from_utf8_lossy(&o.stderr)
        );
        if line.contains("fly ") {
            assert!(out.contains("completed"), "{line}: {out}");
        }
    }
}

/// On the command line: the law needs its gain, a gain needs the law, and a gain that does
/// not fit the vehicle is one line and exit 2 before anything starts.
#[test]
fn the_command_line_refuses_what_does_not_fit() {
    let dir = common::scratch_dir("lqr-cli");
    let run = |line: &str| common::cli::run_in(dir.path(), line);
    assert!(run("quadsitl analyze lqr --out quad.toml").status.success());
    assert!(
        run("quadsitl analyze lqr --airframe hexa-x --out hexa.toml")
            .status
            .success()
    );
    assert!(
        run("quadsitl analyze lqr --motors --out motors.toml")
            .status
            .success()
    );
    let plan = concat!(env!("CARGO_MANIFEST_DIR"), "/missions/examples/square.plan");
    let cases = [
        (
            format!("quadsitl fly {plan} --in-process --controller lqr"),
            "needs --lqr-gain",
        ),
        (
            format!("quadsitl fly {plan} --in-process --lqr-gain quad.toml"),
            "only --controller lqr",
        ),
        (
            format!("quadsitl fly {plan} --in-process --controller lqr --lqr-gain hexa.toml"),
            "not \"quad-x\"",
        ),
        (
            format!("quadsitl fly {plan} --in-process --controller lqr --lqr-gain motors.toml"),
            "no rotor states",
        ),
        (
            format!("quadsitl fly {plan} --in-process --controller lqr --lqr-gain nope.toml"),
            "nope.toml",
        ),
        (
            "quadsitl sitl --instance 151 --rate 500 --controller lqr --lqr-gain quad.toml"
                .to_string(),
            "500 Hz",
        ),
        (
            "quadsitl montecarlo --trials 2 --scenario hover --controller lqr --lqr-gain hexa.toml"
                .to_string(),
            "not \"quad-x\"",
        ),
    ];
    for (line, why) in cases {
        let o = run(&line);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert_eq!(err.lines().count(), 1, "{line}: {err}");
        assert!(err.contains(why), "{line}: {err}");
    }
}
