//! In-process flights the fault tests share.
#![allow(dead_code)]

use airframe::Airframe;
use autopilot::commander::{Command, CommandResult, Mode};
use autopilot::params::VehicleParams;
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::environment::{Gusts, WindConfig};
use sim_plant::sensors::{SensorConfig, SensorPreset};

/// A command to the vehicle at the present simulated time.
pub fn command(sim: &mut Sim, cmd: Command) -> CommandResult {
    let t = (sim.time_s() * 1e6) as u64;
    sim.vehicle_mut().expect("vehicle").command(cmd, t)
}

/// The plant `plant` flown by a vehicle on the nominal quad-x with `params`: ready, armed,
/// taken off to `height_m` above home and holding there (AUTO.LOITER).
pub fn take_off_to(
    plant: &Airframe,
    params: VehicleParams,
    options: SimOptions,
    seed: u64,
    height_m: f64,
) -> Sim {
    take_off_on(plant, &airframe::quad_x(), params, options, seed, height_m)
}

/// As [`take_off_to`], the vehicle flying its own model `autopilot` of the plant.
pub fn take_off_on(
    plant: &Airframe,
    autopilot: &Airframe,
    params: VehicleParams,
    options: SimOptions,
    seed: u64,
    height_m: f64,
) -> Sim {
    let mut sim = Sim::with_vehicle(plant, autopilot, params, seed, options);
    while !sim.vehicle_mut().unwrap().status().health.prearm {
        sim.step();
        assert!(sim.time_s() < 10.0, "ready to arm");
    }
    let home = sim.vehicle_mut().unwrap().home().expect("home").position;
    assert_eq!(
        command(&mut sim, Command::Arm { force: false }),
        CommandResult::Accepted
    );
    let to = Command::Takeoff {
        alt_amsl_m: Some(home.alt_amsl_m + height_m),
    };
    assert_eq!(command(&mut sim, to), CommandResult::Accepted);
    while sim.vehicle_mut().unwrap().mode() != Mode::Loiter {
        sim.step();
        assert!(sim.time_s() < 40.0, "takeoff completes");
    }
    sim
}

/// Command a go-to `north_m`, `east_m` from home at the present altitude (DO_REPOSITION).
pub fn reposition_from_home(sim: &mut Sim, north_m: f64, east_m: f64) {
    let home = sim.vehicle_mut().unwrap().home().expect("home").position;
    let to = home.offset_ned(&nalgebra::Vector3::new(north_m, east_m, 0.0));
    let go = Command::Reposition {
        lat_deg: to.lat_deg,
        lon_deg: to.lon_deg,
        alt_amsl_m: None,
        yaw_rad: None,
    };
    assert_eq!(command(sim, go), CommandResult::Accepted);
}

/// A truncated (±2σ) Gaussian factor 1 + σ·n.
pub fn dispersed(rng: &mut sim_plant::rng::Rng, sigma: f64) -> f64 {
    loop {
        let n = sim_plant::rng::normal(rng);
        if n.abs() <= 2.0 {
            return 1.0 + sigma * n;
        }
    }
}

/// `sensors`, a mean wind `mean_ned_mps` (toward) and moderate Dryden gusts.
pub fn gusty(mean_ned_mps: Vector3<f64>, sensors: SensorPreset) -> SimOptions {
    SimOptions {
        sensors: SensorConfig::preset(sensors),
        wind: WindConfig {
            mean_ned_mps,
            gusts: Gusts::Moderate,
        },
        ..SimOptions::default()
    }
}

/// The nominal quad-x on default parameters, taken off to `height_m` and holding.
pub fn quad_holding(options: SimOptions, seed: u64, height_m: f64) -> Sim {
    let af = airframe::quad_x();
    take_off_to(&af, VehicleParams::default(), options, seed, height_m)
}

/// A mission waypoint `north_m`, `east_m` from `home`, `height_m` above home, flown
/// through (no hold, the default acceptance radius).
pub fn waypoint(
    home: &airframe::frames::Geodetic,
    north_m: f64,
    east_m: f64,
    height_m: f64,
) -> missions::MissionItem {
    use missions::{Altitude, GlobalPosition, MissionItem, Waypoint};
    let p = home.offset_ned(&Vector3::new(north_m, east_m, 0.0));
    MissionItem::Waypoint(Waypoint {
        position: GlobalPosition {
            lat_deg: p.lat_deg,
            lon_deg: p.lon_deg,
            alt: Altitude::AboveHome(height_m),
        },
        hold_s: 0.0,
        acceptance_radius_m: None,
        yaw_deg: None,
    })
}

/// The true angle of the thrust axis (body z) from vertical, deg.
pub fn thrust_axis_tilt_deg(sim: &Sim) -> f64 {
    let z = sim.truth().state.attitude() * Vector3::z();
    z.z.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Steps `sim` until `done` or `limit_s` of simulated time; the time it came true, s.
pub fn run_until(
    sim: &mut Sim,
    limit_s: f64,
    mut done: impl FnMut(&mut Sim) -> bool,
) -> Option<f64> {
    let end = sim.time_s() + limit_s;
    while sim.time_s() < end {
        sim.step();
        if done(sim) {
            return Some(sim.time_s());
        }
    }
    None
}

/// Whether a notice since the last call says `text` (the notices are taken).
pub fn notices_contain(sim: &mut Sim, text: &str) -> bool {
    sim.vehicle_mut()
        .expect("vehicle")
        .take_notices()
        .iter()
        .any(|n| n.text.contains(text))
}

/// Where the vehicle set its home.
pub fn home_position(sim: &mut Sim) -> airframe::frames::Geodetic {
    sim.vehicle_mut()
        .expect("vehicle")
        .home()
        .expect("home")
        .position
}

/// Appends the mission items reported reached since the last call to `reached`.
pub fn collect_reached(sim: &mut Sim, reached: &mut Vec<u16>) {
    for e in sim.vehicle_mut().expect("vehicle").take_nav_events() {
        if let autopilot::navigator::NavEvent::ItemReached(i) = e {
            reached.push(i);
        }
    }
}

/// Hands the vehicle one offboard setpoint, stamped now.
pub fn send_offboard(sim: &mut Sim, setpoint: autopilot::flight::Setpoint) {
    let t = (sim.time_s() * 1e6) as u64;
    sim.vehicle_mut().expect("vehicle").on_offboard(setpoint, t);
}

/// Streams `setpoint` at 50 Hz for `seconds`, calling `probe` with the time since the start
/// after each 20 ms.
pub fn stream_offboard(
    sim: &mut Sim,
    setpoint: autopilot::flight::Setpoint,
    seconds: f64,
    mut probe: impl FnMut(&Sim, f64),
) {
    let t0 = sim.time_s();
    for _ in 0..(seconds / 0.02).round() as usize {
        send_offboard(sim, setpoint);
        for _ in 0..5 {
            sim.step();
        }
        probe(sim, sim.time_s() - t0);
    }
}

/// 2 m/s north `height_m` above the estimator's origin, velocity only in the horizontal, as
/// MAVSDK's set_velocity_ned sends it.
pub fn north_2_mps(height_m: f64) -> autopilot::flight::Setpoint {
    use autopilot::control::TrajectorySetpoint;
    autopilot::flight::Setpoint::Trajectory(TrajectorySetpoint {
        vel_ned_mps: Vector3::new(2.0, 0.0, 0.0),
        pos_ned_m: Vector3::new(f64::NAN, f64::NAN, -height_m),
        ..TrajectorySetpoint::default()
    })
}
