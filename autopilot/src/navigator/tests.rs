//! The navigator against a vehicle that flies its setpoints exactly: events, phases, speeds
//! and continuity, at several step rates.

use super::*;
use crate::control::TrajectorySetpoint;
use crate::status::MissionState;
use airframe::frames::DEFAULT_HOME;
use missions::{Altitude, GlobalPosition, Mission, MissionItem, Waypoint};

/// A vehicle that is wherever the last setpoint put it; the ground is at z = 0.
struct Flight {
    nav: Navigator,
    input: NavInput,
    events: Vec<(f64, NavEvent)>,
    last: Option<TrajectorySetpoint>,
    /// Worst jumps between successive setpoints: position beyond v·dt, velocity /dt.
    worst_dpos: f64,
    worst_acc: f64,
}

fn home() -> Home {
    Home {
        position: DEFAULT_HOME,
        local_ned_m: Vector3::zeros(),
        yaw_rad: 0.0,
    }
}

fn at(n: f64, e: f64, up: f64) -> GlobalPosition {
    let g = DEFAULT_HOME.offset_ned(&Vector3::new(n, e, 0.0));
    GlobalPosition {
        lat_deg: g.lat_deg,
        lon_deg: g.lon_deg,
        alt: Altitude::AboveHome(up),
    }
}

fn wp(n: f64, e: f64, up: f64, hold_s: f64) -> MissionItem {
    MissionItem::Waypoint(Waypoint {
        position: at(n, e, up),
        hold_s,
        acceptance_radius_m: None,
        yaw_deg: None,
    })
}

impl Flight {
    fn new(params: NavigatorParams, pos: Vector3<f64>) -> Self {
        Self {
            nav: Navigator::new(params),
            input: NavInput {
                time_us: 1_000_000,
                pos_ned_m: pos,
                vel_ned_mps: Vector3::zeros(),
                yaw_rad: 0.0,
                origin: DEFAULT_HOME,
                home: Some(home()),
                landed: pos.z >= 0.0,
            },
            events: Vec::new(),
            last: None,
            worst_dpos: 0.0,
            worst_acc: 0.0,
        }
    }

    /// Default parameters, 10 m above home, flying `items` as a mission.
    fn mission(items: Vec<MissionItem>) -> Self {
        let mut f = Self::new(NavigatorParams::default(), Vector3::new(0.0, 0.0, -10.0));
        f.nav.set_mission(Mission { items });
        f.start(Task::Mission);
        f
    }

    fn t(&self) -> f64 {
        self.input.time_us as f64 * 1e-6
    }

    fn start(&mut self, task: Task) {
        self.nav.start(task, &self.input);
    }

    fn step(&mut self, dt_us: u64) -> TrajectorySetpoint {
        let mut ev = Vec::new();
        let sp = self.nav.step(&self.input, &mut ev);
        let t = self.t();
        self.events.extend(ev.into_iter().map(|e| (t, e)));
        assert!(sp.vel_ned_mps.iter().all(|v| v.is_finite()), "{sp:?}");
        assert!(sp.pos_ned_m.xy().iter().all(|v| v.is_finite()) && sp.yaw_rad.is_finite());
        if let Some(prev) = self.last {
            let dt = dt_us as f64 * 1e-6;
            let moved = (sp.pos_ned_m - prev.pos_ned_m).xy().norm();
            let allowed = prev.vel_ned_mps.xy().norm().max(sp.vel_ned_mps.xy().norm()) * dt;
            self.worst_dpos = self.worst_dpos.max(moved - allowed);
            self.worst_acc = self
                .worst_acc
                .max((sp.vel_ned_mps - prev.vel_ned_mps).xy().norm() / dt);
        }
        self.last = Some(sp);
        let dt = dt_us as f64 * 1e-6;
        let z = if sp.pos_ned_m.z.is_finite() {
            sp.pos_ned_m.z
        } else {
            self.input.pos_ned_m.z + sp.vel_ned_mps.z * dt
        };
        self.input.landed = z >= 0.0;
        self.input.pos_ned_m = Vector3::new(sp.pos_ned_m.x, sp.pos_ned_m.y, z.min(0.0));
        self.input.vel_ned_mps = sp.vel_ned_mps;
        self.input.yaw_rad = sp.yaw_rad;
        self.input.time_us += dt_us;
        sp
    }

    fn run(&mut self, seconds: f64, dt_us: u64) {
        let end = self.input.time_us + (seconds * 1e6) as u64;
        while self.input.time_us < end {
            self.step(dt_us);
        }
    }

    fn run_until(&mut self, max_s: f64, dt_us: u64, done: impl Fn(&Flight) -> bool) -> bool {
        let end = self.input.time_us + (max_s * 1e6) as u64;
        while self.input.time_us < end {
            self.step(dt_us);
            if done(self) {
                return true;
            }
        }
        false
    }

    fn kinds(&self) -> Vec<NavEvent> {
        self.events.iter().map(|e| e.1).collect()
    }

    fn has(&self, e: NavEvent) -> bool {
        self.events.iter().any(|x| x.1 == e)
    }
}

#[test]
fn takeoff_climbs_straight_up_and_reports_once() {
    let mut f = Flight::new(NavigatorParams::default(), Vector3::zeros());
    f.start(Task::Takeoff {
        alt_amsl_m: DEFAULT_HOME.alt_amsl_m + 10.0,
    });
    let mut climb = 0.0f64;
    for _ in 0..(20 * 50) {
        let sp = f.step(20_000);
        climb = climb.max(-sp.vel_ned_mps.z);
        assert!(sp.pos_ned_m.xy().norm() < 1e-9, "straight up");
        assert!(sp.yaw_rad.abs() < 1e-9, "heading held");
    }
    assert_eq!(f.kinds(), [NavEvent::TakeoffDone]);
    assert!((climb - 1.5).abs() < 1e-6, "MPC_TKO_SPEED, got {climb}");
    assert!((f.input.pos_ned_m.z + 10.0).abs() < 1e-9);
}

#[test]
fn mission_items_jumps_and_speed_changes_come_in_order() {
    let items = vec![
        wp(20.0, 0.0, 10.0, 0.0),
        MissionItem::ChangeSpeed {
            speed_mps: Some(2.0),
        },
        wp(20.0, 20.0, 10.0, 0.0),
        MissionItem::Jump {
            target: 0,
            repeat: 1,
        },
        wp(0.0, 0.0, 10.0, 0.0),
    ];
    let mut f = Flight::new(NavigatorParams::default(), Vector3::new(0.0, 0.0, -10.0));
    f.nav.set_mission(Mission { items });
    assert_eq!(f.nav.mission_status().state, MissionState::NotStarted);
    f.start(Task::Mission);
    let done = f.run_until(200.0, 20_000, |f| f.has(NavEvent::MissionDone));
    assert!(done, "{:?}", f.kinds());
    use NavEvent::*;
    assert_eq!(
        f.kinds(),
        [
            ItemReached(0),
            ItemReached(1),
            CurrentChanged(2),
            ItemReached(2),
            CurrentChanged(0),
            ItemReached(0),
            ItemReached(1),
            CurrentChanged(2),
            ItemReached(2),
            CurrentChanged(4),
            ItemReached(4),
            MissionDone
        ]
    );
    assert_eq!(f.nav.mission_status().state, MissionState::Complete);
    assert_eq!(f.nav.mission_status().current, 4);
    // Again, judging speeds: 5 m/s to the first waypoint, 2 m/s after the change.
    let mark = f.events.len();
    f.start(Task::Mission);
    assert_eq!(
        f.nav.mission_status().current,
        0,
        "a completed mission starts over"
    );
    let mut fastest: f64 = 0.0;
    while !f.events[mark..].iter().any(|e| e.1 == CurrentChanged(2)) {
        let sp = f.step(20_000);
        fastest = fastest.max(sp.vel_ned_mps.xy().norm());
    }
    // Past the corner (the first leg's slow-down over), for 4 s.
    f.run(3.0, 20_000);
    let mut fastest_after_change: f64 = 0.0;
    for _ in 0..(4 * 50) {
        let sp = f.step(20_000);
        fastest_after_change = fastest_after_change.max(sp.vel_ned_mps.xy().norm());
    }
    assert!((fastest - 5.0).abs() < 1e-6, "{fastest}");
    assert!(fastest_after_change <= 2.0 + 1e-6 && fastest_after_change > 1.9);
    assert!(
        f.worst_dpos < 1e-6 && f.worst_acc <= 3.0 + 1e-6,
        "{} {}",
        f.worst_dpos,
        f.worst_acc
    );
}

#[test]
fn hold_time_counts_from_arrival() {
    let items = vec![wp(10.0, 0.0, 10.0, 3.0), wp(10.0, 10.0, 10.0, 0.0)];
    for dt_us in [4_000, 20_000, 33_000] {
        let mut f = Flight::mission(items.clone());
        let arrived = f.run_until(30.0, dt_us, |f| {
            (f.input.pos_ned_m - Vector3::new(10.0, 0.0, -10.0)).norm() < 2.0
        });
        let t0 = f.t();
        assert!(arrived);
        f.run_until(30.0, dt_us, |f| f.has(NavEvent::ItemReached(0)));
        // The navigator first sees the vehicle inside at t0; it reports at the first step
        // 3 s or more later.
        let held = f.events[0].0 - t0;
        assert!(
            held >= 3.0 - 1e-9 && held < 3.0 + dt_us as f64 * 1e-6,
            "held {held}"
        );
        assert_eq!(f.events[1].1, NavEvent::CurrentChanged(1));
    }
}

#[test]
fn a_mission_started_on_the_ground_takes_off_first() {
    let mut f = Flight::new(NavigatorParams::default(), Vector3::zeros());
    f.nav.set_mission(Mission {
        items: vec![wp(10.0, 0.0, 5.0, 0.0)],
    });
    f.start(Task::Mission);
    f.run_until(60.0, 20_000, |f| f.has(NavEvent::MissionDone));
    assert!(f.has(NavEvent::MissionDone), "{:?}", f.kinds());
    // Reached within the acceptance radius; the trajectory still ends on the waypoint.
    f.run(5.0, 20_000);
    assert!((f.input.pos_ned_m - Vector3::new(10.0, 0.0, -5.0)).norm() < 1e-6);
    let mut g = Flight::new(NavigatorParams::default(), Vector3::zeros());
    g.nav.set_mission(Mission {
        items: vec![wp(10.0, 0.0, 5.0, 0.0)],
    });
    g.start(Task::Mission);
    g.run_until(20.0, 20_000, |g| g.input.pos_ned_m.x > 0.01);
    assert!(
        (g.input.pos_ned_m.z + 2.5).abs() < 0.8,
        "climbed to MIS_TAKEOFF_ALT first"
    );
}

#[test]
fn rtl_climbs_returns_descends_waits_and_lands() {
    let params = NavigatorParams {
        rtl_return_alt: 20.0,
        rtl_descend_alt: 8.0,
        rtl_land_delay: 2.0,
        ..NavigatorParams::default()
    };
    let mut f = Flight::new(params, Vector3::new(30.0, -40.0, -10.0));
    f.start(Task::Rtl);
    let (mut top, mut landing_at, mut at_descend_alt) = (0.0f64, None, None);
    let mut slowest_final = f64::MAX;
    while !f.input.landed && f.t() < 200.0 {
        let sp = f.step(20_000);
        top = top.max(-f.input.pos_ned_m.z);
        let h = -f.input.pos_ned_m.z;
        if at_descend_alt.is_none() && (h - 8.0).abs() < 1e-6 {
            at_descend_alt = Some(f.t());
        }
        if landing_at.is_none() && f.nav.is_landing() {
            landing_at = Some(f.t());
            assert!(f.input.pos_ned_m.xy().norm() < 1e-6, "over home");
        }
        if h < 4.0 {
            slowest_final = slowest_final.min(sp.vel_ned_mps.z);
            assert!(sp.vel_ned_mps.z <= 0.7 + 1e-6);
        }
    }
    assert!(f.input.landed);
    assert!((top - 20.0).abs() < 1e-6, "climbed to {top}");
    let wait = landing_at.unwrap() - at_descend_alt.unwrap();
    assert!((wait - 2.0).abs() < 0.05, "waited {wait}");
    assert!((slowest_final - 0.7).abs() < 1e-6);
    assert_eq!(f.kinds(), [NavEvent::LandingStarted]);
}

#[test]
fn rtl_goes_where_rtl_type_says_and_climbs_below_the_fence_ceiling() {
    // Rally points 20 m east and 60 m south; the vehicle 30 m east of home, 10 m up.
    let rally = vec![at(0.0, 20.0, 0.0), at(-60.0, 0.0, 0.0)];
    let cases = [
        // RTL_TYPE 0: the closest of home (30 m) and the rally points (10 m, 67 m).
        (0, Vector3::new(0.0, 30.0, -10.0), ReturnTo::Rally(0)),
        // Nearer home than any rally point: home.
        (0, Vector3::new(0.0, 2.0, -10.0), ReturnTo::Home),
        // RTL_TYPE 1: the closest rally point, though home is nearer.
        (1, Vector3::new(0.0, 2.0, -10.0), ReturnTo::Rally(0)),
        (1, Vector3::new(-40.0, 0.0, -10.0), ReturnTo::Rally(1)),
    ];
    for (rtl_type, from, want) in cases {
        let params = NavigatorParams {
            rtl_type,
            rtl_return_alt: 15.0,
            rtl_descend_alt: 5.0,
            gf_max_ver_dist: 12.0,
            ..NavigatorParams::default()
        };
        let mut f = Flight::new(params, from);
        f.nav.set_rally(rally.clone());
        assert_eq!(
            f.nav.return_destination(&f.input),
            want,
            "{rtl_type} {from}"
        );
        f.start(Task::Rtl);
        let mut top = 0.0f64;
        while !f.input.landed && f.t() < 200.0 {
            f.step(20_000);
            top = top.max(-f.input.pos_ned_m.z);
        }
        let dest = match want {
            ReturnTo::Home => Vector3::zeros(),
            ReturnTo::Rally(0) => Vector3::new(0.0, 20.0, 0.0),
            ReturnTo::Rally(_) => Vector3::new(-60.0, 0.0, 0.0),
        };
        assert!(f.input.landed, "{rtl_type} {from}: not landed");
        let off = (f.input.pos_ned_m - dest).xy().norm();
        assert!(
            off < 1e-6,
            "{rtl_type} {from}: landed {off} m from {want:?}"
        );
        // RTL_RETURN_ALT is 15 m, but GF_MAX_VER_DIST 12 m: no higher than 11 m.
        assert!(
            (top - 11.0).abs() < 1e-6,
            "{rtl_type} {from}: climbed to {top}"
        );
    }
    // Without rally points RTL_TYPE 1 returns home.
    let params = NavigatorParams {
        rtl_type: 1,
        ..NavigatorParams::default()
    };
    let f = Flight::new(params, Vector3::new(0.0, 30.0, -10.0));
    assert_eq!(f.nav.return_destination(&f.input), ReturnTo::Home);
}

#[test]
fn land_descends_on_the_schedule_and_reports_once() {
    let mut f = Flight::new(NavigatorParams::default(), Vector3::new(3.0, 4.0, -20.0));
    f.input.vel_ned_mps = Vector3::new(2.0, 0.0, 0.0);
    f.start(Task::Land);
    assert!(f.nav.is_landing());
    let mut vz_high: f64 = 0.0;
    while !f.input.landed && f.t() < 100.0 {
        let sp = f.step(20_000);
        assert!(sp.pos_ned_m.z.is_nan() && sp.acc_ned_mps2.z.is_finite());
        if -f.input.pos_ned_m.z > 11.0 {
            vz_high = vz_high.max(sp.vel_ned_mps.z);
        }
    }
    assert!(
        f.input.landed && (vz_high - 1.5).abs() < 1e-6,
        "{vz_high} {:?} {}",
        f.input,
        f.t()
    );
    // Braked from 2 m/s: stopped 2²/(2·3) ≈ 0.7 m on, or a little more with the jerk limit.
    assert!(f.input.pos_ned_m.x > 3.6 && f.input.pos_ned_m.x < 4.5);
    assert_eq!(f.kinds(), [NavEvent::LandingStarted]);
}

#[test]
fn switching_task_mid_leg_is_continuous() {
    let mut f = Flight::mission(vec![wp(50.0, 0.0, 10.0, 0.0)]);
    f.run(6.0, 20_000);
    assert!(f.input.vel_ned_mps.x > 4.9);
    f.start(Task::Loiter);
    assert_eq!(f.nav.mission_status().state, MissionState::Paused);
    f.run(6.0, 20_000);
    f.start(Task::GoTo {
        target: DEFAULT_HOME.offset_ned(&Vector3::new(0.0, 0.0, -10.0)),
        yaw_rad: None,
    });
    f.run(4.0, 20_000);
    f.start(Task::Rtl);
    f.run(3.0, 20_000);
    assert!(f.worst_dpos < 1e-6, "position jumped {}", f.worst_dpos);
    assert!(f.worst_acc <= 3.0 + 1e-6, "velocity jumped {}", f.worst_acc);
    f.start(Task::Mission);
    assert_eq!(f.nav.mission_status().state, MissionState::Active);
}

#[test]
fn the_same_trajectory_at_any_step_rate() {
    let square = vec![
        wp(20.0, 0.0, 10.0, 0.0),
        wp(20.0, 20.0, 10.0, 0.0),
        wp(0.0, 20.0, 10.0, 0.0),
        wp(0.0, 0.0, 10.0, 0.0),
    ];
    let mut finals = Vec::new();
    for dt_us in [4_000u64, 20_000, 37_000] {
        let mut f = Flight::mission(square.clone());
        let mut samples = Vec::new();
        while f.t() < 25.0 {
            let t = f.t();
            let sp = f.step(dt_us);
            samples.push((t, sp.pos_ned_m));
        }
        finals.push((samples, f.kinds()));
    }
    let near = |s: &[(f64, Vector3<f64>)], t: f64| {
        s.iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap()
            .1
    };
    for (samples, kinds) in &finals[1..] {
        assert_eq!(*kinds, finals[0].1);
        // Where the sample times coincide (every 0.1 s for 4 and 20 ms) the points agree.
        for &(t, p) in samples.iter().step_by(5) {
            let q = near(&finals[0].0, t);
            assert!((p - q).norm() < 0.03, "at {t}: {p} vs {q}");
        }
    }
}

#[test]
fn unusable_input_holds_then_resumes_without_a_jump() {
    let mut f = Flight::mission(vec![wp(30.0, 0.0, 10.0, 0.0)]);
    f.run(3.0, 20_000);
    let before = f.last.unwrap();
    let good = f.input;
    f.input.pos_ned_m.x = f64::NAN;
    let mut ev = Vec::new();
    let held = f.nav.step(&f.input, &mut ev);
    assert!(held.pos_ned_m.iter().all(|v| v.is_finite()));
    assert!((held.pos_ned_m - before.pos_ned_m).norm() < 1e-12 && held.vel_ned_mps.norm() == 0.0);
    f.input = good;
    f.input.time_us += 20_000;
    f.input.vel_ned_mps = Vector3::zeros();
    let resumed = f.nav.step(&f.input, &mut ev);
    assert!((resumed.pos_ned_m - held.pos_ned_m).norm() < 1e-9);
    f.last = Some(resumed);
    f.run_until(30.0, 20_000, |f| f.has(NavEvent::MissionDone));
    assert!(f.has(NavEvent::MissionDone));
    // NaN parameters fall back to defaults.
    let mut n = Navigator::new(NavigatorParams {
        mpc_acc_hor: f64::NAN,
        mpc_jerk_auto: -1.0,
        ..NavigatorParams::default()
    });
    n.start(Task::Loiter, &good);
    let sp = n.step(&good, &mut ev);
    assert!(sp.pos_ned_m.iter().all(|v| v.is_finite()));
}

#[test]
fn mission_control_from_the_commander() {
    let mut f = Flight::new(NavigatorParams::default(), Vector3::new(0.0, 0.0, -10.0));
    assert_eq!(f.nav.mission_status().state, MissionState::NoMission);
    let items = vec![
        wp(20.0, 0.0, 10.0, 0.0),
        MissionItem::ReturnToLaunch,
        wp(0.0, 0.0, 10.0, 0.0),
    ];
    f.nav.set_mission(Mission { items });
    assert!(!f.nav.set_current(3));
    assert!(f.nav.set_current(2));
    assert_eq!(f.nav.mission_status().current, 2);
    assert!(f.nav.set_current(0));
    f.start(Task::Mission);
    f.run(3.0, 20_000);
    // A new mission while flying: hold (without a jump), not started.
    f.nav.set_mission(Mission {
        items: vec![wp(20.0, 0.0, 10.0, 0.0), MissionItem::ReturnToLaunch],
    });
    assert_eq!(f.nav.mission_status().state, MissionState::NotStarted);
    f.run(8.0, 20_000);
    assert!(f.input.vel_ned_mps.norm() < 1e-9 && f.worst_dpos < 1e-6);
    assert_eq!(f.nav.task(), Some(Task::Mission));
    f.start(Task::Mission);
    f.run_until(30.0, 20_000, |f| f.has(NavEvent::ReturnRequested));
    assert_eq!(
        f.kinds(),
        [
            NavEvent::ItemReached(0),
            NavEvent::CurrentChanged(1),
            NavEvent::ItemReached(1),
            NavEvent::ReturnRequested
        ]
    );
    assert_eq!(f.nav.mission_status().state, MissionState::Complete);
}

#[test]
fn a_land_item_descends_and_completes_on_touchdown() {
    let mut f = Flight::new(NavigatorParams::default(), Vector3::new(0.0, 0.0, -6.0));
    let g = at(5.0, 5.0, 0.0);
    f.nav.set_mission(Mission {
        items: vec![MissionItem::Land {
            lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
            yaw_deg: None,
        }],
    });
    f.start(Task::Mission);
    f.run_until(60.0, 20_000, |f| f.has(NavEvent::MissionDone));
    assert_eq!(
        f.kinds(),
        [
            NavEvent::LandingStarted,
            NavEvent::ItemReached(0),
            NavEvent::MissionDone
        ]
    );
    assert!((f.input.pos_ned_m - Vector3::new(5.0, 5.0, 0.0)).norm() < 1e-6);
}

#[test]
fn a_landing_interrupted_by_unusable_input_carries_on_descending() {
    let params = NavigatorParams {
        rtl_return_alt: 12.0,
        rtl_descend_alt: 6.0,
        ..NavigatorParams::default()
    };
    let mut f = Flight::new(params, Vector3::new(10.0, 0.0, -10.0));
    f.start(Task::Rtl);
    assert!(f.run_until(60.0, 20_000, |f| f.nav.is_landing()));
    f.run(1.0, 20_000);
    let good = f.input;
    let mut bad = good;
    bad.vel_ned_mps.z = f64::NAN;
    let mut ev = Vec::new();
    for _ in 0..5 {
        bad.time_us += 20_000;
        let held = f.nav.step(&bad, &mut ev);
        assert!(held.pos_ned_m.iter().all(|v| v.is_finite()) && held.vel_ned_mps.norm() == 0.0);
    }
    f.input.time_us = bad.time_us + 20_000;
    f.last = None;
    let h0 = -f.input.pos_ned_m.z;
    f.run(2.0, 20_000);
    assert!(f.nav.is_landing() && f.nav.task() == Some(Task::Rtl));
    assert!(-f.input.pos_ned_m.z < h0, "still descending, no climb back");
    assert!(f.run_until(30.0, 20_000, |f| f.input.landed));
    assert_eq!(f.kinds(), [NavEvent::LandingStarted]);
}

mod delay;

/// The estimate steps 3 m north (a reset): the hold's setpoint steps with it, so the
/// vehicle, where it was, is still on its setpoint.
#[test]
fn a_reset_moves_the_hold_with_the_estimate() {
    let mut f = Flight::new(NavigatorParams::default(), Vector3::new(2.0, 1.0, -10.0));
    f.start(Task::Loiter);
    f.run(2.0, 20_000);
    let held = f.last.unwrap().pos_ned_m;
    let delta = Vector3::new(3.0, 0.0, 0.0);
    f.nav.shift(&delta);
    f.input.pos_ned_m += delta;
    f.last = None;
    f.run(5.0, 20_000);
    let now = f.last.unwrap();
    assert!((now.pos_ned_m - (held + delta)).norm() < 1e-9, "{now:?}");
    assert!(now.vel_ned_mps.norm() < 1e-9);
}

/// A reset in the middle of a leg: the leg is planned again from where the vehicle is to
/// the waypoint as the new estimate sees it, without a jump, and the waypoint is reached.
#[test]
fn a_reset_mid_leg_replans_to_the_true_waypoint() {
    let mut f = Flight::mission(vec![wp(30.0, 0.0, 10.0, 0.0)]);
    f.run(4.0, 20_000);
    let before = f.last.unwrap().pos_ned_m;
    let delta = Vector3::new(-2.0, 1.5, 0.0);
    f.nav.shift(&delta);
    f.input.pos_ned_m += delta;
    let speed = f.last.unwrap().vel_ned_mps;
    let sp = f.step(20_000);
    // The plan starts from the last setpoint, moved: as after an unusable input.
    assert!(
        (sp.pos_ned_m - (before + delta)).norm() < 1e-9,
        "continuous: {sp:?}"
    );
    assert!((sp.vel_ned_mps - speed).norm() < 1e-9, "at speed: {sp:?}");
    assert!(f.run_until(30.0, 20_000, |f| f.has(NavEvent::MissionDone)));
    f.run(10.0, 20_000);
    let end = f.last.unwrap().pos_ned_m;
    assert!(
        (end.x - 30.0).hypot(end.y) < 0.1,
        "at the waypoint: {end:?}"
    );
}
