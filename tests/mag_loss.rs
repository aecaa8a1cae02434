//! No magnetometer from power-on (SYS_HAS_MAG 0, the plant's magnetometer off), the vehicle
//! facing a random heading: it arms in Altitude mode, climbs, is flown 20 m on the sticks,
//! and finds its heading from GPS velocity on the way (the yaw GSF); then the position modes
//! are there and it holds. Judged against the plant's truth, in the in-process loop.

mod common;

use airframe::frames::Euler;
use autopilot::commander::{Command, CommandResult, Mode};
use autopilot::params::VehicleParams;
use autopilot::vehicle::Sticks;
use common::flight::command;
use nalgebra::{UnitQuaternion, Vector3};
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::faults::{Fault, SensorFault, SensorKind};

/// Fly the sticks for `seconds` (sent at 50 Hz), calling `each` every frame; stop early
/// when it says so.
fn sticks_for(sim: &mut Sim, sticks: Sticks, seconds: f64, mut each: impl FnMut(&mut Sim) -> bool) {
    let end = sim.time_s() + seconds;
    while sim.time_s() < end {
        let t = (sim.time_s() * 1e6) as u64;
        sim.vehicle_mut().unwrap().on_sticks(sticks, t);
        for _ in 0..5 {
            sim.step();
            if each(sim) {
                return;
            }
        }
    }
}

fn yaw_error_deg(sim: &Sim) -> f64 {
    let truth = sim.truth().euler().yaw_rad;
    let est = Euler::from_quaternion(&sim.estimate().attitude).yaw_rad;
    let d = (est - truth).to_degrees();
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// What one flight measured.
#[derive(Debug)]
struct Figures {
    /// The heading error at arming, deg (anything: no compass), and whether the estimate
    /// claimed to know it.
    at_arming_deg: f64,
    known_at_arming: bool,
    /// How far the vehicle had flown (truth, horizontally) when its heading was found, m.
    found_after_m: Option<f64>,
    /// The heading error at the end of the 20 m leg, deg.
    after_leg_deg: f64,
    /// Drift over 10 s of AUTO.LOITER after the leg, m.
    hold_drift_m: f64,
}

fn fly(true_heading_deg: f64, seed: u64) -> Figures {
    let mut params = VehicleParams::default();
    params.flight.ekf.has_mag = false;
    let af = airframe::quad_x();
    let mut sim = Sim::with_vehicle(&af, &af, params, seed, SimOptions::default());
    let mag_off = Fault::sensor(SensorKind::Mag, 0, SensorFault::Off);
    sim.plant_mut().apply_fault(mag_off).expect("mag off");
    let mut state = sim.truth().state;
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), true_heading_deg.to_radians());
    state.att = *(turn * UnitQuaternion::from_quaternion(state.att)).quaternion();
    sim.plant_mut().set_state(state);

    while !sim.estimate().flags.alt_valid {
        sim.step();
        assert!(sim.time_s() < 20.0, "an altitude");
    }
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::AltCtl)),
        CommandResult::Accepted
    );
    while !sim.vehicle_mut().unwrap().status().health.prearm {
        sim.step();
        assert!(sim.time_s() < 20.0, "ready to arm without a compass");
    }
    let at_arming_deg = yaw_error_deg(&sim);
    let known_at_arming = sim.estimate().heading_aligned;
    assert_eq!(
        command(&mut sim, Command::Arm { force: false }),
        CommandResult::Accepted
    );
    // A position mode is refused while the heading is unknown.
    let climb = Sticks {
        throttle: 0.8,
        ..Sticks::CENTRE
    };
    sticks_for(&mut sim, climb, 20.0, |s| {
        -s.truth().state.pos_ned_m.z > 10.0
    });
    assert_ne!(
        command(&mut sim, Command::SetMode(Mode::PosCtl)),
        CommandResult::Accepted,
        "no position mode without a heading"
    );
    sim.vehicle_mut().unwrap().take_notices();
    let start = sim.truth().state.pos_ned_m;
    let forward = Sticks {
        pitch: 0.4,
        ..Sticks::CENTRE
    };
    let mut found_after_m = None;
    sticks_for(&mut sim, forward, 30.0, |s| {
        let flown = (s.truth().state.pos_ned_m - start).xy().norm();
        let found = s
            .vehicle_mut()
            .unwrap()
            .take_notices()
            .iter()
            .any(|n| n.text.contains("Heading found"));
        if found && found_after_m.is_none() {
            found_after_m = Some(flown);
        }
        flown >= 20.0
    });
    sticks_for(&mut sim, Sticks::CENTRE, 4.0, |_| false);
    let after_leg_deg = yaw_error_deg(&sim);
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::Loiter)),
        CommandResult::Accepted,
        "a position mode once the heading is found"
    );
    sim.run_for(10.0);
    let held = sim.truth().state.pos_ned_m;
    sim.run_for(10.0);
    let hold_drift_m = (sim.truth().state.pos_ned_m - held).xy().norm();
    Figures {
        at_arming_deg,
        known_at_arming,
        found_after_m,
        after_leg_deg,
        hold_drift_m,
    }
}

#[test]
fn the_heading_is_found_from_gps_velocity_on_a_20_m_leg() {
    for (i, heading) in [137.0, -100.0, 15.0, -170.0].into_iter().enumerate() {
        let f = fly(heading, 40 + i as u64);
        println!("facing {heading}°: {f:?}");
        assert!(
            !f.known_at_arming && (f.at_arming_deg.abs() > 10.0 || heading.abs() < 10.0),
            "unknown at arming: {f:?}"
        );
        assert!(
            f.found_after_m.is_some_and(|m| m < 20.0),
            "found on the leg: {f:?}"
        );
        assert!(f.after_leg_deg.abs() < 10.0, "heading within 10°: {f:?}");
        // What a hold with a compass drifts too: the GPS's own wander over 10 s is 0.44 m
        // per axis 1 σ (1 m, τ 100 s).
        assert!(f.hold_drift_m < 1.0, "holds: {f:?}");
    }
}
