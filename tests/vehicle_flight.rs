//! The whole vehicle in the in-process closed loop: ready to arm, arm, take off, hold, land
//! and disarm by itself — commander, navigator and flight core together, default sensors.

use autopilot::commander::{Command, CommandResult, Mode};
use autopilot::params::VehicleParams;
use autopilot::status::LandedState;
use quadsitl::sim::{Sim, SimOptions};

mod common;
use common::flight::{
    collect_reached, command, home_position, north_2_mps, notices_contain, run_until,
    send_offboard, stream_offboard, waypoint,
};

fn sim() -> Sim {
    let af = airframe::resolve("quad-x").expect("built-in").airframe;
    Sim::with_vehicle(&af, &af, VehicleParams::default(), 7, SimOptions::default())
}

/// True height above where the vehicle stood at start, m.
fn height(sim: &Sim, ground_d_m: f64) -> f64 {
    ground_d_m - sim.truth().state.pos_ned_m.z
}

#[test]
fn ready_to_arm_within_five_seconds_then_take_off_hold_land_and_disarm() {
    let mut sim = sim();
    let ground = sim.truth().state.pos_ned_m.z;
    let ready = run_until(&mut sim, 5.0, |s| {
        s.vehicle_mut().expect("vehicle").status().health.prearm
    });
    println!("ready to arm at {ready:?} s");
    assert!(ready.is_some(), "not ready to arm within 5 s");
    assert_eq!(
        command(&mut sim, Command::Arm { force: false }),
        CommandResult::Accepted
    );
    assert_eq!(
        command(&mut sim, Command::Takeoff { alt_amsl_m: None }),
        CommandResult::Accepted
    );
    let up = run_until(&mut sim, 20.0, |s| {
        s.vehicle_mut().expect("vehicle").mode() == Mode::Loiter
    });
    println!(
        "takeoff complete at {up:?} s, truth height {:.2} m",
        height(&sim, ground)
    );
    assert!(up.is_some());
    // Takeoff is complete within NAV_MC_ALT_RAD (0.8 m) of MIS_TAKEOFF_ALT (2.5 m)...
    assert!((height(&sim, ground) - 2.5).abs() < 0.8);
    // ...and the hold that follows sits at it.
    sim.run_for(5.0);
    let held = height(&sim, ground);
    println!("holding at {held:.2} m");
    assert!((held - 2.5).abs() < 0.3, "{held}");
    assert_eq!(command(&mut sim, Command::Land), CommandResult::Accepted);
    let disarmed = run_until(&mut sim, 30.0, |s| {
        !s.vehicle_mut().expect("vehicle").armed()
    });
    println!(
        "disarmed at {disarmed:?} s, truth height {:.3} m",
        height(&sim, ground)
    );
    assert!(disarmed.is_some());
    assert!(height(&sim, ground) < 0.2);
    assert_eq!(
        sim.vehicle_mut().expect("vehicle").status().landed,
        LandedState::OnGround
    );
}

/// Runs until the vehicle would pass its pre-arm checks (within 5 s).
fn wait_ready(sim: &mut Sim) {
    run_until(sim, 5.0, |s| {
        s.vehicle_mut().expect("vehicle").status().health.prearm
    })
    .expect("ready to arm");
}

/// Arms, takes off to MIS_TAKEOFF_ALT and runs until the takeoff completes (AUTO.LOITER).
fn take_off(sim: &mut Sim) {
    assert_eq!(
        command(sim, Command::Arm { force: false }),
        CommandResult::Accepted
    );
    assert_eq!(
        command(sim, Command::Takeoff { alt_amsl_m: None }),
        CommandResult::Accepted
    );
    run_until(sim, 20.0, |s| {
        s.vehicle_mut().expect("vehicle").mode() == Mode::Loiter
    })
    .expect("takeoff completes");
}

/// Armed and hovering at the takeoff altitude, in AUTO.LOITER.
fn airborne(params: VehicleParams) -> Sim {
    airborne_with(params, SimOptions::default())
}

/// As `airborne`, with `options`' sensors.
fn airborne_with(params: VehicleParams, options: SimOptions) -> Sim {
    let af = airframe::resolve("quad-x").expect("built-in").airframe;
    let mut sim = Sim::with_vehicle(&af, &af, params, 11, options);
    wait_ready(&mut sim);
    take_off(&mut sim);
    sim
}

#[test]
fn data_link_loss_returns_after_com_dl_loss_t() {
    let mut params = VehicleParams::default();
    params.commander.nav_dll_act = 2;
    params.commander.com_dl_loss_t = 5.0;
    params.navigator.rtl_return_alt = 5.0;
    let mut sim = airborne(params);
    let t0 = (sim.time_s() * 1e6) as u64;
    sim.vehicle_mut().expect("vehicle").on_gcs_heartbeat(t0);
    // In-process the client clock is simulated time: 5 s without a heartbeat is the loss.
    let lost = run_until(&mut sim, 10.0, |s| {
        s.vehicle_mut().expect("vehicle").mode() == Mode::Rtl
    })
    .expect("RTL on link loss");
    let after = lost - t0 as f64 * 1e-6;
    println!("link loss acted {after:.2} s after the last heartbeat");
    assert!((5.0..5.1).contains(&after), "{after}");
    assert!(notices_contain(&mut sim, "data link lost"));
    let disarmed = run_until(&mut sim, 60.0, |s| {
        !s.vehicle_mut().expect("vehicle").armed()
    });
    assert!(disarmed.is_some(), "RTL ends landed and disarmed");
}

#[test]
fn offboard_needs_a_stream_first_and_holds_when_it_stops() {
    let mut sim = airborne(VehicleParams::default());
    let refused = command(&mut sim, Command::SetMode(Mode::Offboard));
    assert!(
        matches!(refused, CommandResult::TemporarilyRejected(_)),
        "{refused:?}"
    );
    send_offboard(&mut sim, north_2_mps(2.5));
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::Offboard)),
        CommandResult::Accepted
    );
    stream_offboard(&mut sim, north_2_mps(2.5), 3.0, |_, _| {});
    let vn = sim.truth().vel_ned_mps.x;
    // Default sensors: the truth is the estimate's few cm/s off (the ideal-sensor test
    // below judges the controller).
    println!("offboard north speed after 3 s: {vn:.2} m/s");
    assert!((vn - 2.0).abs() < 0.15, "{vn}");
    // The stream stops: after COM_OF_LOSS_T (1 s) the vehicle holds.
    let held = run_until(&mut sim, 2.0, |s| {
        s.vehicle_mut().expect("vehicle").mode() == Mode::Loiter
    });
    assert!(held.is_some(), "offboard loss holds");
    sim.run_for(5.0);
    let v = sim.truth().vel_ned_mps.norm();
    println!("speed 5 s into the hold: {v:.3} m/s");
    assert!(v < 0.3, "{v}");
}

#[test]
fn offboard_velocity_is_within_3_percent_from_3_s_on() {
    use sim_plant::sensors::{SensorConfig, SensorPreset};
    let options = SimOptions {
        sensors: SensorConfig::preset(SensorPreset::Ideal),
        ..SimOptions::default()
    };
    let mut sim = airborne_with(VehicleParams::default(), options);
    send_offboard(&mut sim, north_2_mps(2.5));
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::Offboard)),
        CommandResult::Accepted
    );
    // The horizontal velocity's distance from the setpoint, relative to it.
    let (mut at_2s, mut at_3s, mut worst_after_3s, mut peak) = (0.0, 0.0, 0.0f64, 0.0f64);
    stream_offboard(&mut sim, north_2_mps(2.5), 8.0, |s, t| {
        let v = s.truth().vel_ned_mps;
        let off = (v.xy() - nalgebra::Vector2::new(2.0, 0.0)).norm() / 2.0;
        peak = peak.max(v.x);
        if (t - 2.0).abs() < 1e-6 {
            at_2s = off;
        }
        if (t - 3.0).abs() < 1e-6 {
            at_3s = off;
        }
        if t >= 3.0 - 1e-6 {
            worst_after_3s = worst_after_3s.max(off);
        }
    });
    println!(
        "offboard 2 m/s, ideal sensors: off by {:.1} % at 2 s, {:.1} % at 3 s, at most {:.1} % from 3 s to 8 s, peak {peak:.3} m/s",
        at_2s * 100.0,
        at_3s * 100.0,
        worst_after_3s * 100.0
    );
    assert!(worst_after_3s < 0.03, "{worst_after_3s}");
    assert!(peak < 2.0 * 1.03, "overshoot: {peak}");
}

#[test]
fn armed_without_takeoff_disarms_after_com_disarm_prflt() {
    let af = airframe::resolve("quad-x").expect("built-in").airframe;
    let mut sim = Sim::with_vehicle(&af, &af, VehicleParams::default(), 3, SimOptions::default());
    wait_ready(&mut sim);
    assert_eq!(
        command(&mut sim, Command::Arm { force: false }),
        CommandResult::Accepted
    );
    let armed_at = sim.time_s();
    let off = run_until(&mut sim, 15.0, |s| {
        !s.vehicle_mut().expect("vehicle").armed()
    })
    .expect("auto-disarm");
    println!("disarmed {:.2} s after arming", off - armed_at);
    assert!((10.0..10.1).contains(&(off - armed_at)));
}

#[test]
fn arming_is_refused_without_gps_and_says_why() {
    use sim_plant::faults::{Fault, SensorFault, SensorKind};
    let af = airframe::resolve("quad-x").expect("built-in").airframe;
    let mut sim = Sim::with_vehicle(&af, &af, VehicleParams::default(), 5, SimOptions::default());
    wait_ready(&mut sim);
    sim.plant_mut()
        .apply_fault(Fault::sensor(SensorKind::Gps, 0, SensorFault::Off))
        .expect("gps off");
    sim.run_for(1.5);
    let r = command(&mut sim, Command::Arm { force: false });
    println!("{r:?}");
    assert!(
        matches!(&r, CommandResult::TemporarilyRejected(why) if why.contains("GPS")),
        "{r:?}"
    );
    assert!(notices_contain(&mut sim, "GPS"));
    // Force-arm as PX4's 21196 goes through.
    assert_eq!(
        command(&mut sim, Command::Arm { force: true }),
        CommandResult::Accepted
    );
}

#[test]
fn sticks_fly_posctl_and_centre_sticks_hold() {
    use autopilot::vehicle::Sticks;
    let mut sim = airborne(VehicleParams::default());
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::PosCtl)),
        CommandResult::Accepted
    );
    let forward = Sticks {
        pitch: 0.5,
        ..Sticks::CENTRE
    };
    for _ in 0..(4.0 / 0.02) as usize {
        let t = (sim.time_s() * 1e6) as u64;
        sim.vehicle_mut().expect("vehicle").on_sticks(forward, t);
        for _ in 0..5 {
            sim.step();
        }
    }
    // Facing north at takeoff: half stick forward is about half of MPC_VEL_MANUAL north
    // (4.74 m/s past the deadzone).
    let v = sim.truth().vel_ned_mps;
    println!("POSCTL half stick: {:.2} m/s north, {:.2} east", v.x, v.y);
    assert!(v.x > 4.3 && v.y.abs() < 0.5, "{v:?}");
    let t = (sim.time_s() * 1e6) as u64;
    sim.vehicle_mut()
        .expect("vehicle")
        .on_sticks(Sticks::CENTRE, t);
    sim.run_for(6.0);
    let stopped_at = sim.truth().state.pos_ned_m;
    sim.run_for(5.0);
    let drift = (sim.truth().state.pos_ned_m - stopped_at).norm();
    println!("centre sticks: drift {drift:.3} m over 5 s");
    assert!(drift < 0.3, "{drift}");
    assert!(sim.truth().vel_ned_mps.norm() < 0.2);
}

#[test]
fn hexa_x_takes_off_holds_and_lands_too() {
    let af = airframe::resolve("hexa-x").expect("built-in").airframe;
    let mut sim = Sim::with_vehicle(
        &af,
        &af,
        VehicleParams::for_airframe(&af).expect("its [params] are valid"),
        13,
        SimOptions::default(),
    );
    let ground = sim.truth().state.pos_ned_m.z;
    wait_ready(&mut sim);
    take_off(&mut sim);
    sim.run_for(5.0);
    let held = height(&sim, ground);
    println!("hexa-x holding at {held:.2} m");
    assert!((held - 2.5).abs() < 0.3, "{held}");
    assert_eq!(command(&mut sim, Command::Land), CommandResult::Accepted);
    run_until(&mut sim, 30.0, |s| {
        !s.vehicle_mut().expect("vehicle").armed()
    })
    .expect("lands and disarms");
    assert!(height(&sim, ground).abs() < 0.1);
}

#[test]
fn a_mission_from_the_ground_takes_off_flies_its_items_lands_and_reports_each() {
    use autopilot::navigator::NavEvent;
    use autopilot::status::MissionState;
    use missions::{Mission, MissionItem};
    let af = airframe::resolve("quad-x").expect("built-in").airframe;
    let mut sim = Sim::with_vehicle(
        &af,
        &af,
        VehicleParams::default(),
        17,
        SimOptions::default(),
    );
    wait_ready(&mut sim);
    let home = home_position(&mut sim);
    let wp = |north_m, east_m| waypoint(&home, north_m, east_m, 5.0);
    let mission = Mission {
        items: vec![
            wp(10.0, 0.0),
            wp(10.0, 10.0),
            MissionItem::Land {
                lat_lon_deg: None,
                yaw_deg: None,
            },
        ],
    };
    let v = sim.vehicle_mut().expect("vehicle");
    v.set_mission(mission);
    assert_eq!(
        v.command(Command::Arm { force: false }, 0),
        CommandResult::Accepted
    );
    assert_eq!(
        v.command(Command::MissionStart { first: None }, 0),
        CommandResult::Accepted
    );
    let mut reached = Vec::new();
    let mut done = false;
    let off = run_until(&mut sim, 90.0, |s| {
        let v = s.vehicle_mut().expect("vehicle");
        for e in v.take_nav_events() {
            match e {
                NavEvent::ItemReached(i) => reached.push(i),
                NavEvent::MissionDone => done = true,
                _ => {}
            }
        }
        !v.armed()
    });
    println!("mission items reached {reached:?}, done {done}, disarmed at {off:?} s");
    assert!(off.is_some(), "lands and disarms");
    assert_eq!(reached, vec![0, 1, 2]);
    assert!(done);
    let status = sim.vehicle_mut().expect("vehicle").mission_status();
    assert_eq!(status.state, MissionState::Complete);
}

#[test]
fn a_mission_paused_by_hold_stops_there_and_resumes_where_it_was() {
    use autopilot::status::MissionState;
    use missions::Mission;
    let mut sim = airborne(VehicleParams::default());
    let home = home_position(&mut sim);
    let wp = |north_m, east_m| waypoint(&home, north_m, east_m, 5.0);
    sim.vehicle_mut().expect("vehicle").set_mission(Mission {
        items: vec![wp(10.0, 0.0), wp(30.0, 0.0), wp(30.0, 20.0)],
    });
    assert_eq!(
        command(&mut sim, Command::MissionStart { first: None }),
        CommandResult::Accepted
    );
    let mut reached = Vec::new();
    run_until(&mut sim, 30.0, |s| {
        collect_reached(s, &mut reached);
        reached.contains(&0)
    })
    .expect("item 0 reached");
    // Halfway along the second leg: hold.
    sim.run_for(1.5);
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::Loiter)),
        CommandResult::Accepted
    );
    let status = sim.vehicle_mut().expect("vehicle").mission_status();
    assert_eq!(status.state, MissionState::Paused);
    assert_eq!(status.current, 1);
    // Braking from cruise speed, then settling onto the stopping point; then it holds (with
    // default sensors the estimate's own wander is most of what drifts).
    sim.run_for(10.0);
    let paused_at = sim.truth().state.pos_ned_m;
    sim.run_for(5.0);
    let drift = (sim.truth().state.pos_ned_m - paused_at).norm();
    collect_reached(&mut sim, &mut reached);
    println!(
        "paused: drift {drift:.3} m over 5 s from 10 s after the hold, reached so far {reached:?}"
    );
    assert!(drift < 0.3, "{drift}");
    assert_eq!(reached, vec![0], "nothing reached while paused");
    // Resume: on from item 1, not from the start.
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::Mission)),
        CommandResult::Accepted
    );
    run_until(&mut sim, 60.0, |s| {
        collect_reached(s, &mut reached);
        reached.contains(&2)
    })
    .expect("the mission completes after the resume");
    println!("items reached {reached:?}");
    assert_eq!(reached, vec![0, 1, 2]);
}

#[test]
fn a_delay_holds_its_time_and_gimbal_and_camera_items_pass_at_once() {
    use autopilot::navigator::NavEvent;
    use missions::{Mission, MissionItem, PayloadCommand};
    let mut sim = airborne(VehicleParams::default());
    let home = home_position(&mut sim);
    let wp = |north_m, east_m| waypoint(&home, north_m, east_m, 5.0);
    // A stop-at waypoint and a 3 s delay, then a gimbal pitch and a photo on a fly-through
    // waypoint, with the gimbal released at the end, as MAVSDK sends its items. The waypoint
    // holds 2 s (MAVSDK's 0.5 s leaves the vehicle still creeping in, about 0.45 m, when the
    // delay begins; test_mavsdk.py flies that form), so the drift measured is the delay's.
    let mut stop = wp(10.0, 0.0);
    if let MissionItem::Waypoint(w) = &mut stop {
        (w.hold_s, w.acceptance_radius_m) = (2.0, Some(1.0));
    }
    let payload = |command, params| MissionItem::Payload { command, params };
    let nan = f64::NAN;
    let items = vec![
        stop,
        MissionItem::Delay { time_s: 3.0 },
        wp(10.0, 10.0),
        payload(
            PayloadCommand::GimbalManagerConfigure,
            [-2.0, -2.0, -1.0, -1.0, 0.0, 0.0, 0.0],
        ),
        payload(
            PayloadCommand::GimbalManagerPitchYaw,
            [-45.0, nan, nan, nan, 12.0, 0.0, 0.0],
        ),
        payload(
            PayloadCommand::ImageStartCapture,
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, nan],
        ),
        wp(0.0, 10.0),
        payload(
            PayloadCommand::GimbalManagerConfigure,
            [-3.0, -3.0, -1.0, -1.0, 0.0, 0.0, 0.0],
        ),
    ];
    let n = items.len() as u16;
    sim.vehicle_mut()
        .expect("vehicle")
        .set_mission(Mission { items });
    assert_eq!(
        command(&mut sim, Command::MissionStart { first: None }),
        CommandResult::Accepted
    );
    let mut reached: Vec<(u16, f64)> = Vec::new();
    let mut done = false;
    // Truth position when the delay began, the farthest it got from there during the delay,
    // and the slowest ground speed over the 2 s after the fly-through waypoint.
    let mut delay_start: Option<nalgebra::Vector3<f64>> = None;
    let mut drift = 0.0f64;
    let mut slowest_after_corner = f64::MAX;
    run_until(&mut sim, 90.0, |s| {
        let t = s.time_s();
        for e in s.vehicle_mut().expect("vehicle").take_nav_events() {
            match e {
                NavEvent::ItemReached(i) => reached.push((i, t)),
                NavEvent::MissionDone => done = true,
                _ => {}
            }
        }
        let truth = s.truth();
        let at = |i| reached.iter().find(|r| r.0 == i).map(|r| r.1);
        match (at(0), at(1), at(2)) {
            (Some(_), None, _) => {
                let p0 = *delay_start.get_or_insert(truth.state.pos_ned_m);
                drift = drift.max((truth.state.pos_ned_m - p0).norm());
            }
            (_, _, Some(t2)) if t - t2 <= 2.0 => {
                slowest_after_corner = slowest_after_corner.min(truth.vel_ned_mps.xy().norm());
            }
            _ => {}
        }
        done
    })
    .expect("the mission completes");
    let at = |i| reached.iter().find(|r| r.0 == i).map(|r| r.1).unwrap();
    let held = at(1) - at(0);
    println!(
        "delay {held:.3} s, drift {drift:.3} m; payload items reached {:?} s after the \
         waypoint before them; slowest {slowest_after_corner:.2} m/s over the 2 s after it",
        [3, 4, 5].map(|i| at(i) - at(2))
    );
    let order: Vec<u16> = reached.iter().map(|r| r.0).collect();
    assert_eq!(order, (0..n).collect::<Vec<_>>());
    // One navigator frame (50 Hz) either side.
    assert!((held - 3.0).abs() <= 0.02, "delay lasted {held} s");
    assert!(drift <= 0.5, "drifted {drift} m while delaying");
    for i in [3, 4, 5] {
        assert_eq!(at(i), at(2), "item {i} passed at once");
    }
    assert!(
        slowest_after_corner > 1.0,
        "flown through, not stopped: {slowest_after_corner}"
    );
}

/// Figures of a DO_CHANGE_SPEED command sent halfway along a 60 m leg.
struct SpeedChange {
    /// From the command until the ground speed stays within 0.2 m/s of the new one, s.
    settled_s: f64,
    /// The slowest ground speed from the command until 10 m before the waypoint, m/s.
    slowest_mps: f64,
    /// The speed over the last second before that, m/s (min, max).
    steady_mps: (f64, f64),
    /// The farthest from the leg over the same stretch, m.
    off_leg_m: f64,
    reached: Vec<u16>,
}

/// A mission north 60 m at `first_mps` (MPC_XY_CRUISE if None) then 10 m east; 20 m along
/// the long leg the cruise speed is changed to `new_mps` by command. Ideal sensors, so the
/// truth is judged against the leg itself, not the estimate's offset from it.
fn change_speed_mid_leg(first_mps: Option<f64>, new_mps: f64) -> SpeedChange {
    use missions::{Mission, MissionItem};
    use sim_plant::sensors::{SensorConfig, SensorPreset};
    let options = SimOptions {
        sensors: SensorConfig::preset(SensorPreset::Ideal),
        ..SimOptions::default()
    };
    let mut sim = airborne_with(VehicleParams::default(), options);
    let home = home_position(&mut sim);
    let wp = |north_m, east_m| waypoint(&home, north_m, east_m, 5.0);
    let mut items = Vec::new();
    if let Some(s) = first_mps {
        items.push(MissionItem::ChangeSpeed { speed_mps: Some(s) });
    }
    items.extend([wp(0.0, 0.0), wp(60.0, 0.0), wp(60.0, 10.0)]);
    let n = items.len() as u16;
    let first_leg = n - 2;
    sim.vehicle_mut()
        .expect("vehicle")
        .set_mission(Mission { items });
    // The leg in the plant's frame: home there is the estimator's home shifted by the origin.
    let v = sim.vehicle_mut().expect("vehicle");
    let home_local = v.home().expect("home").local_ned_m;
    let home_plant = sim.origin_in_plant_ned().expect("an origin") + home_local;
    let a = home_plant + nalgebra::Vector3::new(0.0, 0.0, -5.0);
    let b = a + nalgebra::Vector3::new(60.0, 0.0, 0.0);
    assert_eq!(
        command(&mut sim, Command::MissionStart { first: None }),
        CommandResult::Accepted
    );
    let mut reached = Vec::new();
    let speed = |s: &Sim| s.truth().vel_ned_mps.xy().norm();
    let cruise = first_mps.unwrap_or(5.0);
    run_until(&mut sim, 60.0, |s| {
        collect_reached(s, &mut reached);
        reached.contains(&(first_leg - 1))
            && (s.truth().state.pos_ned_m - a).x > 20.0
            && (speed(s) - cruise).abs() < 0.1
    })
    .expect("cruising along the leg");
    assert_eq!(
        command(
            &mut sim,
            Command::ChangeSpeed {
                speed_mps: Some(new_mps)
            }
        ),
        CommandResult::Accepted
    );
    let t_cmd = sim.time_s();
    let (mut slowest, mut off_leg, mut last_off) = (f64::MAX, 0.0f64, t_cmd);
    let mut samples = Vec::new();
    run_until(&mut sim, 60.0, |s| {
        collect_reached(s, &mut reached);
        let p = s.truth().state.pos_ned_m;
        let (t, v) = (s.time_s(), speed(s));
        if (b - p).x < 10.0 {
            return true;
        }
        slowest = slowest.min(v);
        let along = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
        off_leg = off_leg.max((p - (a + (b - a) * along)).norm());
        if (v - new_mps).abs() > 0.2 {
            last_off = t;
        }
        samples.push((t, v));
        false
    })
    .expect("10 m before the waypoint");
    let t_end = sim.time_s();
    let steady = samples
        .iter()
        .filter(|(t, _)| *t > t_end - 1.0)
        .fold((f64::MAX, 0.0f64), |(lo, hi), (_, v)| {
            (lo.min(*v), hi.max(*v))
        });
    run_until(&mut sim, 60.0, |s| {
        collect_reached(s, &mut reached);
        reached.contains(&(n - 1))
    })
    .expect("the mission completes");
    sim.run_for(2.0);
    collect_reached(&mut sim, &mut reached);
    SpeedChange {
        settled_s: last_off - t_cmd,
        slowest_mps: slowest,
        steady_mps: steady,
        off_leg_m: off_leg,
        reached,
    }
}

fn assert_speed_change(first_mps: Option<f64>, new_mps: f64) {
    let f = change_speed_mid_leg(first_mps, new_mps);
    let items = if first_mps.is_some() { 4 } else { 3 };
    println!(
        "change speed {:.1} → {new_mps:.1} m/s mid-leg: within 0.2 m/s after {:.2} s, slowest \
         {:.2} m/s, {:.2}–{:.2} m/s over the last second before braking, at most {:.3} m off \
         the leg, items reached {:?}",
        first_mps.unwrap_or(5.0),
        f.settled_s,
        f.slowest_mps,
        f.steady_mps.0,
        f.steady_mps.1,
        f.off_leg_m,
        f.reached
    );
    assert!(f.settled_s <= 3.0, "settled after {} s", f.settled_s);
    assert!(f.slowest_mps > 1.5, "slowed to {} m/s", f.slowest_mps);
    assert!((f.steady_mps.0 - new_mps).abs() <= 0.2 && (f.steady_mps.1 - new_mps).abs() <= 0.2);
    assert!(f.off_leg_m < 0.5, "{} m off the leg", f.off_leg_m);
    assert_eq!(
        f.reached,
        (0..items).collect::<Vec<u16>>(),
        "in order, once"
    );
}

#[test]
fn change_speed_mid_leg_slows_to_2_mps_at_once_without_stopping() {
    assert_speed_change(None, 2.0);
}

#[test]
fn change_speed_mid_leg_speeds_up_to_5_mps_at_once() {
    assert_speed_change(Some(2.0), 5.0);
}

/// A PARAM_SET in flight reaches the telemetry built from the vehicle's status: the battery's
/// charge state follows BAT_LOW_THR, and ESTIMATOR_STATUS's ratios follow COM_POS_FS_EPH.
#[test]
fn telemetry_follows_parameters_set_in_flight() {
    use mavlink_io::Message;
    use mavlink_io::mavlink::dialects::common::MavBatteryChargeState;
    use quadsitl::gcs::messages::{battery_status, estimator_status};

    let mut sim = airborne(VehicleParams::default());
    // Hover until the pack is below BAT_LOW_THR's upper limit (0.5).
    let drained = run_until(&mut sim, 900.0, |s| {
        let v = s.vehicle_mut().expect("vehicle");
        v.status().battery.is_some_and(|b| b.remaining < 0.45)
    });
    assert!(drained.is_some(), "the pack drains below 45 % in 15 min");
    let charge = |sim: &mut Sim| {
        let status = sim.vehicle_mut().expect("vehicle").status();
        match battery_status(&status) {
            Some(Message::BATTERY_STATUS(b)) => b.charge_state,
            other => panic!("no BATTERY_STATUS: {other:?}"),
        }
    };
    let horiz_ratio = |sim: &mut Sim| match estimator_status(&sim.vehicle_mut().unwrap().status()) {
        Message::ESTIMATOR_STATUS(e) => e.pos_horiz_ratio,
        _ => unreachable!(),
    };
    assert_eq!(
        charge(&mut sim),
        MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK
    );
    let ratio_before = horiz_ratio(&mut sim);

    // What the GCS link's PARAM_SET does: the store takes the value, the vehicle the store's.
    let mut store = autopilot::params::ParamStore::new(VehicleParams::default());
    store.set("BAT_LOW_THR", 0.5).expect("in range");
    store.set("COM_POS_FS_EPH", 2.5).expect("in range");
    sim.vehicle_mut()
        .expect("vehicle")
        .set_params(store.params().clone());
    sim.step();
    assert_eq!(
        charge(&mut sim),
        MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_LOW
    );
    let ratio_after = horiz_ratio(&mut sim);
    println!("pos_horiz_ratio {ratio_before:.4} -> {ratio_after:.4} (COM_POS_FS_EPH 5 -> 2.5 m)");
    assert!(
        (ratio_after / ratio_before - 2.0).abs() < 0.02,
        "the ratio follows the bound: {ratio_before} -> {ratio_after}"
    );
}

/// Hovering 10 m above home in AUTO.LOITER, GPS switched off at the returned time.
fn hover_10m_then_lose_gps(seed: u64, sensors: sim_plant::sensors::SensorPreset) -> (Sim, f64) {
    let af = airframe::resolve("quad-x").expect("built-in").airframe;
    let options = SimOptions {
        sensors: sim_plant::sensors::SensorConfig::preset(sensors),
        ..SimOptions::default()
    };
    let mut sim = Sim::with_vehicle(&af, &af, VehicleParams::default(), seed, options);
    wait_ready(&mut sim);
    let home_alt = home_position(&mut sim).alt_amsl_m;
    assert_eq!(
        command(&mut sim, Command::Arm { force: false }),
        CommandResult::Accepted
    );
    let to = Command::Takeoff {
        alt_amsl_m: Some(home_alt + 10.0),
    };
    assert_eq!(command(&mut sim, to), CommandResult::Accepted);
    run_until(&mut sim, 30.0, |s| {
        s.vehicle_mut().expect("vehicle").mode() == Mode::Loiter
    })
    .expect("takeoff completes");
    sim.run_for(3.0);
    use sim_plant::faults::{Fault, SensorFault, SensorKind};
    let gps_off = Fault::sensor(SensorKind::Gps, 0, SensorFault::Off);
    sim.plant_mut().apply_fault(gps_off).expect("GPS off");
    let t = sim.time_s();
    (sim, t)
}

/// ALTCTL needs no position: with the GPS gone (and the horizontal estimate with it) the
/// height is still flown closed-loop on the baro, not on MPC_THR_HOVER open-loop.
#[test]
fn altctl_without_gps_holds_its_altitude() {
    let (mut sim, _) = hover_10m_then_lose_gps(21, sim_plant::sensors::SensorPreset::Default);
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::AltCtl)),
        CommandResult::Accepted
    );
    let alt0 = -sim.truth().state.pos_ned_m.z;
    let (mut worst, mut lost_at) = (0.0f64, None);
    for _ in 0..(60.0 / 0.004) as usize {
        sim.step();
        worst = worst.max((-sim.truth().state.pos_ned_m.z - alt0).abs());
        if lost_at.is_none() && !sim.estimate().flags.horiz_pos_valid {
            lost_at = Some(sim.time_s());
        }
    }
    println!(
        "ALTCTL without GPS: horizontal position invalid at {lost_at:?} s, worst altitude error over 60 s {worst:.3} m"
    );
    assert!(lost_at.is_some(), "the horizontal estimate goes invalid");
    assert!(worst < 0.5, "altitude within 0.5 m: worst {worst:.3} m");
    assert_eq!(sim.vehicle_mut().unwrap().mode(), Mode::AltCtl);
}

/// A hold that loses its position lands (COM_POS_FS_DELAY) under closed-loop vertical
/// control: the descent at the landing speed, the touchdown soft, the motors stopped.
///
/// Ideal sensors, so that this judges the flight core and the commander, not dead
/// reckoning: with default sensors the estimator's horizontal velocity, once gravity is
/// fused in flight without GPS, drifts to several m/s while still reported valid, and the
/// hold chases it (a known estimator limitation, the GPS-loss work's to fix).
#[test]
fn position_loss_in_a_hold_lands_under_control() {
    let (mut sim, gps_off_s) = hover_10m_then_lose_gps(23, sim_plant::sensors::SensorPreset::Ideal);
    let alt0 = -sim.truth().state.pos_ned_m.z;
    let (mut worst_hold, mut fastest_descent, mut land_at) = (0.0f64, 0.0f64, None);
    let landed = run_until(&mut sim, 120.0, |s| {
        let truth = s.truth();
        let v = s.vehicle_mut().expect("vehicle");
        if land_at.is_none() && v.mode() == Mode::Land {
            land_at = Some(truth.time_us as f64 * 1e-6);
        }
        if land_at.is_none() {
            worst_hold = worst_hold.max((-truth.state.pos_ned_m.z - alt0).abs());
        } else if !truth.in_contact {
            fastest_descent = fastest_descent.max(truth.vel_ned_mps.z);
        }
        !v.armed()
    });
    let touchdown = sim.truth().last_touchdown.expect("touched down");
    println!(
        "position loss: GPS off at {gps_off_s:.1} s, Land at {land_at:?} s, worst altitude error before {worst_hold:.3} m, fastest descent {fastest_descent:.2} m/s, touchdown {:.2} m/s, disarmed at {landed:?} s",
        touchdown.vel_ned_mps.z
    );
    assert!(land_at.is_some() && landed.is_some(), "lands and disarms");
    assert!(
        worst_hold < 0.5,
        "holding: altitude within 0.5 m, worst {worst_hold:.3} m"
    );
    assert!(
        fastest_descent < 1.5,
        "descent under control: {fastest_descent:.2} m/s"
    );
    assert!(
        touchdown.vel_ned_mps.z < 1.0,
        "soft touchdown: {:.2} m/s",
        touchdown.vel_ned_mps.z
    );
}
