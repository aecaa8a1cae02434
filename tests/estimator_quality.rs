//! The estimator against ground truth in the closed loop (issue 3 §1): default sensors,
//! a fixed seed, hovering at 10 m for 60 s after convergence. Each test prints its figures.

mod common;

use airframe::frames::Euler;
use autopilot::control::TrajectorySetpoint;
use autopilot::flight::{FlightParams, Setpoint};
use common::judge::GpsError;
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::sensors::{SensorConfig, SensorPreset};

fn hold_origin() -> Setpoint {
    Setpoint::Trajectory(TrajectorySetpoint::position(Vector3::zeros(), 0.0))
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

struct Errors {
    roll_pitch_deg: f64,
    yaw_deg: f64,
    vel_mps: f64,
    alt_m: f64,
    horiz_m: f64,
    gps_horiz_m: f64,
    est_step_m: f64,
    gps_step_m: f64,
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// 60 s of hover after 10 s of convergence, with `sensors`; errors against truth.
fn hover_errors(sensors: SensorConfig, seed: u64) -> Errors {
    let a = airframe::quad_x();
    let options = SimOptions {
        sensors,
        start_altitude_m: Some(10.0),
        ..SimOptions::default()
    };
    let mut sim = Sim::with_options(&a, &a, FlightParams::default(), seed, options);
    sim.set_setpoint(hold_origin());
    sim.run_for(10.0);
    let (mut rp, mut yaw, mut vel, mut alt, mut horiz) = (vec![], vec![], vec![], vec![], vec![]);
    let (mut gps_err, mut gps_fixes, mut est_at_fix) = (vec![], vec![], vec![]);
    let mut gps = GpsError::new(sensors.gps.latency_us as f64 * 1e-6);
    for _ in 0..(60 * 250) {
        gps.step(&mut sim);
        let t = sim.truth();
        let e = sim.estimate();
        let (te, ee) = (t.euler(), Euler::from_quaternion(&e.attitude));
        rp.push((te.roll_rad - ee.roll_rad).to_degrees());
        rp.push((te.pitch_rad - ee.pitch_rad).to_degrees());
        yaw.push(wrap(te.yaw_rad - ee.yaw_rad).to_degrees());
        vel.push((t.vel_ned_mps - e.vel_ned_mps).norm());
        let est_pos = sim.estimated_pos_in_plant_ned().expect("origin");
        alt.push(est_pos.z - t.state.pos_ned_m.z);
        horiz.push((est_pos - t.state.pos_ned_m).xy().norm());
        // Raw fixes as the autopilot got them, each against the truth they describe.
        if sim.last_gps_fix().is_some() {
            gps_err.push(gps.last_m().expect("a fix this frame").norm());
            gps_fixes.push(gps.last_fix_m().expect("a fix this frame"));
            est_at_fix.push(est_pos);
        }
    }
    let steps = |p: &[Vector3<f64>]| {
        p.windows(2)
            .map(|w| (w[1] - w[0]).xy().norm())
            .collect::<Vec<_>>()
    };
    Errors {
        roll_pitch_deg: rms(&rp),
        yaw_deg: rms(&yaw),
        vel_mps: rms(&vel),
        alt_m: rms(&alt),
        horiz_m: rms(&horiz),
        gps_horiz_m: rms(&gps_err),
        est_step_m: rms(&steps(&est_at_fix)),
        gps_step_m: rms(&steps(&gps_fixes)),
    }
}

/// Five seeds of a 60 s hover with default sensors. Targets (issue 3): roll and pitch 0.5°,
/// yaw 2°, velocity 0.2 m/s, altitude 0.3 m RMS, the horizontal error no larger than the
/// GPS's own, the estimate at least 3× smoother than the fixes. The measurements sit 2-18×
/// inside them, so each has a guard at 1.5× the worst of the five seeds as well (worst
/// measured: 0.045°, 0.114°, 0.035 m/s, 0.137 m; 17.1× smoother: the fixes step by
/// decimetres, as a receiver's do).
#[test]
fn default_sensors_hover_meets_the_estimator_targets() {
    let mut worst = [0.0f64; 4];
    let mut least_smoothing = f64::INFINITY;
    for seed in 11..16 {
        let e = hover_errors(SensorConfig::preset(SensorPreset::Default), seed);
        println!(
            "estimator, default sensors, 60 s hover, seed {seed}: roll/pitch {:.3}°, yaw {:.3}°, \
             velocity {:.3} m/s, altitude {:.3} m, horizontal {:.3} m (raw GPS {:.3} m), \
             successive-difference RMS {:.3} m vs GPS {:.3} m ({:.1}× smoother)",
            e.roll_pitch_deg,
            e.yaw_deg,
            e.vel_mps,
            e.alt_m,
            e.horiz_m,
            e.gps_horiz_m,
            e.est_step_m,
            e.gps_step_m,
            e.gps_step_m / e.est_step_m
        );
        assert!(
            e.horiz_m <= e.gps_horiz_m,
            "seed {seed}: adds to the GPS error"
        );
        let figures = [e.roll_pitch_deg, e.yaw_deg, e.vel_mps, e.alt_m];
        for (w, f) in worst.iter_mut().zip(figures) {
            *w = w.max(f);
        }
        least_smoothing = least_smoothing.min(e.gps_step_m / e.est_step_m);
    }
    // (name, worst, target, guard)
    for (name, worst, target, guard) in [
        ("roll/pitch, °", worst[0], 0.5, 0.07),
        ("yaw, °", worst[1], 2.0, 0.17),
        ("velocity, m/s", worst[2], 0.2, 0.055),
        ("altitude, m", worst[3], 0.3, 0.21),
    ] {
        println!(
            "estimator, worst of five seeds: {name} {worst:.3} (target {target}, guard {guard})"
        );
        assert!(worst < target, "{name}: {worst}");
        assert!(worst < guard, "{name}: {worst}, past its guard");
    }
    assert!(least_smoothing >= 3.0, "not smoother than the fixes");
    assert!(
        least_smoothing >= 11.0,
        "{least_smoothing}× smoother, under its guard"
    );
}

#[test]
fn white_only_gps_error_gives_under_half_a_metre() {
    let mut sensors = SensorConfig::preset(SensorPreset::Default);
    sensors.gps.horiz_gm_sigma_m = 0.0;
    sensors.gps.vert_gm_sigma_m = 0.0;
    let e = hover_errors(sensors, 12);
    println!(
        "estimator, white-only GPS error: horizontal {:.3} m (raw GPS {:.3} m)",
        e.horiz_m, e.gps_horiz_m
    );
    assert!(e.horiz_m < 0.5);
}
