//! The flight the vectors are recorded from: the bare flight core in process, started
//! hovering 10 m up, the plant held still until the estimate is valid (the loops idle and
//! reset meanwhile), then let go and flown through position and heading steps that work every
//! loop — the velocity and tilt limits, the rate limits, and the allocator's yaw saturation.

use airframe::Airframe;
use airframe::frames::Euler;
use autopilot::control::TrajectorySetpoint;
use autopilot::flight::{FlightParams, Setpoint};
use nalgebra::Vector3;
use sim_plant::sensors::{SensorConfig, SensorPreset};

use crate::feed::FrameSink;
use crate::sim::{Sim, SimOptions};

/// Where the flight starts, m above home.
const START_HEIGHT_M: f64 = 10.0;
/// How long the estimator may take to align with the plant held still, s.
const ESTIMATE_WITHIN_S: f64 = 30.0;

/// The legs: seconds flown, the target's offset from the release point (NED m), and the
/// heading change from the release heading (degrees).
const LEGS: [(f64, [f64; 3], f64); 3] = [
    (2.0, [0.0, 0.0, 0.0], 0.0),
    (4.0, [6.0, 0.0, -2.0], 0.0),
    (4.0, [6.0, 4.0, -2.0], 120.0),
];

/// The flight in one line, for the header.
pub const DESCRIPTION: &str = "in process, from a hover 10 m up once the estimate is valid: \
    hold 2 s, step 6 m north and 2 m up for 4 s, then 4 m east with a 120 deg heading change \
    for 4 s";

/// Flies the vector flight on `airframe` (plant and autopilot alike), feeding `sink` every
/// frame after the release; the frames of the hold are not fed. Returns the simulator at the
/// end, or why the flight could not start.
pub fn fly(
    airframe: &Airframe,
    params: FlightParams,
    seed: u64,
    sensors: SensorPreset,
    sink: &mut impl FrameSink,
) -> Result<Sim, String> {
    let options = SimOptions {
        sensors: SensorConfig::preset(sensors),
        start_altitude_m: Some(START_HEIGHT_M),
        ..SimOptions::default()
    };
    let mut sim = Sim::with_options(airframe, airframe, params, seed, options);
    if !sim.hold_until_estimated(ESTIMATE_WITHIN_S) {
        return Err(format!(
            "the estimate was not valid within {ESTIMATE_WITHIN_S} s of simulated time"
        ));
    }
    let est = sim.estimate();
    let yaw0 = Euler::from_quaternion(&est.attitude).yaw_rad;
    let mut end_s = sim.time_s();
    for (seconds, offset, yaw_deg) in LEGS {
        let target = est.pos_ned_m + Vector3::from(offset);
        let sp = TrajectorySetpoint::position(target, yaw0 + yaw_deg.to_radians());
        sim.set_setpoint(Setpoint::Trajectory(sp));
        end_s += seconds;
        while sim.time_s() < end_s {
            sim.step_with(sink);
        }
    }
    Ok(sim)
}
