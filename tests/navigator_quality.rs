//! The navigator flying the in-process closed loop: the real plant, the real autopilot core,
//! ideal sensors, the navigator's setpoint handed to the flight core every frame. Paths are
//! judged on ground truth mapped into the estimator's frame. Each test prints its figures.

use airframe::frames::{Euler, Geodetic};
use autopilot::control::TrajectorySetpoint;
use autopilot::flight::{FlightParams, Setpoint};
use autopilot::navigator::{
    NavEvent, NavInput, Navigator, NavigatorParams, Task, distance_to_polyline,
};
use autopilot::status::Home;
use missions::{Altitude, GlobalPosition, Mission, MissionItem, Waypoint};
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::environment::{Gusts, WindConfig};
use sim_plant::sensors::{SensorConfig, SensorPreset};
use sim_plant::{Plant, PlantConfig};

/// The closed loop with a navigator, home on the ground below the start.
struct Flight {
    sim: Sim,
    nav: Navigator,
    origin: Geodetic,
    /// The estimator's origin in the plant's NED frame (home on the ground at zero).
    origin_in_plant: Vector3<f64>,
    home: Home,
    /// The plant's down-position of the vehicle resting on the ground.
    ground_pd_m: f64,
    landed: bool,
    events: Vec<(f64, NavEvent)>,
}

impl Flight {
    /// Hovering 10 m up in calm air, settled for 5 s on the origin.
    fn airborne(params: NavigatorParams) -> Flight {
        Flight::airborne_in(params, WindConfig::default())
    }

    /// Hovering 10 m up in `wind`, settled for 5 s on the origin.
    fn airborne_in(params: NavigatorParams, wind: WindConfig) -> Flight {
        let mut sim = sim(Some(10.0), wind);
        sim.set_setpoint(Setpoint::Trajectory(TrajectorySetpoint::position(
            Vector3::zeros(),
            0.0,
        )));
        sim.run_for(5.0);
        Flight::around(sim, params, false)
    }

    /// Disarmed on the ground until the estimator has its origin.
    fn on_the_ground(params: NavigatorParams) -> Flight {
        let mut sim = sim(None, WindConfig::default());
        for _ in 0..30 {
            sim.run_for(1.0);
            let f = sim.estimate().flags;
            if sim.estimate().origin.is_some() && f.horiz_pos_valid && f.alt_valid {
                break;
            }
        }
        Flight::around(sim, params, true)
    }

    fn around(sim: Sim, params: NavigatorParams, landed: bool) -> Flight {
        let origin = sim.estimate().origin.expect("an estimator origin");
        let origin_in_plant = sim.origin_in_plant_ned().expect("an estimator origin");
        let home_local = -origin_in_plant;
        let a = airframe::quad_x();
        let ground_pd_m = Plant::resting_state(&a, PlantConfig::new(a.clone()).effects)
            .pos_ned_m
            .z;
        Flight {
            sim,
            nav: Navigator::new(params),
            origin,
            origin_in_plant,
            home: Home {
                position: origin.offset_ned(&home_local),
                local_ned_m: home_local,
                yaw_rad: 0.0,
            },
            ground_pd_m,
            landed,
            events: Vec::new(),
        }
    }

    fn input(&self) -> NavInput {
        let e = self.sim.estimate();
        NavInput {
            time_us: e.time_us,
            pos_ned_m: e.pos_ned_m,
            vel_ned_mps: e.vel_ned_mps,
            yaw_rad: Euler::from_quaternion(&e.attitude).yaw_rad,
            origin: self.origin,
            home: Some(self.home),
            landed: self.landed,
        }
    }

    fn start(&mut self, task: Task) {
        let input = self.input();
        self.nav.start(task, &input);
    }

    /// One frame: the navigator's setpoint for the present estimate, then the loop.
    fn step(&mut self) {
        let input = self.input();
        let mut ev = Vec::new();
        let sp = self.nav.step(&input, &mut ev);
        let t = self.sim.time_s();
        self.events.extend(ev.into_iter().map(|e| (t, e)));
        self.sim.set_setpoint(Setpoint::Trajectory(sp));
        self.sim.step();
    }

    /// Truth in the estimator's frame.
    fn truth(&self) -> Vector3<f64> {
        self.sim.truth().state.pos_ned_m - self.origin_in_plant
    }

    /// Truth height above the ground, m.
    fn height(&self) -> f64 {
        self.ground_pd_m - self.sim.truth().state.pos_ned_m.z
    }

    /// A mission position `north`, `east` of the origin, `up` above home.
    fn at(&self, north: f64, east: f64, up: f64) -> GlobalPosition {
        let g = self.origin.offset_ned(&Vector3::new(north, east, 0.0));
        GlobalPosition {
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
            alt: Altitude::AboveHome(up),
        }
    }

    fn waypoint(&self, north: f64, east: f64, hold_s: f64) -> MissionItem {
        MissionItem::Waypoint(Waypoint {
            position: self.at(north, east, 10.0),
            hold_s,
            acceptance_radius_m: None,
            yaw_deg: None,
        })
    }

    fn kinds(&self) -> Vec<NavEvent> {
        self.events.iter().map(|e| e.1).collect()
    }

    fn when(&self, e: NavEvent) -> Option<f64> {
        self.events.iter().find(|x| x.1 == e).map(|x| x.0)
    }
}

fn sim(start_altitude_m: Option<f64>, wind: WindConfig) -> Sim {
    let a = airframe::quad_x();
    let options = SimOptions {
        sensors: SensorConfig::preset(SensorPreset::Ideal),
        start_altitude_m,
        wind,
        ..SimOptions::default()
    };
    Sim::with_options(&a, &a, FlightParams::default(), 7, options)
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

/// The path seen from above, 1 m a character (north up, east right), corners as `o`.
fn figure(points: &[Vector3<f64>], path: &[Vector3<f64>]) -> String {
    let (n0, n1, e0, e1) = (-2, 22, -2, 22);
    let mut rows = vec![vec![' '; (e1 - e0 + 1) as usize]; (n1 - n0 + 1) as usize];
    let mut put = |p: &Vector3<f64>, c: char| {
        let (n, e) = (p.x.round() as i64, p.y.round() as i64);
        if (n0..=n1).contains(&n) && (e0..=e1).contains(&e) {
            let cell = &mut rows[(n1 - n) as usize][(e - e0) as usize];
            if *cell != 'o' {
                *cell = c;
            }
        }
    };
    path.iter().for_each(|p| put(p, '·'));
    points.iter().for_each(|p| put(p, 'o'));
    rows.iter()
        .map(|r| r.iter().collect::<String>())
        .collect::<Vec<_>>()
        .join("\n")
}

/// What a 20 m square measured.
struct Square {
    /// Largest distance from the segments, m (printed near each inner corner too).
    worst_m: f64,
    fastest_mps: f64,
    /// Heading off each leg's bearing at mid-leg, deg.
    heading_err_deg: [f64; 4],
    /// How far the vehicle ran on past the last waypoint, along the last leg, m.
    past_end_m: f64,
    /// When the mission was done, and when the vehicle was at rest on its last waypoint,
    /// s from the start.
    done_s: Option<f64>,
    at_rest_s: Option<f64>,
}

/// A 20 m square at 5 m/s (the default cruise) from a hover at its first corner, in `wind`.
fn fly_square(wind: WindConfig, name: &str) -> Square {
    let mut f = Flight::airborne_in(NavigatorParams::default(), wind);
    let corners = [(20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0)];
    let items = corners.iter().map(|c| f.waypoint(c.0, c.1, 0.0)).collect();
    f.nav.set_mission(Mission { items });
    let mut points = vec![Vector3::zeros()];
    points.extend(corners.iter().map(|c| Vector3::new(c.0, c.1, 0.0)));
    let t0 = f.sim.time_s();
    f.start(Task::Mission);
    let (mut path, mut worst, mut fastest) = (Vec::new(), 0.0f64, 0.0f64);
    let mut corner_worst = [0.0f64; 3];
    let mut heading_err = [f64::NAN; 4];
    let mut at_rest = None;
    let last_leg = (points[4] - points[3]).normalize();
    let mut past_end = 0.0f64;
    // At rest: within 0.1 m of the last waypoint at under 0.05 m/s; in gusts, which never
    // let it be still, within 0.5 m at under 0.5 m/s.
    let (rest_m, rest_mps) = match wind.gusts {
        Gusts::None => (0.1, 0.05),
        _ => (0.5, 0.5),
    };
    while f.sim.time_s() - t0 < 60.0 && at_rest.is_none() {
        f.step();
        let p = f.truth();
        let d = distance_to_polyline(&p, &points);
        worst = worst.max(d);
        past_end = past_end.max((p - points[4]).dot(&last_leg));
        for (i, c) in points[1..4].iter().enumerate() {
            if (p - c).norm() < 5.0 {
                corner_worst[i] = corner_worst[i].max(d);
            }
        }
        fastest = fastest.max(f.sim.truth().vel_ned_mps.xy().norm());
        for (k, w) in points.windows(2).enumerate() {
            let mid = (w[0] + w[1]) / 2.0;
            if heading_err[k].is_nan() && (p - mid).xy().norm() < 0.5 {
                let bearing = (w[1] - w[0]).y.atan2((w[1] - w[0]).x);
                let yaw = f.sim.truth().euler().yaw_rad;
                heading_err[k] = wrap(yaw - bearing).to_degrees().abs();
            }
        }
        path.push(p);
        if f.when(NavEvent::MissionDone).is_some()
            && p.norm() < rest_m
            && f.sim.truth().vel_ned_mps.norm() < rest_mps
        {
            at_rest = Some(f.sim.time_s() - t0);
        }
    }
    let sq = Square {
        worst_m: worst,
        fastest_mps: fastest,
        heading_err_deg: heading_err,
        past_end_m: past_end,
        done_s: f.when(NavEvent::MissionDone).map(|t| t - t0),
        at_rest_s: at_rest,
    };
    println!("{}", figure(&points, &path));
    println!(
        "20 m square at 5 m/s, {name}: max distance from the segments {worst:.3} m (corners {:.3} / {:.3} / {:.3} m), top speed {fastest:.2} m/s, mission done after {:.2} s, at rest on the last waypoint after {:.2} s",
        corner_worst[0],
        corner_worst[1],
        corner_worst[2],
        sq.done_s.unwrap_or(f64::NAN),
        at_rest.unwrap_or(f64::NAN)
    );
    println!("{name}: heading off the leg's bearing at mid-leg: {heading_err:.2?} °");
    println!("{name}: ran on past the last waypoint by {past_end:.3} m");
    assert!(
        sq.done_s.is_some(),
        "{name}: mission not done: {:?}",
        f.kinds()
    );
    sq
}

#[test]
fn twenty_metre_square_at_five_metres_a_second_stays_on_its_segments() {
    let sq = fly_square(WindConfig::default(), "calm");
    let done = sq.done_s.unwrap();
    assert!(
        sq.heading_err_deg.iter().all(|e| *e < 3.0),
        "MIS_YAWMODE 1 faces along the leg"
    );
    // The corners now set the figure: the setpoint itself cuts each by up to
    // CORNER_DEVIATION_M (0.5 m), and the vehicle follows it.
    assert!(sq.worst_m < 0.45, "left the segments by {} m", sq.worst_m);
    assert!(
        sq.past_end_m < 0.15,
        "overshot the last waypoint by {} m",
        sq.past_end_m
    );
    assert!(
        sq.fastest_mps > 4.8 && sq.fastest_mps < 5.3,
        "cruise {}",
        sq.fastest_mps
    );
    assert!(done < 30.0, "slow: {done}");
    assert!(
        sq.at_rest_s.is_some_and(|r| r - done < 3.0),
        "settles slowly: {:?}",
        sq.at_rest_s
    );
}

/// The same square in 5 m/s of wind toward the east with moderate gusts: within 1.5 m of its
/// segments (the windy squares' target, tests/wind.rs; 1.08 m measured), done within 30 s
/// (20.75 s), facing along each leg within 10° (6.9°).
#[test]
fn twenty_metre_square_in_gusty_wind_stays_near_its_segments() {
    let wind = WindConfig {
        mean_ned_mps: Vector3::new(0.0, 5.0, 0.0),
        gusts: Gusts::Moderate,
    };
    let sq = fly_square(wind, "windy");
    let done = sq.done_s.unwrap();
    assert!(sq.worst_m < 1.5, "left the segments by {} m", sq.worst_m);
    assert!(done < 30.0, "slow: {done}");
    assert!(
        sq.heading_err_deg.iter().all(|e| *e < 10.0),
        "faces along the leg: {:?}",
        sq.heading_err_deg
    );
}

#[test]
fn a_hold_from_cruise_brakes_to_a_stop_and_stays_there() {
    let mut f = Flight::airborne(NavigatorParams::default());
    let far = f.origin.offset_ned(&Vector3::new(60.0, 0.0, 0.0));
    f.start(Task::GoTo {
        target: far,
        yaw_rad: None,
    });
    while f.sim.truth().vel_ned_mps.norm() < 4.99 && f.sim.time_s() < 60.0 {
        f.step();
    }
    let cruise = f.sim.truth().vel_ned_mps.norm();
    f.start(Task::Loiter);
    let t_hold = f.sim.time_s();
    // The navigator brakes to the point the present motion can stop at and holds it.
    let (mut stop_point, mut stopped_at) = (None, None);
    let (mut past, mut drift, mut start, mut drift_frames) = (0.0f64, 0.0f64, None, 0);
    while f.sim.time_s() - t_hold < 20.0 {
        let input = f.input();
        let sp = f.nav.step(&input, &mut Vec::new());
        f.sim.set_setpoint(Setpoint::Trajectory(sp));
        f.sim.step();
        let p = f.truth();
        let t = f.sim.time_s();
        if stopped_at.is_none() && sp.vel_ned_mps.norm() == 0.0 {
            stopped_at = Some(t);
            stop_point = Some(sp.pos_ned_m);
        }
        if let Some(end) = stop_point {
            past = past.max((p - end).x);
        }
        // Drift: from 3 s after the setpoint stopped (the position loop's own settling),
        // over 10 s.
        if let Some(ts) = stopped_at
            && t - ts >= 3.0
            && t - ts <= 13.0
        {
            let p0 = *start.get_or_insert(p);
            drift = drift.max((p - p0).norm());
            drift_frames += 1;
        }
    }
    let stopped_after = stopped_at.expect("the brake ends") - t_hold;
    println!(
        "hold from {cruise:.2} m/s: setpoint stopped after {stopped_after:.2} s, the vehicle ran {past:.3} m past it, then drifted {drift:.4} m over 10 s"
    );
    assert!(past < 0.1, "overshot the stopping point by {past} m");
    // The whole 10 s window ran (250 frames a second), so the drift was watched over it.
    assert!(
        drift_frames >= 10 * 250,
        "drift watched over {drift_frames} frames"
    );
    assert!(drift < 0.03, "drifted {drift} m in the hold");
}

#[test]
fn items_are_reached_in_order_and_holds_last_their_time() {
    let mut f = Flight::airborne(NavigatorParams::default());
    let loiter = MissionItem::LoiterTime {
        position: f.at(0.0, 15.0, 10.0),
        time_s: 1.5,
        yaw_deg: Some(90.0),
    };
    let items = vec![
        f.waypoint(15.0, 0.0, 0.0),
        f.waypoint(15.0, 15.0, 2.0),
        loiter,
        f.waypoint(0.0, 0.0, 0.0),
    ];
    f.nav.set_mission(Mission { items });
    f.start(Task::Mission);
    let holds = [
        (1usize, Vector3::new(15.0, 15.0, 0.0), 2.0),
        (2, Vector3::new(0.0, 15.0, 0.0), 1.5),
    ];
    let mut arrived = [None; 2];
    let mut off_at_end = [f64::NAN; 2];
    let t0 = f.sim.time_s();
    while f.when(NavEvent::MissionDone).is_none() && f.sim.time_s() - t0 < 90.0 {
        f.step();
        let est = f.sim.estimate().pos_ned_m;
        for (k, (seq, p, _)) in holds.iter().enumerate() {
            let inside = (est - p).xy().norm() < 2.0 && (est.z - p.z).abs() < 0.8;
            if inside && arrived[k].is_none() {
                arrived[k] = Some(f.sim.time_s());
            }
            if off_at_end[k].is_nan() && f.when(NavEvent::ItemReached(*seq as u16)).is_some() {
                off_at_end[k] = (f.truth() - p).norm();
            }
        }
    }
    use NavEvent::*;
    assert_eq!(
        f.kinds(),
        [
            ItemReached(0),
            CurrentChanged(1),
            ItemReached(1),
            CurrentChanged(2),
            ItemReached(2),
            CurrentChanged(3),
            ItemReached(3),
            MissionDone
        ]
    );
    for (k, (seq, _, hold)) in holds.iter().enumerate() {
        let reached = f.when(ItemReached(*seq as u16)).unwrap();
        let held = reached - arrived[k].unwrap();
        println!(
            "item {seq}: held {held:.3} s (asked {hold} s), {:.2} m from it when released",
            off_at_end[k]
        );
        assert!((held - hold).abs() <= 0.1, "item {seq} held {held} s");
        assert!(off_at_end[k] < 0.2, "not holding there");
    }
    println!(
        "mission of 4 items with holds: {:.2} s",
        f.when(MissionDone).unwrap() - t0
    );
}

#[test]
fn do_jump_with_one_repeat_flies_the_loop_twice() {
    let mut f = Flight::airborne(NavigatorParams::default());
    let items = vec![
        f.waypoint(12.0, 0.0, 0.0),
        f.waypoint(12.0, 12.0, 0.0),
        MissionItem::Jump {
            target: 0,
            repeat: 1,
        },
        f.waypoint(0.0, 0.0, 0.0),
    ];
    f.nav.set_mission(Mission { items });
    f.start(Task::Mission);
    let far_corner = Vector3::new(12.0, 12.0, 0.0);
    let (mut visits, mut inside) = (0, false);
    let t0 = f.sim.time_s();
    while f.when(NavEvent::MissionDone).is_none() && f.sim.time_s() - t0 < 90.0 {
        f.step();
        let now_inside = (f.truth() - far_corner).norm() < 2.0;
        if now_inside && !inside {
            visits += 1;
        }
        inside = now_inside;
    }
    let reached: Vec<u16> = f
        .kinds()
        .iter()
        .filter_map(|e| match e {
            NavEvent::ItemReached(s) => Some(*s),
            _ => None,
        })
        .collect();
    println!(
        "DO_JUMP repeat 1: items reached {reached:?}, {visits} visits of the far corner, {:.2} s",
        f.sim.time_s() - t0
    );
    assert_eq!(reached, [0, 1, 0, 1, 3]);
    assert_eq!(visits, 2);
}

#[test]
fn takeoff_from_the_ground_reaches_its_altitude() {
    let params = NavigatorParams::default();
    let mut f = Flight::on_the_ground(params);
    let target_up = 10.0;
    f.start(Task::Takeoff {
        alt_amsl_m: f.home.position.alt_amsl_m + target_up,
    });
    let t0 = f.sim.time_s();
    let (mut top, mut drift, mut climb, mut at_done) = (0.0f64, 0.0f64, 0.0f64, None);
    while f.sim.time_s() - t0 < 20.0 {
        f.step();
        if f.height() > 0.5 {
            f.landed = false;
        }
        top = top.max(f.height());
        drift = drift.max(f.truth().xy().norm());
        climb = climb.max(-f.sim.truth().vel_ned_mps.z);
        if at_done.is_none() && f.when(NavEvent::TakeoffDone).is_some() {
            let est_up = f.home.local_ned_m.z - f.sim.estimate().pos_ned_m.z;
            at_done = Some((f.sim.time_s() - t0, est_up));
        }
    }
    let (t_done, h_done) = at_done.expect("TakeoffDone");
    // Truth above home (the ground plane), not above the resting centre of mass.
    let final_err = -f.sim.truth().state.pos_ned_m.z - target_up;
    println!(
        "takeoff to {target_up} m: TakeoffDone after {t_done:.2} s at {h_done:.2} m (estimated), top {top:.2} m, final error {final_err:+.3} m, climb ≤ {climb:.2} m/s, drift ≤ {drift:.3} m"
    );
    assert_eq!(f.kinds(), [NavEvent::TakeoffDone]);
    assert!((h_done - target_up).abs() < params.nav_mc_alt_rad);
    assert!(final_err.abs() < 0.2 && top - target_up < params.nav_mc_alt_rad);
    assert!(climb < params.mpc_tko_speed + 0.3 && drift < 0.5);
}

/// RTL from `north_m`, `east_m` at 10 m: the highest it climbed, when the landing began (s
/// after the RTL), where it came to rest from home (m, truth), when (s after the RTL), and
/// its height after 2 s at rest.
fn rtl_from(north_m: f64, east_m: f64) -> (f64, Option<f64>, f64, Option<f64>, f64) {
    let params = NavigatorParams {
        rtl_return_alt: 20.0,
        rtl_descend_alt: 8.0,
        rtl_land_delay: 1.0,
        ..NavigatorParams::default()
    };
    let mut f = Flight::airborne(params);
    // Away first, at the present altitude.
    let away = f.origin.offset_ned(&Vector3::new(north_m, east_m, 0.0));
    f.start(Task::GoTo {
        target: away,
        yaw_rad: None,
    });
    for _ in 0..(15 * 250) {
        f.step();
    }
    let t0 = f.sim.time_s();
    f.start(Task::Rtl);
    let home = f.home.local_ned_m;
    let (mut top, mut still_since, mut touchdown_off) = (0.0f64, None, f64::NAN);
    while f.sim.time_s() - t0 < 120.0 {
        f.step();
        top = top.max(f.height());
        let resting = f.height() < 0.2 && f.sim.truth().vel_ned_mps.norm() < 0.1;
        match (resting, still_since) {
            (true, None) => {
                still_since = Some(f.sim.time_s());
                touchdown_off = (f.truth() - home).xy().norm();
            }
            (false, _) => still_since = None,
            _ => {}
        }
        if still_since.is_some_and(|s| f.sim.time_s() - s > 2.0) {
            break;
        }
    }
    let landing = f.when(NavEvent::LandingStarted).map(|t| t - t0);
    assert_eq!(landing.is_some(), f.nav.is_landing());
    (
        top,
        landing,
        touchdown_off,
        still_since.map(|s| s - t0),
        f.height(),
    )
}

/// From 29 m away in five directions. The plant's seed reaches only the sensor noise and
/// the gusts, both off here (ideal sensors, calm air): seeds 1 to 4 fly seed 7's flight to
/// the bit, so the cases vary where the return starts instead.
#[test]
fn rtl_climbs_returns_home_and_lands() {
    let mut worst = 0.0f64;
    for (north_m, east_m) in [
        (25.0, 15.0),
        (25.0, -15.0),
        (-25.0, 15.0),
        (-25.0, -15.0),
        (0.0, 29.0),
    ] {
        let (top, landing, touchdown_off, rest_s, height) = rtl_from(north_m, east_m);
        let case = format!("RTL from {north_m} m north, {east_m} m east at 10 m");
        println!(
            "{case}: top {top:.2} m (RTL_RETURN_ALT 20), landing started after {:.1} s, touched down {touchdown_off:.4} m from home at {:.1} s, height now {height:.3} m",
            landing.unwrap_or(f64::NAN),
            rest_s.unwrap_or(f64::NAN),
        );
        assert!((top - 20.0).abs() < 0.5, "{case}: top {top}");
        assert!(landing.is_some(), "{case}");
        // The target: within 1 m of home.
        assert!(touchdown_off < 1.0, "{case}: {touchdown_off} m from home");
        assert!(height < 0.2 && rest_s.is_some(), "{case}");
        worst = worst.max(touchdown_off);
    }
    // A regression guard, not a target: 1.5 times the worst of the five when the guard was
    // set (0.0069 m, from 25 m north and 15 m west; the others 0.0004 to 0.0044 m; the
    // original case, 25 m north and 15 m east, 0.0008 m).
    println!("RTL touchdown: worst {worst:.4} m from home over the five");
    assert!(worst < 1.5 * 0.0069, "{worst} m from home");
}
