//! A whole vehicle started in the air (`SimOptions::start_altitude_m` on
//! `Sim::with_vehicle`, which calls `Vehicle::start_airborne`): armed, holding where it first
//! fixes its position, without a takeoff. Default sensors, judged against the truth moved by
//! the GPS's slow error (`common::judge`), the raw truth printed beside.

mod common;

use autopilot::commander::Mode;
use autopilot::params::VehicleParams;
use common::judge::GpsError;
use quadsitl::sim::{Sim, SimOptions};

/// When the GPS-error judge has settled, s of simulated time.
const JUDGE_SETTLED_S: f64 = 5.0;

/// Largest judged and raw distance from the hold point over `seconds`, and whether the
/// vehicle stayed armed in AUTO.LOITER throughout.
fn hold_from_the_air(seed: u64, seconds: f64) -> (f64, f64, bool) {
    hold_on(&airframe::quad_x(), false, seed, seconds)
}

/// As [`hold_from_the_air`] on `plant` (the vehicle flying the nominal quad-x), the plant
/// held still until the estimate is valid when `held`; `seconds` count from the release.
fn hold_on(plant: &airframe::Airframe, held: bool, seed: u64, seconds: f64) -> (f64, f64, bool) {
    let options = SimOptions {
        start_altitude_m: Some(10.0),
        ..SimOptions::default()
    };
    let nominal = airframe::quad_x();
    let mut sim = Sim::with_vehicle(plant, &nominal, VehicleParams::default(), seed, options);
    if held {
        assert!(
            sim.hold_until_estimated(15.0),
            "seed {seed}: a valid estimate"
        );
    }
    let start_s = sim.time_s();
    let seconds = start_s + seconds;
    let mut gps = GpsError::default_sensors();
    let (mut worst, mut worst_raw, mut held) = (0.0f64, 0.0f64, true);
    let mut hold_point = None;
    while sim.time_s() < seconds {
        gps.step(&mut sim);
        let v = sim.vehicle_mut().unwrap();
        held &= v.armed() && v.mode() == Mode::Loiter;
        // The hold point is where the estimate first has a local origin.
        if hold_point.is_none() {
            hold_point = sim.estimated_pos_in_plant_ned();
        }
        // The judge's low-pass starts from one fix, white noise and all: it has settled after
        // its time constant (5 s), as the hovers of `flight_quality` settle 10 s before theirs.
        if let Some(p) = hold_point.filter(|_| sim.time_s() >= start_s + JUDGE_SETTLED_S) {
            worst = worst.max((gps.judged_pos_ned_m(&sim) - p).norm());
        }
        if let Some(p) = hold_point {
            worst_raw = worst_raw.max((sim.truth().state.pos_ned_m - p).norm());
        }
    }
    assert!(hold_point.is_some(), "seed {seed}: no local origin");
    (worst, worst_raw, held)
}

/// 20 s from 10 m up, three seeds: armed in AUTO.LOITER throughout, within the 1 m hold bound
/// of where it first fixed its position (judged from 5 s on), and the raw truth, GPS error
/// and all, within 3 m throughout: no divergence.
#[test]
fn a_vehicle_started_ten_metres_up_holds_within_a_metre_for_twenty_seconds() {
    for seed in [1, 2, 3] {
        let (worst, raw, held) = hold_from_the_air(seed, 20.0);
        println!(
            "seed {seed}: within {worst:.3} m of the hold point (raw truth {raw:.3} m), held {held}"
        );
        assert!(held, "seed {seed}: disarmed or left AUTO.LOITER");
        assert!(worst < 1.0, "seed {seed}: {worst:.3} m from the hold point");
        assert!(
            raw < 3.0,
            "seed {seed}: the truth {raw:.3} m from the hold point"
        );
    }
}

/// The vehicle's first notice says how it started, and it is never on the ground.
#[test]
fn a_vehicle_started_in_the_air_says_so_and_is_not_landed() {
    let af = airframe::quad_x();
    let options = SimOptions {
        start_altitude_m: Some(10.0),
        ..SimOptions::default()
    };
    let mut sim = Sim::with_vehicle(&af, &af, VehicleParams::default(), 4, options);
    let mut landed_frames = 0;
    for _ in 0..(5 * 250) {
        sim.step();
        let status = sim.vehicle_mut().unwrap().status();
        landed_frames += usize::from(status.landed == autopilot::status::LandedState::OnGround);
    }
    let notices = sim.vehicle_mut().unwrap().take_notices();
    assert!(
        notices[0].text.contains("started in the air"),
        "{:?}",
        notices[0]
    );
    assert_eq!(landed_frames, 0);
    assert!((-sim.truth().state.pos_ned_m.z - 10.0).abs() < 1.0);
}

/// A plant 30 % stronger than the vehicle's model (kT × 1.3, as a Monte Carlo draw may be),
/// started in the air: let go the moment it starts, it climbs on the nominal hover thrust for
/// the seconds the estimator aligns (printed); held until the estimate is valid, it holds
/// within the 1 m bound like the nominal plant.
#[test]
fn a_plant_held_until_the_estimate_is_valid_holds_whatever_its_thrust() {
    let mut strong = airframe::quad_x();
    strong.rotor.kt *= 1.3;
    let (free, free_raw, _) = hold_on(&strong, false, 1, 20.0);
    println!("kT × 1.3, let go at once: within {free:.2} m (raw {free_raw:.2} m)");
    for seed in [1, 2] {
        let (worst, raw, held) = hold_on(&strong, true, seed, 20.0);
        println!("kT × 1.3, held first, seed {seed}: within {worst:.3} m (raw {raw:.3} m)");
        assert!(held, "seed {seed}: disarmed or left AUTO.LOITER");
        assert!(worst < 1.0, "seed {seed}: {worst:.3} m from the hold point");
    }
}
