//! Flight quality of the in-process closed loop (issue 3 §4): the real plant, the real
//! autopilot, the HIL message values handed across without sockets. Control is judged
//! against ground truth: with ideal sensors the truth itself, with default sensors the truth
//! moved by the GPS's slow error (`common::judge`), the raw truth printed beside. Each case
//! flies in calm air and in a 5 m/s wind with moderate gusts. Each test prints its figures.
//!
//! Where the measurement is far inside the target, a regression guard sits beside
//! the target: about 1.5× the worst measured over the seeds flown, stated as such.

mod common;

use airframe::frames::Euler;
use autopilot::control::TrajectorySetpoint;
use autopilot::flight::{FlightParams, Setpoint};
use common::flight::dispersed;
use common::judge::GpsError;
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::environment::{Gusts, WindConfig};
use sim_plant::sensors::{SensorConfig, SensorPreset};

/// The windy case: 5 m/s of mean wind toward the east, across the 10 m step's north, with
/// moderate Dryden gusts.
fn windy() -> WindConfig {
    WindConfig {
        mean_ned_mps: Vector3::new(0.0, 5.0, 0.0),
        gusts: Gusts::Moderate,
    }
}

fn calm() -> WindConfig {
    WindConfig::default()
}

fn hovering_sim(sensors: SensorPreset, wind: WindConfig, seed: u64) -> Sim {
    hovering_sim_on(
        &airframe::quad_x(),
        FlightParams::default(),
        sensors,
        wind,
        seed,
    )
}

/// `airframe` hovering 10 m up in `wind`, flown on `params`.
fn hovering_sim_on(
    airframe: &airframe::Airframe,
    params: FlightParams,
    sensors: SensorPreset,
    wind: WindConfig,
    seed: u64,
) -> Sim {
    let options = SimOptions {
        sensors: SensorConfig::preset(sensors),
        start_altitude_m: Some(10.0),
        wind,
        ..SimOptions::default()
    };
    Sim::with_options(airframe, airframe, params, seed, options)
}

fn hold(pos_ned_m: Vector3<f64>) -> Setpoint {
    Setpoint::Trajectory(TrajectorySetpoint::position(pos_ned_m, 0.0))
}

/// The position judged: the truth with ideal sensors, the truth moved by the GPS's slow
/// error with any other.
fn judged_pos_ned_m(sim: &Sim, gps: &GpsError, sensors: SensorPreset) -> Vector3<f64> {
    match sensors {
        SensorPreset::Ideal => sim.truth().state.pos_ned_m,
        _ => gps.judged_pos_ned_m(sim),
    }
}

/// Horizontal and vertical RMS, m, of a 60 s hover of the origin after 10 s to settle:
/// judged, and of the raw truth.
struct Hover {
    horiz_m: f64,
    vert_m: f64,
    horiz_raw_m: f64,
    tilt_max_deg: f64,
}

fn hover(sensors: SensorPreset, wind: WindConfig, seed: u64) -> Hover {
    let mut sim = hovering_sim(sensors, wind, seed);
    sim.set_setpoint(hold(Vector3::zeros()));
    let mut gps = GpsError::default_sensors();
    let settle_end = sim.time_s() + 10.0;
    while sim.time_s() < settle_end {
        gps.step(&mut sim);
    }
    // The setpoint is the autopilot's local zero; in truth that is where its first fix put
    // it, at the height the vehicle had then.
    let start = sim
        .local_origin_in_plant_ned()
        .expect("an origin after 10 s");
    let (mut h2, mut v2, mut r2, mut n, mut tilt) = (0.0, 0.0, 0.0, 0.0, 0.0f64);
    for _ in 0..(60 * 250) {
        gps.step(&mut sim);
        let d = judged_pos_ned_m(&sim, &gps, sensors) - start;
        h2 += d.xy().norm_squared();
        v2 += d.z * d.z;
        r2 += (sim.truth().state.pos_ned_m - start).xy().norm_squared();
        n += 1.0;
        tilt = tilt.max(common::flight::thrust_axis_tilt_deg(&sim));
    }
    Hover {
        horiz_m: (h2 / n).sqrt(),
        vert_m: (v2 / n).sqrt(),
        horiz_raw_m: (r2 / n).sqrt(),
        tilt_max_deg: tilt,
    }
}

/// A 60 s hover of the origin, ideal and default sensors, calm and windy, three seeds each.
/// Targets (issue 3): 0.02 m RMS on each axis with ideal sensors in calm air (horizontally
/// that is exactly zero there: nothing pushes the vehicle sideways, so the horizontal case
/// that can fail is the windy one); 0.2 m horizontal and 0.15 m vertical with default
/// sensors. In gusts: 0.5 m horizontal and 0.3 m vertical.
#[test]
fn hover_holds_in_calm_air_and_in_gusts() {
    // (sensors, wind, name, targets horizontal and vertical, guards horizontal and
    // vertical). Measured over seeds 1, 5, 9: ideal calm 3.6e-9 m and 0.0037 m (the guard of
    // 1e-6 m says nothing pushes the vehicle sideways in calm air); ideal windy 0.092-0.138 m
    // and 0.058-0.136 m; default calm 0.097-0.118 m and 0.036-0.084 m (the raw truth 1.1-1.6 m
    // off: the GPS's wander); default windy 0.149-0.166 m and 0.083-0.118 m.
    let cases = [
        (
            SensorPreset::Ideal,
            calm(),
            "calm",
            0.02,
            0.02,
            1e-6,
            0.0056,
        ),
        (SensorPreset::Ideal, windy(), "windy", 0.5, 0.3, 0.21, 0.20),
        (SensorPreset::Default, calm(), "calm", 0.2, 0.15, 0.18, 0.13),
        (
            SensorPreset::Default,
            windy(),
            "windy",
            0.5,
            0.3,
            0.25,
            0.18,
        ),
    ];
    for (sensors, wind, name, target_h, target_v, guard_h, guard_v) in cases {
        let (mut worst_h, mut worst_v) = (0.0f64, 0.0f64);
        for seed in [1, 5, 9] {
            let f = hover(sensors, wind, seed);
            println!(
                "hover 60 s, {sensors:?} sensors, {name}, seed {seed}: horizontal RMS {:.4} m \
                 (raw truth {:.4} m), vertical RMS {:.4} m, tilt up to {:.1}°",
                f.horiz_m, f.horiz_raw_m, f.vert_m, f.tilt_max_deg
            );
            worst_h = worst_h.max(f.horiz_m);
            worst_v = worst_v.max(f.vert_m);
        }
        let what = format!("{sensors:?} sensors, {name}");
        assert!(worst_h < target_h, "{what}: horizontal RMS {worst_h}");
        assert!(worst_v < target_v, "{what}: vertical RMS {worst_v}");
        assert!(
            worst_h < guard_h,
            "{what}: horizontal RMS {worst_h} past its guard"
        );
        assert!(
            worst_v < guard_v,
            "{what}: vertical RMS {worst_v} past its guard"
        );
    }
}

/// A converged hover to start each step test from: 5 s holding the origin.
fn settled(sensors: SensorPreset) -> Sim {
    settled_on(&airframe::quad_x(), FlightParams::default(), sensors)
}

fn settled_on(airframe: &airframe::Airframe, params: FlightParams, sensors: SensorPreset) -> Sim {
    let mut sim = hovering_sim_on(airframe, params, sensors, calm(), 3);
    sim.set_setpoint(hold(Vector3::zeros()));
    sim.run_for(5.0);
    sim
}

/// Fly body rates `rate` at collective `thrust_norm` for `duration_s` from `sim`: the true
/// rate about `axis` against time (with default sensors the gyro's bias, which the estimator
/// learns, is far under the steps' 1 % resolution).
fn rate_step(
    sim: &mut Sim,
    rate: Vector3<f64>,
    thrust_norm: f64,
    axis: usize,
    duration_s: f64,
) -> Vec<(f64, f64)> {
    sim.set_setpoint(Setpoint::Rates {
        rate_radps: rate,
        thrust_norm,
    });
    let t0 = sim.time_s();
    let mut samples = Vec::new();
    while sim.time_s() - t0 < duration_s {
        sim.step();
        samples.push((sim.time_s() - t0, sim.truth().state.rate_body_radps[axis]));
    }
    samples
}

/// Rise time 10→90 % and overshoot of `y(t)` toward `target` from `y0`.
fn step_figures(samples: &[(f64, f64)], y0: f64, target: f64) -> (f64, f64) {
    let span = target - y0;
    let frac = |y: f64| (y - y0) / span;
    let t10 = samples
        .iter()
        .find(|(_, y)| frac(*y) >= 0.1)
        .map(|s| s.0)
        .unwrap_or(f64::NAN);
    let t90 = samples
        .iter()
        .find(|(_, y)| frac(*y) >= 0.9)
        .map(|s| s.0)
        .unwrap_or(f64::NAN);
    let peak = samples
        .iter()
        .map(|(_, y)| frac(*y))
        .fold(f64::MIN, f64::max);
    (t90 - t10, (peak - 1.0).max(0.0))
}

/// When `y(t)` last left the band `target ± band·|target|`, s (0 if it never did after the
/// first sample; the whole run if it ends outside).
fn settling_s(samples: &[(f64, f64)], target: f64, band: f64) -> f64 {
    let outside = |y: f64| (y - target).abs() > band * target.abs();
    match samples.iter().rposition(|&(_, y)| outside(y)) {
        Some(i) if i + 1 < samples.len() => samples[i + 1].0,
        Some(_) => f64::INFINITY,
        None => 0.0,
    }
}

#[test]
fn body_rate_steps_rise_fast_without_overshoot() {
    // 100 °/s roll and pitch steps, 60 °/s yaw, from a converged hover at the hover thrust,
    // judged against the true rate. Roll and pitch: rise (10-90 %) under 50 ms. Yaw crosses
    // 90 % within the first 4 ms frame, on the rotors' spin-up reaction, then sags to 86 %
    // while their drag torque takes over; so its 150 ms rise target is judged as being
    // within 10 % from then on, and its settling within 5 % has a guard at 230 ms (1.5× the
    // 152 ms measured). All: overshoot under 10 %, no sustained oscillation.
    for sensors in [SensorPreset::Ideal, SensorPreset::Default] {
        for (axis, step_dps) in [(0, 100.0), (1, 100.0), (2, 60.0)] {
            let mut sim = settled(sensors);
            let mut rate = Vector3::zeros();
            rate[axis] = f64::to_radians(step_dps);
            // Roll and pitch for 0.25 s (about 25° of rotation), yaw for 0.5 s; collective at
            // quad-x's hover fraction.
            let duration = if axis == 2 { 0.5 } else { 0.25 };
            let samples = rate_step(&mut sim, rate, 0.215, axis, duration);
            let (rise, overshoot) = step_figures(&samples, 0.0, rate[axis]);
            let settle = settling_s(&samples, rate[axis], 0.05);
            let within_10 = settling_s(&samples, rate[axis], 0.10);
            let tail: Vec<f64> = samples
                .iter()
                .filter(|(t, _)| *t > duration - 0.1)
                .map(|s| s.1 / rate[axis])
                .collect();
            let spread = tail.iter().cloned().fold(f64::MIN, f64::max)
                - tail.iter().cloned().fold(f64::MAX, f64::min);
            println!(
                "{sensors:?} sensors, rate step axis {axis} ({step_dps} °/s): rise {:.1} ms, \
                 within 10 % after {:.1} ms, within 5 % after {:.1} ms, overshoot {:.1} %, \
                 last 0.1 s spread {:.1} %",
                rise * 1e3,
                within_10 * 1e3,
                settle * 1e3,
                overshoot * 100.0,
                spread * 100.0
            );
            if axis == 2 {
                assert!(within_10 < 0.15, "yaw within 10 % after {within_10}");
                assert!(
                    settle < 0.23,
                    "yaw within 5 % after {settle}, past its guard"
                );
            } else {
                assert!(rise < 0.05, "rise {rise}");
            }
            assert!(overshoot < 0.10, "overshoot {overshoot}");
            assert!(spread < 0.05, "sustained oscillation");
        }
    }
}

/// hexa-x on its own rate gains (its airframe file's `[params]`): 100 °/s roll and pitch
/// steps overshoot under 10 % and rise (10–90 %) in under 1.5 × its motor lag's own rise,
/// 2.2·τ_m. On quad-x's gains, printed for the record, it overshoots 13 %.
#[test]
fn hexa_x_rate_steps_on_its_own_gains() {
    use autopilot::params::VehicleParams;
    let hexa = airframe::resolve("hexa-x").expect("built in").airframe;
    let own = VehicleParams::for_airframe(&hexa).expect("valid").flight;
    let motor_rise_s = 2.2 * hexa.rotor.tau_motor_s;
    let step = |params: &FlightParams, sensors, axis: usize| {
        let mut sim = settled_on(&hexa, params.clone(), sensors);
        let mut rate = Vector3::zeros();
        rate[axis] = 100f64.to_radians();
        // 0.3 s: about 30° of rotation, the rise and the overshoot well inside it.
        let samples = rate_step(&mut sim, rate, hexa.hover_thrust_fraction(), axis, 0.3);
        step_figures(&samples, 0.0, rate[axis])
    };
    let (rise, overshoot) = step(&FlightParams::default(), SensorPreset::Ideal, 0);
    println!(
        "hexa-x on quad-x's gains, Ideal sensors, roll-rate step 100 °/s: rise {:.1} ms, overshoot {:.1} %",
        rise * 1e3,
        overshoot * 100.0
    );
    for sensors in [SensorPreset::Ideal, SensorPreset::Default] {
        for (axis, name) in [(0, "roll"), (1, "pitch")] {
            let (rise, overshoot) = step(&own, sensors, axis);
            println!(
                "hexa-x on its own gains, {sensors:?} sensors, {name}-rate step 100 °/s: rise {:.1} ms ({:.2} × 2.2·τ_m = {:.0} ms), overshoot {:.1} %",
                rise * 1e3,
                rise / motor_rise_s,
                motor_rise_s * 1e3,
                overshoot * 100.0
            );
            assert!(rise < 1.5 * motor_rise_s, "{name}: rise {rise}");
            assert!(overshoot < 0.10, "{name}: overshoot {overshoot}");
        }
    }
}

#[test]
fn roll_attitude_step_settles_in_under_0_6_s() {
    for sensors in [SensorPreset::Ideal, SensorPreset::Default] {
        let mut sim = settled(sensors);
        let target = 20f64.to_radians();
        sim.set_setpoint(Setpoint::Attitude(autopilot::control::AttitudeSetpoint {
            q_sp: Euler {
                roll_rad: target,
                pitch_rad: 0.0,
                yaw_rad: 0.0,
            }
            .to_quaternion(),
            thrust_norm: 0.215 / target.cos(),
            yaw_rate_ff_radps: 0.0,
        }));
        let t0 = sim.time_s();
        let (mut settle, mut worst_est_err) = (0.0, 0.0f64);
        while sim.time_s() - t0 < 1.5 {
            sim.step();
            let roll = sim.truth().euler().roll_rad;
            let est_err = Euler::from_quaternion(&sim.estimate().attitude).roll_rad - roll;
            worst_est_err = worst_est_err.max(est_err.abs());
            if ((roll - target) / target).abs() > 0.02 {
                settle = sim.time_s() - t0;
            }
        }
        println!(
            "{sensors:?} sensors, 20° roll step: within 2 % (true roll) after {:.3} s; estimated \
             roll off by up to {:.3}°",
            settle,
            worst_est_err.to_degrees()
        );
        assert!(settle < 0.6);
    }
}

/// A 10 m step north from a converged hover, four ways (ideal and default sensors, calm
/// and windy), judged as the hovers are. Targets (issue 3): overshoot under 5 %, within
/// 0.5 m after 4 s, here within it from then on. In gusts, with 5 m/s across the step, the
/// target is within 1 m from 4 s on: the crosswind pushes the vehicle 0.6 m aside while it
/// accelerates (printed).
#[test]
fn ten_metre_position_step() {
    for (sensors, wind, name, band_m) in [
        (SensorPreset::Ideal, calm(), "calm", 0.5),
        (SensorPreset::Default, calm(), "calm", 0.5),
        (SensorPreset::Ideal, windy(), "windy", 1.0),
        (SensorPreset::Default, windy(), "windy", 1.0),
    ] {
        let mut sim = hovering_sim(sensors, wind, 3);
        sim.set_setpoint(hold(Vector3::zeros()));
        let mut gps = GpsError::default_sensors();
        let settle_end = sim.time_s() + 10.0;
        while sim.time_s() < settle_end {
            gps.step(&mut sim);
        }
        let target = sim.local_origin_in_plant_ned().unwrap() + Vector3::new(10.0, 0.0, 0.0);
        let start = judged_pos_ned_m(&sim, &gps, sensors);
        sim.set_setpoint(hold(Vector3::new(10.0, 0.0, 0.0)));
        let t0 = sim.time_s();
        let (mut peak, mut aside, mut last_outside) = (0.0f64, 0.0f64, 0.0);
        while sim.time_s() - t0 < 12.0 {
            gps.step(&mut sim);
            let t = sim.time_s() - t0;
            let off = judged_pos_ned_m(&sim, &gps, sensors) - target;
            peak = peak.max(off.x);
            aside = aside.max(off.y.abs());
            if off.norm() > band_m {
                last_outside = t;
            }
        }
        let overshoot = peak.max(0.0) / (target - start).x;
        println!(
            "{sensors:?} sensors, {name}, 10 m step: overshoot {:.2} %, within {band_m} m \
             from {last_outside:.2} s on, up to {aside:.2} m aside",
            overshoot * 100.0
        );
        assert!(
            overshoot < 0.05,
            "{sensors:?}, {name}: overshoot {overshoot}"
        );
        assert!(
            last_outside < 4.0,
            "{sensors:?}, {name}: outside {band_m} m at {last_outside} s"
        );
    }
}

#[test]
fn attitude_recovery_from_sixty_degrees() {
    // From a converged hover holding its position, the plant's attitude is set 60° off about
    // roll, pitch and a diagonal axis. The thrust axis is back on its setpoint's (within 5°,
    // and staying so) within 0.8 s: a guard, 1.5× the worst 0.55 s measured. The position
    // hold then tilts up to 25° to brake the sideways speed the upset gave; level (< 5°, and
    // staying so) within the 2 s target (1.53-1.63 s measured; the first frame under 5° comes
    // at 0.3-0.4 s, before that braking), losing < 2 m of altitude (guard 0.3 m, 1.5× the
    // worst 0.19 m).
    let (mut worst_tracking, mut worst_lost) = (0.0f64, 0.0f64);
    for axis in [
        Vector3::x(),
        Vector3::y(),
        Vector3::new(1.0, 1.0, 0.0).normalize(),
    ] {
        let mut sim = settled(SensorPreset::Ideal);
        let mut x = sim.truth().state;
        let upset = nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_normalize(axis),
            60f64.to_radians(),
        );
        x.att = *(sim.truth().state.attitude() * upset).quaternion();
        sim.plant_mut().set_state(x);
        let alt0 = -sim.truth().state.pos_ned_m.z;
        let t0 = sim.time_s();
        // The starts of the last runs within 5° of the setpoint's thrust axis and of level.
        let (mut tracking_since, mut level_since, mut lowest) = (None, None, alt0);
        let since = |run: &mut Option<f64>, inside: bool, t: f64| {
            if !inside {
                *run = None;
            } else if run.is_none() {
                *run = Some(t);
            }
        };
        while sim.time_s() - t0 < 4.0 {
            sim.step();
            let t = sim.truth();
            lowest = lowest.min(-t.state.pos_ned_m.z);
            let axis_now = t.state.attitude() * Vector3::z();
            let sp = sim
                .core()
                .trace()
                .attitude
                .expect("an attitude setpoint")
                .q_sp;
            let off_sp = axis_now.angle(&(sp * Vector3::z()));
            let tilt = axis_now.angle(&Vector3::z());
            let now = sim.time_s() - t0;
            since(&mut tracking_since, off_sp < 5f64.to_radians(), now);
            since(&mut level_since, tilt < 5f64.to_radians(), now);
        }
        let tracking = tracking_since.unwrap_or(f64::INFINITY);
        let level = level_since.unwrap_or(f64::INFINITY);
        let lost = alt0 - lowest;
        println!(
            "60° upset about {axis:?}: on its setpoint from {tracking:.2} s on, level from \
             {level:.2} s on, lost {lost:.2} m"
        );
        assert!(level < 2.0, "not level within 2 s");
        assert!(lost < 2.0, "lost too much altitude");
        worst_tracking = worst_tracking.max(tracking);
        worst_lost = worst_lost.max(lost);
    }
    assert!(
        worst_tracking < 0.8,
        "on its setpoint after {worst_tracking} s, past its guard"
    );
    assert!(worst_lost < 0.3, "lost {worst_lost} m, past its guard");
}

/// One dispersed plant's hover: its worst true distance from the held point over 10 s,
/// after it aligned on the ground, climbed to 10 m and had 10 s to settle.
fn dispersed_hover(trial: u64, wind: WindConfig) -> f64 {
    // 1σ: mass 15 %, Ixx/Iyy/Izz 25 % each, kT 20 %; the autopilot keeps the nominal airframe.
    let nominal = airframe::quad_x();
    let mut rng = sim_plant::rng::stream(trial, 1000);
    let mut a = nominal.clone();
    a.mass_kg *= dispersed(&mut rng, 0.15);
    for i in 0..3 {
        a.inertia_kgm2[(i, i)] *= dispersed(&mut rng, 0.25);
    }
    a.rotor.kt *= dispersed(&mut rng, 0.20);
    let options = SimOptions {
        sensors: SensorConfig::preset(SensorPreset::Ideal),
        start_altitude_m: None,
        wind,
        ..SimOptions::default()
    };
    let mut sim = Sim::with_options(&a, &nominal, FlightParams::default(), trial, options);
    sim.run_for(1.0);
    let above = Vector3::new(0.0, 0.0, -10.0);
    sim.set_setpoint(hold(above));
    let upright = |sim: &Sim| {
        let t = sim.truth();
        let tilt = (t.state.attitude() * Vector3::z()).angle(&Vector3::z());
        t.state.is_finite() && tilt < std::f64::consts::FRAC_PI_2
    };
    for _ in 0..(10 * 250) {
        sim.step();
        assert!(upright(&sim), "trial {trial} diverged in the climb");
        // The land detector's part: airborne once the estimate has climbed half a metre.
        if sim.estimate().pos_ned_m.z < -0.5 {
            sim.set_in_air(true);
        }
    }
    let Some(origin) = sim.local_origin_in_plant_ned().map(|o| o + above) else {
        let t = sim.truth();
        panic!(
            "trial {trial}: no estimator origin after 11 s; truth pd {:.2}, flags {:?} (mass ×{:.2}, kT ×{:.2})",
            t.state.pos_ned_m.z,
            sim.estimate().flags,
            a.mass_kg / nominal.mass_kg,
            a.rotor.kt / nominal.rotor.kt
        );
    };
    let mut worst: f64 = 0.0;
    for _ in 0..(10 * 250) {
        sim.step();
        let d = sim.truth().state.pos_ned_m - origin;
        let off = d.norm();
        assert!(
            upright(&sim) && off < 10.0,
            "trial {trial} diverged: {off} m off"
        );
        worst = worst.max(off);
    }
    worst
}

/// 100 dispersed plants hover, in calm air and in gusts (ideal sensors, judged against the
/// truth). Calm: all within the 1 m target, and within 0.063 m (a guard, 1.5× the worst
/// 0.041 m measured). Windy: all within 3 m (1.5× the worst 2.03 m measured) and at least 86
/// within 1 m (91 measured). The autopilot flies the nominal airframe's drag model; a
/// lighter plant feels more drag per kilogram, so its estimate of the wind is off, and its
/// hover in gusts with it.
#[test]
fn hundred_dispersed_plants_all_hold_hover() {
    for (wind, name) in [(calm(), "calm"), (windy(), "windy")] {
        let offs: Vec<f64> = (0..100u64)
            .map(|trial| dispersed_hover(trial, wind))
            .collect();
        let worst = offs.iter().cloned().fold(0.0, f64::max);
        let within_1m = offs.iter().filter(|&&o| o < 1.0).count();
        let mut sorted = offs.clone();
        sorted.sort_by(f64::total_cmp);
        println!(
            "100 dispersed trials, {name}: worst hover deviation {worst:.3} m (trial {}), median \
             {:.3} m, 90th percentile {:.3} m, {within_1m} within 1 m",
            offs.iter().position(|&o| o == worst).unwrap(),
            sorted[50],
            sorted[90],
        );
        if wind.gusts == Gusts::None {
            assert_eq!(within_1m, 100, "{name}: all within the 1 m target");
            assert!(worst < 0.063, "{name}: {worst:.3} m, past its guard");
        } else {
            assert!(worst < 3.0, "{name}: {worst:.3} m, past its guard");
            assert!(
                within_1m >= 86,
                "{name}: {within_1m} within 1 m, under its guard"
            );
        }
    }
}

#[test]
fn same_seed_same_flight_bit_for_bit() {
    let fly = |seed: u64| {
        let mut sim = hovering_sim(SensorPreset::Default, calm(), seed);
        sim.set_setpoint(hold(Vector3::new(3.0, -2.0, -1.0)));
        sim.run_for(8.0);
        let t = sim.truth();
        (t.state.components(), sim.estimate().pos_ned_m)
    };
    assert_eq!(fly(21), fly(21));
    assert_ne!(fly(21).0, fly(22).0);
}
