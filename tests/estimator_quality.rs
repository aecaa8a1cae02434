//! The estimator against ground truth in the closed loop (issue 3 §1): default sensors,
//! a fixed seed, hovering at 10 m for 60 s after convergence. Each test prints its figures.

use airframe::frames::Euler;
use autopilot::control::TrajectorySetpoint;
use autopilot::flight::{FlightParams, Setpoint};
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
    let delay_s = 0.1;
    let mut truth_history: std::collections::VecDeque<(f64, Vector3<f64>)> = Default::default();
    for _ in 0..(60 * 250) {
        sim.step();
        let t = sim.truth();
        let e = sim.estimate();
        let (te, ee) = (t.euler, Euler::from_quaternion(&e.attitude));
        rp.push((te.roll_rad - ee.roll_rad).to_degrees());
        rp.push((te.pitch_rad - ee.pitch_rad).to_degrees());
        yaw.push(wrap(te.yaw_rad - ee.yaw_rad).to_degrees());
        vel.push((t.vel_ned_mps - e.vel_ned_mps).norm());
        let est_pos = sim.estimated_pos_in_plant_ned().expect("origin");
        alt.push(est_pos.z - t.state.pos_ned_m.z);
        horiz.push((est_pos - t.state.pos_ned_m).xy().norm());
        truth_history.push_back((sim.time_s(), t.state.pos_ned_m));
        while truth_history.len() > 100 {
            truth_history.pop_front();
        }
        // Raw fixes as the autopilot got them, each against the truth they describe.
        if let Some(fix) = sim.last_gps_fix() {
            let fix_ned = sim.plant_mut().home().ned_to(&airframe::frames::Geodetic {
                lat_deg: fix.lat_deg,
                lon_deg: fix.lon_deg,
                alt_amsl_m: fix.alt_amsl_m,
            });
            let described = truth_history
                .iter()
                .min_by(|x, y| {
                    (x.0 - (sim.time_s() - delay_s))
                        .abs()
                        .total_cmp(&(y.0 - (sim.time_s() - delay_s)).abs())
                })
                .map(|s| s.1)
                .unwrap();
            gps_err.push((fix_ned - described).xy().norm());
            gps_fixes.push(fix_ned);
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

#[test]
fn default_sensors_hover_meets_the_estimator_targets() {
    let e = hover_errors(SensorConfig::preset(SensorPreset::Default), 11);
    println!(
        "estimator, default sensors, 60 s hover: roll/pitch {:.3}°, yaw {:.3}°, velocity {:.3} m/s, altitude {:.3} m, \
         horizontal {:.3} m (raw GPS {:.3} m), successive-difference RMS {:.3} m vs GPS {:.3} m ({:.1}× smoother)",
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
    assert!(e.roll_pitch_deg < 0.5);
    assert!(e.yaw_deg < 2.0);
    assert!(e.vel_mps < 0.2);
    assert!(e.alt_m < 0.3);
    assert!(e.horiz_m <= e.gps_horiz_m, "adds to the GPS error");
    assert!(
        e.gps_step_m / e.est_step_m >= 3.0,
        "not smoother than the fixes"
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
