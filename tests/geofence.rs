//! The geofence and rally points flown by the whole vehicle in the in-process loop (default
//! sensors): a pilot's offboard stream pushes the vehicle out of a 40 m square around home
//! and each GF_ACTION is judged as flown, against the plant's truth; GF_MAX_HOR_DIST and
//! GF_MAX_VER_DIST; a return to the nearest rally point by RTL_TYPE; a mission refused by
//! the feasibility check. The vehicle decides from its estimate, the test judges the truth:
//! where a flight ends against a place (home, a rally point), the truth moved by the GPS's
//! slow error (common::judge), the raw truth printed beside it.

mod common;

use airframe::frames::Geodetic;
use autopilot::commander::{Command, CommandResult, Mode, Notice};
use autopilot::control::TrajectorySetpoint;
use autopilot::flight::Setpoint;
use autopilot::navigator::InfeasibleWhy;
use autopilot::params::VehicleParams;
use common::flight::{command, take_off_to, waypoint};
use common::judge::GpsError;
use missions::{Altitude, Fence, FenceRegion, FenceShape, GlobalPosition, LatLon, Mission};
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};

/// Height of the flights, m above home.
const HEIGHT_M: f64 = 5.0;
/// Half the side of the inclusion square around home, m.
const HALF_M: f64 = 20.0;
/// The pilot's speed out of the fence, m/s.
const OUT_MPS: f64 = 1.5;

fn lat_lon(g: &Geodetic) -> LatLon {
    LatLon {
        lat_deg: g.lat_deg,
        lon_deg: g.lon_deg,
    }
}

/// The point `north_m`, `east_m` from the vehicle's home.
fn from_home(sim: &mut Sim, north_m: f64, east_m: f64) -> Geodetic {
    let home = sim.vehicle_mut().unwrap().home().expect("home").position;
    home.offset_ned(&Vector3::new(north_m, east_m, 0.0))
}

/// Where a geodetic point lies in the plant's NED frame (the truth's).
fn in_plant(sim: &mut Sim, g: &Geodetic) -> Vector3<f64> {
    sim.plant_mut().home().ned_to(g)
}

/// An inclusion square of half side `half_m` around home, checked and set as an upload is.
fn fence_square(sim: &mut Sim, half_m: f64) {
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let vertices = corners
        .iter()
        .map(|(n, e)| lat_lon(&from_home(sim, n * half_m, e * half_m)))
        .collect();
    let fence = Fence {
        regions: vec![FenceRegion {
            inclusion: true,
            shape: FenceShape::Polygon(vertices),
        }],
    };
    let v = sim.vehicle_mut().unwrap();
    v.check_fence(&fence)
        .expect("the square holds home and the vehicle");
    v.set_fence(fence);
}

/// The vehicle on default parameters but `tweak`, holding HEIGHT_M above home.
fn flying(seed: u64, tweak: impl FnOnce(&mut VehicleParams)) -> Sim {
    let mut params = VehicleParams::default();
    tweak(&mut params);
    take_off_to(
        &airframe::quad_x(),
        params,
        SimOptions::default(),
        seed,
        HEIGHT_M,
    )
}

/// A pilot's offboard velocity at the takeoff height (down held by position).
fn velocity(north_mps: f64, east_mps: f64, down_mps: f64) -> Setpoint {
    let z = if down_mps == 0.0 { -HEIGHT_M } else { f64::NAN };
    Setpoint::Trajectory(TrajectorySetpoint {
        vel_ned_mps: Vector3::new(north_mps, east_mps, down_mps),
        pos_ned_m: Vector3::new(f64::NAN, f64::NAN, z),
        ..TrajectorySetpoint::default()
    })
}

/// The flight and every notice the vehicle gave, stamped with the simulated time.
struct Flight {
    sim: Sim,
    notices: Vec<(f64, Notice)>,
    gps: GpsError,
}

impl Flight {
    fn new(mut sim: Sim) -> Self {
        sim.vehicle_mut().unwrap().take_notices();
        Flight {
            sim,
            notices: Vec::new(),
            gps: GpsError::default_sensors(),
        }
    }

    /// How far from `place` the vehicle is horizontally: judged (the truth moved by the
    /// GPS's slow error) and raw, m.
    fn off(&mut self, place: &Geodetic) -> (f64, f64) {
        let at = in_plant(&mut self.sim, place);
        let judged = (self.gps.judged_pos_ned_m(&self.sim) - at).xy().norm();
        (judged, (self.truth() - at).xy().norm())
    }

    fn t(&self) -> f64 {
        self.sim.time_s()
    }

    fn truth(&self) -> Vector3<f64> {
        self.sim.truth().state.pos_ned_m
    }

    fn mode(&mut self) -> Mode {
        self.sim.vehicle_mut().unwrap().mode()
    }

    /// One 20 ms slice: the pilot's setpoint (if any) handed over, five frames run.
    fn slice(&mut self, pilot: Option<Setpoint>) {
        let t_us = (self.sim.time_s() * 1e6) as u64;
        if let Some(sp) = pilot {
            self.sim.vehicle_mut().unwrap().on_offboard(sp, t_us);
        }
        for _ in 0..5 {
            self.gps.step(&mut self.sim);
            let t = self.sim.time_s();
            let v = self.sim.vehicle_mut().unwrap();
            self.notices
                .extend(v.take_notices().into_iter().map(|n| (t, n)));
        }
    }

    /// Slices until `done` or `limit_s` from now; the time it became true.
    fn until(
        &mut self,
        pilot: Option<Setpoint>,
        limit_s: f64,
        mut done: impl FnMut(&mut Flight) -> bool,
    ) -> Option<f64> {
        let end = self.t() + limit_s;
        while self.t() < end {
            self.slice(pilot);
            if done(self) {
                return Some(self.t());
            }
        }
        None
    }

    /// When a notice containing `text` came first, if one did.
    fn said(&self, text: &str) -> Option<f64> {
        self.notices
            .iter()
            .find(|(_, n)| n.text.contains(text))
            .map(|(t, _)| *t)
    }

    fn texts(&self) -> Vec<String> {
        self.notices.iter().map(|(_, n)| n.text.clone()).collect()
    }

    /// The pilot takes OFFBOARD and flies `sp`; until the vehicle says the fence is breached
    /// (within `limit_s`): when it said so, and where the truth was then (at the end of that
    /// 20 ms slice).
    fn fly_out(&mut self, sp: Setpoint, limit_s: f64) -> (f64, Vector3<f64>) {
        self.slice(Some(sp));
        let t = (self.sim.time_s() * 1e6) as u64;
        let took = self
            .sim
            .vehicle_mut()
            .unwrap()
            .command(Command::SetMode(Mode::Offboard), t);
        assert_eq!(took, CommandResult::Accepted);
        self.until(Some(sp), limit_s, |f| f.said("Geofence breached").is_some())
            .unwrap_or_else(|| panic!("no breach within {limit_s} s: {:?}", self.texts()));
        (self.said("Geofence breached").unwrap(), self.truth())
    }
}

/// Out of the square at OUT_MPS north, GF_ACTION `action`: the flight, the breach time and
/// the truth there.
fn breach_north(
    seed: u64,
    action: i32,
    tweak: impl FnOnce(&mut VehicleParams),
) -> (Flight, f64, Vector3<f64>) {
    let mut sim = flying(seed, |p| {
        p.commander.gf_action = action;
        tweak(p);
    });
    fence_square(&mut sim, HALF_M);
    let mut f = Flight::new(sim);
    let (t, at) = f.fly_out(velocity(OUT_MPS, 0.0, 0.0), 25.0);
    (f, t, at)
}

#[test]
fn gf_action_0_and_1_let_the_pilot_fly_on_and_1_says_so() {
    // 0: not even watched. The same push, 25 s, well past the square's edge.
    let mut sim = flying(31, |p| p.commander.gf_action = 0);
    fence_square(&mut sim, HALF_M);
    let mut f = Flight::new(sim);
    f.slice(Some(velocity(OUT_MPS, 0.0, 0.0)));
    assert_eq!(
        command(&mut f.sim, Command::SetMode(Mode::Offboard)),
        CommandResult::Accepted
    );
    f.until(Some(velocity(OUT_MPS, 0.0, 0.0)), 25.0, |_| false);
    let north = f.truth().x;
    println!(
        "GF_ACTION 0: {north:.1} m north after 25 s, notices {:?}",
        f.texts()
    );
    assert!(north > HALF_M + 10.0, "{north}");
    assert_eq!(f.mode(), Mode::Offboard);
    assert!(f.said("Geofence").is_none() && f.said("Failsafe").is_none());

    // 1: warned once, flying on.
    let (mut f, t, at) = breach_north(32, 1, |_| {});
    f.until(Some(velocity(OUT_MPS, 0.0, 0.0)), 8.0, |_| false);
    let on = f.truth().x - at.x;
    println!(
        "GF_ACTION 1: breach said at {:.1} m north (truth), {on:.1} m further 8 s on",
        at.x
    );
    assert!((at.x - HALF_M).abs() < 2.5, "breach at {:.2}", at.x);
    assert!(on > 0.8 * OUT_MPS * 8.0, "{on}");
    assert_eq!(f.mode(), Mode::Offboard);
    assert!(f.said("Failsafe").is_none(), "{:?}", f.texts());
    assert_eq!(f.said("Geofence breached: outside the geofence"), Some(t));
}

#[test]
fn gf_action_2_holds_at_the_breach_until_the_pilot_flies_back_in() {
    let (mut f, t, at) = breach_north(33, 2, |_| {});
    let held = f.mode() == Mode::Loiter;
    assert!(held, "{:?}: {:?}", f.mode(), f.texts());
    assert!(f.said("Failsafe: geofence breached, holding") == Some(t));
    // The pilot's stream goes on; the hold ignores it. Judged for 10 s.
    let mut farthest = 0.0f64;
    f.until(Some(velocity(OUT_MPS, 0.0, 0.0)), 10.0, |f| {
        farthest = farthest.max((f.truth() - at).norm());
        false
    });
    let speed = f.sim.truth().vel_ned_mps.norm();
    println!(
        "GF_ACTION 2: breach at {:.1} m north (truth); for 10 s never more than {farthest:.2} m \
         from there, {speed:.2} m/s at the end",
        at.x
    );
    assert!(farthest < 2.0, "{farthest}");
    assert!(speed < 0.3, "{speed}");
    assert_eq!(f.mode(), Mode::Loiter);
    // Arming is not the question here, flying back in is: the pilot takes over and heads
    // south; back inside for a second the breach clears.
    let back = velocity(-OUT_MPS, 0.0, 0.0);
    f.slice(Some(back));
    assert_eq!(
        command(&mut f.sim, Command::SetMode(Mode::Offboard)),
        CommandResult::Accepted
    );
    f.until(Some(back), 10.0, |f| {
        f.said("Geofence: back inside").is_some()
    })
    .expect("back inside");
    // A second back inside at OUT_MPS, and a 5 Hz check: 1.5 to 1.8 m in.
    let edge = from_home(&mut f.sim, HALF_M, 0.0);
    let edge_x = in_plant(&mut f.sim, &edge).x;
    let inside_m = edge_x - f.gps.judged_pos_ned_m(&f.sim).x;
    println!(
        "back inside: cleared {inside_m:.2} m inside the edge (raw truth {:.2} m)",
        edge_x - f.truth().x
    );
    assert!((1.0..2.5).contains(&inside_m), "{inside_m}");
    assert_eq!(f.said("Failsafe cleared"), f.said("Geofence: back inside"));
    assert_eq!(f.mode(), Mode::Offboard);
}

#[test]
fn gf_action_3_returns_home_and_lands() {
    let (mut f, t, at) = breach_north(34, 3, |p| {
        p.navigator.rtl_return_alt = 8.0;
        p.navigator.rtl_descend_alt = 5.0;
    });
    assert_eq!(f.mode(), Mode::Rtl, "{:?}", f.texts());
    assert!(f.said("Failsafe: geofence breached, returning") == Some(t));
    let landed = f
        .until(None, 60.0, |f| !f.sim.vehicle_mut().unwrap().armed())
        .expect("landed and disarmed");
    let home = f.sim.vehicle_mut().unwrap().home().unwrap().position;
    let (off, raw) = f.off(&home);
    println!(
        "GF_ACTION 3: breach at {:.1} m north; landed and disarmed {:.1} s later, {off:.2} m \
         from home (raw truth {raw:.2} m)",
        at.x,
        landed - t
    );
    assert!(off < 1.0, "{off}");
    assert!(f.sim.truth().in_contact);
}

#[test]
fn gf_action_4_terminates_and_the_motors_stop() {
    let (mut f, t, at) = breach_north(35, 4, |_| {});
    assert!(
        f.said("terminating the flight") == Some(t),
        "{:?}",
        f.texts()
    );
    assert!(!f.sim.vehicle_mut().unwrap().armed());
    let ground = f
        .until(None, 10.0, |f| f.sim.truth().in_contact)
        .expect("falls to the ground");
    let spin: f64 = f.sim.truth().state.rotor_radps.iter().sum();
    println!(
        "GF_ACTION 4: breach at {:.1} m north, on the ground {:.2} s later, rotors {spin:.1} rad/s",
        at.x,
        ground - t
    );
    assert!(ground - t < 3.0, "{}", ground - t);
    assert!(spin < 1.0, "{spin}");
}

#[test]
fn gf_action_5_lands_where_it_breached_and_it_cannot_arm_outside() {
    let (mut f, t, at) = breach_north(36, 5, |_| {});
    assert_eq!(f.mode(), Mode::Land, "{:?}", f.texts());
    assert!(f.said("Failsafe: geofence breached, landing") == Some(t));
    let landed = f
        .until(None, 30.0, |f| !f.sim.vehicle_mut().unwrap().armed())
        .expect("landed and disarmed");
    let off = (f.truth() - at).xy().norm();
    println!(
        "GF_ACTION 5: breach at {:.1} m north; landed {off:.2} m from there, disarmed {:.1} s later",
        at.x,
        landed - t
    );
    assert!(off < 2.0, "{off}");
    // On the ground outside the fence: arming is refused until it is back inside.
    let arm = command(&mut f.sim, Command::Arm { force: false });
    println!("{arm:?}");
    assert!(
        matches!(arm, CommandResult::Denied(ref why) if why.contains("geofence breached: outside")),
        "{arm:?}"
    );
}

#[test]
fn gf_max_hor_dist_and_gf_max_ver_dist_hold_the_vehicle_at_the_limit() {
    // No fence: 15 m from home is the limit, flown east.
    let mut sim = flying(37, |p| p.commander.gf_max_hor_dist = 15.0);
    let home = sim.vehicle_mut().unwrap().home().unwrap().position;
    let mut f = Flight::new(sim);
    f.fly_out(velocity(0.0, OUT_MPS, 0.0), 20.0);
    let said = f.said("beyond GF_MAX_HOR_DIST (15 m)").is_some();
    let (d_breach, raw_breach) = f.off(&home);
    f.until(None, 6.0, |_| false);
    let (d_held, raw_held) = f.off(&home);
    println!(
        "GF_MAX_HOR_DIST 15 m: breach said {d_breach:.2} m from home (raw truth {raw_breach:.2}), \
         held at {d_held:.2} m (raw {raw_held:.2})"
    );
    assert!(said, "{:?}", f.texts());
    assert!((d_breach - 15.0).abs() < 0.8, "{d_breach}");
    assert!(d_held - d_breach < 1.5 && d_held > 15.0, "{d_held}");
    assert_eq!(f.mode(), Mode::Loiter);

    // 10 m above home is the limit, climbed at 1 m/s.
    let sim = flying(38, |p| p.commander.gf_max_ver_dist = 10.0);
    let ground_z = 0.0;
    f = Flight::new(sim);
    let (_, at) = f.fly_out(velocity(0.0, 0.0, -1.0), 20.0);
    let said = f.said("above GF_MAX_VER_DIST (10 m)").is_some();
    f.until(None, 6.0, |_| false);
    let (h_breach, h_held) = (ground_z - at.z, ground_z - f.truth().z);
    println!(
        "GF_MAX_VER_DIST 10 m: breach said at {h_breach:.2} m up (truth), held at {h_held:.2} m"
    );
    assert!(said, "{:?}", f.texts());
    assert!((h_breach - 10.0).abs() < 1.0, "{h_breach}");
    assert!((h_held - h_breach).abs() < 1.0, "{h_held}");
    assert_eq!(f.mode(), Mode::Loiter);
}

/// Rally points 30 m north and 40 m south of home, on the ground there.
fn rally_points(sim: &mut Sim) -> Vec<GlobalPosition> {
    [30.0, -40.0]
        .iter()
        .map(|&n| {
            let p = from_home(sim, n, 0.0);
            GlobalPosition {
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
                alt: Altitude::AboveHome(0.0),
            }
        })
        .collect()
}

/// Repositions to `north_m` from home, then RTL: how far (judged) from home and from each
/// rally point it landed, horizontally; the notices.
fn return_from(seed: u64, rtl_type: i32, north_m: f64) -> (f64, Vec<f64>, Vec<String>) {
    let mut sim = flying(seed, |p| {
        p.navigator.rtl_type = rtl_type;
        p.navigator.rtl_return_alt = 8.0;
        p.navigator.rtl_descend_alt = 5.0;
    });
    let rally = rally_points(&mut sim);
    sim.vehicle_mut().unwrap().set_rally(rally.clone());
    common::flight::reposition_from_home(&mut sim, north_m, 0.0);
    let mut f = Flight::new(sim);
    f.until(None, 15.0, |_| false);
    assert_eq!(
        command(&mut f.sim, Command::ReturnToLaunch),
        CommandResult::Accepted
    );
    f.until(None, 60.0, |f| !f.sim.vehicle_mut().unwrap().armed())
        .unwrap_or_else(|| panic!("landed and disarmed: {:?}", f.texts()));
    let home = f.sim.vehicle_mut().unwrap().home().unwrap().position;
    let (from_home, raw_home) = f.off(&home);
    let (from_rally, raw_rally): (Vec<f64>, Vec<f64>) = rally
        .iter()
        .map(|r| {
            f.off(&Geodetic {
                lat_deg: r.lat_deg,
                lon_deg: r.lon_deg,
                alt_amsl_m: home.alt_amsl_m,
            })
        })
        .unzip();
    println!(
        "  RTL_TYPE {rtl_type} from {north_m} m north: raw truth {raw_home:.2} m from home, \
         {raw_rally:.2?} m from the rally points"
    );
    (from_home, from_rally, f.texts())
}

#[test]
fn rtl_goes_to_the_nearest_rally_point_as_rtl_type_says() {
    // RTL_TYPE 0 from 22 m north: the rally point 8 m on is nearer than home.
    let (_, rally, texts) = return_from(39, 0, 22.0);
    println!(
        "RTL_TYPE 0 from 22 m north: landed {:.2} m from rally point 0",
        rally[0]
    );
    assert!(rally[0] < 1.0, "{rally:?}: {texts:?}");
    assert!(
        texts
            .iter()
            .any(|t| t.contains("Returning to rally point 0, 8 m away"))
    );
    // RTL_TYPE 0 from 5 m north: home is nearest.
    let (home, _, texts) = return_from(40, 0, 5.0);
    println!("RTL_TYPE 0 from 5 m north: landed {home:.2} m from home");
    assert!(home < 1.0, "{home}");
    assert!(!texts.iter().any(|t| t.contains("rally point")));
    // RTL_TYPE 1 from 5 m north: the nearest rally point, though home is nearer.
    let (_, rally, texts) = return_from(41, 1, 5.0);
    println!(
        "RTL_TYPE 1 from 5 m north: landed {:.2} m from rally point 0",
        rally[0]
    );
    assert!(rally[0] < 1.0, "{rally:?}: {texts:?}");
}

#[test]
fn a_mission_leaving_the_fence_is_refused_and_a_later_fence_stops_the_mission_mode() {
    let mut sim = flying(42, |_| {});
    fence_square(&mut sim, HALF_M);
    let home = sim.vehicle_mut().unwrap().home().unwrap().position;
    let inside = Mission {
        items: vec![
            waypoint(&home, 10.0, 10.0, 5.0),
            waypoint(&home, -10.0, 10.0, 5.0),
        ],
    };
    let out = Mission {
        items: vec![
            waypoint(&home, 10.0, 10.0, 5.0),
            waypoint(&home, 30.0, 0.0, 5.0),
        ],
    };
    let v = sim.vehicle_mut().unwrap();
    assert_eq!(v.check_mission(&inside), Ok(()));
    let e = v.check_mission(&out).unwrap_err();
    println!("refused: Mission item {}: {e}", e.seq);
    assert_eq!(e.seq, 1);
    assert!(matches!(e.why, InfeasibleWhy::Point(_)));
    // An exclusion between two allowed waypoints: the leg is refused.
    let mut fence = v.fence().clone();
    fence.regions.push(FenceRegion {
        inclusion: false,
        shape: FenceShape::Circle {
            center: lat_lon(&home.offset_ned(&Vector3::new(0.0, 10.0, 0.0))),
            radius_m: 3.0,
        },
    });
    assert_eq!(v.check_fence(&fence), Ok(()));
    v.set_fence(fence);
    let e = v.check_mission(&inside).unwrap_err();
    println!("refused: Mission item {}: {e}", e.seq);
    assert!(
        matches!(e.why, InfeasibleWhy::Leg { from: Some(0), after_m } if (after_m - 7.0).abs() < 1.0)
    );
    // A mission set before that fence cannot be flown now: the mode says why.
    v.set_mission(inside);
    let refused = command(&mut sim, Command::SetMode(Mode::Mission));
    println!("{refused:?}");
    assert!(
        matches!(refused, CommandResult::Denied(ref why) if why.contains("item 1") && why.contains("leaves the geofence")),
        "{refused:?}"
    );
    // A fence leaving home outside is refused.
    let far = Fence {
        regions: vec![FenceRegion {
            inclusion: true,
            shape: FenceShape::Circle {
                center: lat_lon(&from_home(&mut sim, 100.0, 0.0)),
                radius_m: 50.0,
            },
        }],
    };
    let r = sim.vehicle_mut().unwrap().check_fence(&far);
    println!("{r:?}");
    assert!(r.is_err());
}
