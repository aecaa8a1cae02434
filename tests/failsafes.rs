//! Every value of the failsafe actions, flown by the whole vehicle in the in-process closed
//! loop: NAV_DLL_ACT on a data link lost mid-mission, COM_OBL_RC_ACT on an offboard stream
//! that stops, COM_LOW_BAT_ACT on a pack drained in flight across BAT_LOW_THR, BAT_CRIT_THR
//! and BAT_EMERGEN_THR, and the position-loss failsafe after COM_POS_FS_DELAY. The vehicle
//! decides from what it senses (GCS heartbeats, offboard setpoints, BATTERY_STATUS, its own
//! estimate); what it flies is judged on the plant's truth.
//!
//! Ideal sensors: the triggers (a link, a stream, the pack, the GPS switched off) do not
//! depend on sensor noise, and with exact sensors the truth bounds judge the action flown
//! (the navigator and the controllers), not the GPS's wander (tests/gps_loss.rs flies the
//! default sensors). Each setup is flown once and cloned for its cases.

mod common;

use autopilot::commander::{Command, CommandResult, Mode};
use autopilot::navigator::NavEvent;
use autopilot::params::VehicleParams;
use nalgebra::Vector3;
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::sensors::{SensorConfig, SensorPreset};

use common::flight::{
    command, home_position, north_2_mps, reposition_from_home, run_until, send_offboard,
    stream_offboard, take_off_to, waypoint,
};

fn ideal() -> SimOptions {
    SimOptions {
        sensors: SensorConfig::preset(SensorPreset::Ideal),
        ..SimOptions::default()
    }
}

/// Defaults but a 10 m return height (PX4's 60 m would make each return a minute longer and
/// judge nothing more).
fn params() -> VehicleParams {
    let mut p = VehicleParams::default();
    p.navigator.rtl_return_alt = 10.0;
    p.navigator.rtl_descend_alt = 10.0;
    p
}

/// A case of a setup: a clone of `setup` with `edit` made to its parameters, flown for
/// `seconds` ([`Record::fly`]); the record and the parameters it flew.
fn fly_case(
    setup: &Sim,
    seconds: f64,
    edit: impl FnOnce(&mut VehicleParams),
) -> (Record, VehicleParams) {
    let mut sim = setup.clone();
    let v = sim.vehicle_mut().expect("vehicle");
    let mut p = v.params().clone();
    edit(&mut p);
    v.set_params(p.clone());
    (Record::fly(&mut sim, seconds), p)
}

/// One frame of a failsafe flight, as the plant and the vehicle had it.
#[derive(Debug, Clone, Copy)]
struct Sample {
    t_s: f64,
    pos_ned_m: Vector3<f64>,
    vel_ned_mps: Vector3<f64>,
    mode: Mode,
    armed: bool,
    /// The charge the vehicle senses (BATTERY_STATUS), 0..1.
    battery: Option<f64>,
    /// The vehicle's horizontal position estimate is valid.
    pos_valid: bool,
}

/// The HIL frame period the tests fly (SimOptions' default), µs.
fn sim_frame_us() -> u64 {
    SimOptions::default().frame_period_us
}

/// A flight from a failsafe's setup on: every frame, the notices and the mission's end.
struct Record {
    mode_before: Mode,
    samples: Vec<Sample>,
    /// Each notice with the simulated time it came, s.
    notices: Vec<(f64, String)>,
    mission_done_s: Option<f64>,
    /// The first touchdown in the record: the true position and velocity, if one came.
    touchdown: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl Record {
    /// Flies `sim` for `seconds`, or until two seconds after it disarmed.
    fn fly(sim: &mut Sim, seconds: f64) -> Record {
        let mode_before = sim.vehicle_mut().expect("vehicle").mode();
        let mut r = Record {
            mode_before,
            samples: Vec::new(),
            notices: Vec::new(),
            mission_done_s: None,
            touchdown: None,
        };
        let end = sim.time_s() + seconds;
        let mut disarmed_at = None;
        while sim.time_s() < end && disarmed_at.is_none_or(|t| sim.time_s() < t + 2.0) {
            sim.step();
            let truth = sim.truth();
            let t_s = sim.time_s();
            // The first touchdown: the plant's velocity at the physics step of contact.
            if r.touchdown.is_none()
                && truth.in_contact
                && let Some(td) = truth.last_touchdown
                && td.time_us > truth.time_us.saturating_sub(sim_frame_us())
            {
                r.touchdown = Some((truth.state.pos_ned_m, td.vel_ned_mps));
            }
            let pos_valid = sim.estimate().flags.horiz_pos_valid;
            let v = sim.vehicle_mut().expect("vehicle");
            r.notices
                .extend(v.take_notices().into_iter().map(|n| (t_s, n.text)));
            if v.take_nav_events().contains(&NavEvent::MissionDone) {
                r.mission_done_s.get_or_insert(t_s);
            }
            let (mode, armed) = (v.mode(), v.armed());
            if !armed {
                disarmed_at.get_or_insert(t_s);
            }
            r.samples.push(Sample {
                t_s,
                pos_ned_m: truth.state.pos_ned_m,
                vel_ned_mps: truth.vel_ned_mps,
                mode,
                armed,
                battery: v.status().battery.map(|b| b.remaining),
                pos_valid,
            });
        }
        r
    }

    /// The first frame in another mode than the one flown before: the failsafe acting.
    fn acted(&self) -> Option<&Sample> {
        self.samples.iter().find(|s| s.mode != self.mode_before)
    }

    /// The first frame in `mode`.
    fn entered(&self, mode: Mode) -> Option<&Sample> {
        self.samples.iter().find(|s| s.mode == mode)
    }

    fn disarmed_s(&self) -> Option<f64> {
        self.samples.iter().find(|s| !s.armed).map(|s| s.t_s)
    }

    /// The frames from `from_s` for `seconds`.
    fn window(&self, from_s: f64, seconds: f64) -> impl Iterator<Item = &Sample> {
        self.samples
            .iter()
            .filter(move |s| s.t_s >= from_s && s.t_s <= from_s + seconds)
    }

    /// When a notice first said `text`, s.
    fn said(&self, text: &str) -> Option<f64> {
        self.notices
            .iter()
            .find(|(_, n)| n.contains(text))
            .map(|(t, _)| *t)
    }
}

/// Horizontal distance, m.
fn horiz(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a - b).xy().norm()
}

/// How far the navigator's jerk-limited stop from `v_mps` runs, m: the acceleration ramped at
/// MPC_JERK_AUTO to MPC_ACC_HOR and held, or, from a speed too low to reach it, a triangle
/// of acceleration (5 m/s: 6.04 m; 2 m/s: 1.41 m).
fn stopping_m(p: &VehicleParams, v_mps: f64) -> f64 {
    let (a, j) = (p.navigator.mpc_acc_hor, p.navigator.mpc_jerk_auto);
    if v_mps >= a * a / j {
        v_mps * v_mps / (2.0 * a) + v_mps * a / (2.0 * j)
    } else {
        v_mps * (v_mps / j).sqrt()
    }
}

/// A hold is judged from this long after it began (the stop from cruise is over)...
const SETTLE_S: f64 = 5.0;
/// ...for this long...
const HOLD_S: f64 = 10.0;
/// ...and stays this close to where it stood then, horizontally and vertically, m (the
/// bound the hold tests of tests/vehicle_flight.rs use).
const HOLD_M: f64 = 0.3;
/// Stopping "where it is": within this of the jerk-limited stopping point, m.
const STOP_SLACK_M: f64 = 0.5;
/// Home reached: the touchdown within this of where the vehicle took off, m (the RTL
/// target of tests/navigator_quality.rs).
const HOME_M: f64 = 1.0;
/// A touchdown under control: slower than this, m/s (MPC_LAND_SPEED is 0.7 m/s).
const TOUCHDOWN_MPS: f64 = 1.0;
/// No descent faster than MPC_Z_V_AUTO_DN (1.5 m/s) by more than a tenth.
const DESCENT_MARGIN: f64 = 1.1;

/// The true horizontal distance from where the vehicle took off: the plant starts it at rest
/// on its NED origin.
fn from_takeoff_m(p: &Vector3<f64>) -> f64 {
    p.xy().norm()
}

/// What a failsafe value makes the vehicle fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Flown {
    /// No failsafe acts: what was flown goes on (a mission to its end, a hold in place).
    GoesOn,
    /// Stops and holds there, position and height.
    Hold,
    /// Holds its height (ALTCTL's promise; this build holds its position as well).
    Height,
    /// Comes home and lands there.
    Return,
    /// Lands where it stops.
    Land,
}

/// Asserts that `r` flew `flown` from `from`, the frame the failsafe acted in (the first of
/// the record when nothing acts), and returns its figures for the report.
fn judge(case: &str, r: &Record, p: &VehicleParams, flown: Flown, from: &Sample) -> String {
    let t0 = from.t_s;
    let speed = from.vel_ned_mps.xy().norm();
    let stop_bound = stopping_m(p, speed) + STOP_SLACK_M;
    let settled = r.window(t0 + SETTLE_S, 0.0).next();
    let stop_m = settled.map_or(f64::NAN, |s| horiz(&s.pos_ned_m, &from.pos_ned_m));
    let (hold_h, hold_v) = settled.map_or((f64::NAN, f64::NAN), |s| {
        r.window(s.t_s, HOLD_S).fold((0.0f64, 0.0f64), |(h, v), x| {
            (
                h.max(horiz(&x.pos_ned_m, &s.pos_ned_m)),
                v.max((x.pos_ned_m.z - s.pos_ned_m.z).abs()),
            )
        })
    });
    let held_for_s = r.samples.last().map_or(0.0, |s| s.t_s) - t0 - SETTLE_S;
    match flown {
        Flown::GoesOn => {
            assert!(
                r.acted().is_none(),
                "{case}: nothing acts, yet {:?}",
                r.acted()
            );
            assert_eq!(r.said("Failsafe:"), None, "{case}: {:?}", r.notices);
            if r.mode_before == Mode::Mission {
                assert!(r.mission_done_s.is_some(), "{case}: the mission goes on");
            }
        }
        Flown::Hold | Flown::Height => {
            assert!(held_for_s >= HOLD_S, "{case}: held {held_for_s:.1} s");
            assert!(
                r.samples
                    .iter()
                    .filter(|s| s.t_s >= t0)
                    .all(|s| s.armed && s.mode == from.mode),
                "{case}: stays in {:?}",
                from.mode
            );
            assert!(
                hold_v <= HOLD_M,
                "{case}: height within {HOLD_M} m: {hold_v:.3}"
            );
            if flown == Flown::Hold {
                assert!(
                    stop_m <= stop_bound,
                    "{case}: stops within {stop_bound:.2} m: {stop_m:.3}"
                );
                assert!(
                    hold_h <= HOLD_M,
                    "{case}: holds within {HOLD_M} m: {hold_h:.3}"
                );
            }
        }
        Flown::Return | Flown::Land => {}
    }
    let descent = r
        .samples
        .iter()
        .filter(|s| s.t_s >= t0 && s.armed)
        .map(|s| s.vel_ned_mps.z)
        .fold(0.0f64, f64::max);
    let td = r.touchdown;
    let td_mps = td.map_or(f64::NAN, |(_, v)| v.z);
    let td_from_home = td.map_or(f64::NAN, |(at, _)| from_takeoff_m(&at));
    let td_from_start = td.map_or(f64::NAN, |(at, _)| horiz(&at, &from.pos_ned_m));
    if matches!(flown, Flown::Return | Flown::Land) {
        let max_descent = DESCENT_MARGIN * p.navigator.mpc_z_v_auto_dn;
        assert!(r.disarmed_s().is_some(), "{case}: lands and disarms");
        assert!(td_mps < TOUCHDOWN_MPS, "{case}: touchdown {td_mps:.3} m/s");
        assert!(descent <= max_descent, "{case}: descent {descent:.2} m/s");
        if flown == Flown::Return {
            assert!(
                td_from_home <= HOME_M,
                "{case}: lands within {HOME_M} m of home: {td_from_home:.3}"
            );
        } else {
            assert!(
                td_from_start <= stop_bound,
                "{case}: lands within {stop_bound:.2} m of where it acted: {td_from_start:.3}"
            );
        }
    }
    let from_home = from_takeoff_m(&from.pos_ned_m);
    let start = format!("{flown:?} from {from_home:.1} m from home at {speed:.2} m/s");
    match flown {
        Flown::GoesOn => format!("goes on in {:?}", r.mode_before),
        Flown::Hold | Flown::Height => format!(
            "{start}: stops in {stop_m:.2} m (bound {stop_bound:.2}), then within {hold_h:.3} m \
             and {hold_v:.3} m in height over {HOLD_S} s"
        ),
        Flown::Return => format!(
            "{start}: lands {td_from_home:.3} m from home at {td_mps:.3} m/s, fastest descent \
             {descent:.2} m/s"
        ),
        Flown::Land => format!(
            "{start}: lands {td_from_start:.2} m from there (bound {stop_bound:.2}) at \
             {td_mps:.3} m/s, fastest descent {descent:.2} m/s"
        ),
    }
}

/// Three HIL frames (4 ms each): how late a timer may act after its time, s.
const THREE_FRAMES_S: f64 = 0.012;

/// NAV_DLL_ACT: the last GCS heartbeat comes 10 m along a 40 m mission leg at 5 m/s; 2 s
/// later (COM_DL_LOSS_T) the link counts lost, 20 m from home.
#[test]
fn nav_dll_act_each_value_is_flown_after_a_data_link_loss_mid_mission() {
    let mut p = params();
    p.commander.com_dl_loss_t = 2.0;
    let mut sim = take_off_to(&airframe::quad_x(), p, ideal(), 31, 5.0);
    let home = home_position(&mut sim);
    sim.vehicle_mut()
        .expect("vehicle")
        .set_mission(missions::Mission {
            items: vec![
                waypoint(&home, 40.0, 0.0, 5.0),
                waypoint(&home, 40.0, 20.0, 5.0),
            ],
        });
    assert_eq!(
        command(&mut sim, Command::MissionStart { first: None }),
        CommandResult::Accepted
    );
    run_until(&mut sim, 30.0, |s| s.truth().state.pos_ned_m.x > 10.0).expect("on the leg");
    let heard_s = sim.time_s();
    let t = (heard_s * 1e6) as u64;
    sim.vehicle_mut().expect("vehicle").on_gcs_heartbeat(t);
    let cases = [
        (0, Flown::GoesOn, Mode::Mission),
        (1, Flown::Hold, Mode::Loiter),
        (2, Flown::Return, Mode::Rtl),
        (3, Flown::Land, Mode::Land),
    ];
    for (v, flown, mode) in cases {
        let (r, p) = fly_case(&sim, 60.0, |p| p.commander.nav_dll_act = v);
        let case = format!("NAV_DLL_ACT {v}");
        let from = r.acted().unwrap_or(&r.samples[0]);
        assert_eq!(from.mode, mode, "{case}");
        let figures = judge(&case, &r, &p, flown, from);
        // In-process the client clock is simulated time: the loss is said, and acted on,
        // COM_DL_LOSS_T after the last heartbeat.
        let lost = r.said("Data link lost").expect("the loss is said") - heard_s;
        println!("{case}: {figures}; link lost {lost:.3} s after the last heartbeat");
        let on_time = 2.0..=2.0 + THREE_FRAMES_S;
        assert!(on_time.contains(&lost), "{case}: lost after {lost:.3} s");
        if flown != Flown::GoesOn {
            assert_eq!(Some(from.t_s), r.said("Failsafe: data link lost"), "{case}");
        }
    }
}

/// COM_OBL_RC_ACT: an offboard stream flying 2 m/s north 5 m up stops 8.6 m from home; 1 s
/// later (COM_OF_LOSS_T) it counts lost.
#[test]
fn com_obl_rc_act_each_value_is_flown_when_the_offboard_stream_stops() {
    let mut sim = take_off_to(&airframe::quad_x(), params(), ideal(), 33, 5.0);
    let north = north_2_mps(5.0);
    send_offboard(&mut sim, north);
    assert_eq!(
        command(&mut sim, Command::SetMode(Mode::Offboard)),
        CommandResult::Accepted
    );
    stream_offboard(&mut sim, north, 5.0, |_, _| {});
    // The last setpoint was stamped 20 ms (one period of the stream) before now.
    let last_s = sim.time_s() - 0.02;
    // 0, 1 and 2 name PX4's manual modes, which without a pilot fall back to a hold.
    let cases = [
        (0, Flown::Hold, Mode::Loiter),
        (1, Flown::Height, Mode::Loiter),
        (2, Flown::Hold, Mode::Loiter),
        (3, Flown::Return, Mode::Rtl),
        (4, Flown::Land, Mode::Land),
        (5, Flown::Hold, Mode::Loiter),
    ];
    for (v, flown, mode) in cases {
        let (r, p) = fly_case(&sim, 60.0, |p| p.commander.com_obl_rc_act = v);
        let case = format!("COM_OBL_RC_ACT {v}");
        let from = r.acted().expect("the loss acts");
        assert_eq!(from.mode, mode, "{case}");
        let figures = judge(&case, &r, &p, flown, from);
        let after = from.t_s - last_s;
        println!("{case}: {figures}; acted {after:.3} s after the last setpoint");
        let on_time = p.commander.com_of_loss_t..=p.commander.com_of_loss_t + THREE_FRAMES_S;
        assert!(on_time.contains(&after), "{case}: acted after {after:.3} s");
        assert_eq!(
            Some(from.t_s),
            r.said("Failsafe: offboard setpoints lost"),
            "{case}"
        );
    }
}

/// COM_LOW_BAT_ACT on a pack drained in flight: a full pack (the in-process plant has no
/// floor under its charge, `quadsitl plant --battery-min 0`) hovers 40 m north of home, 10 m
/// up, until the vehicle senses 31 %; from there each case drains it across BAT_LOW_THR 30 %
/// and BAT_CRIT_THR 25 % (about 5.5 s of hover a percent), and BAT_EMERGEN_THR 20 % (warn
/// only, land), 10 % (return: it lands first) or 24 % (return: met on the way home). The
/// thresholds lie inside their parameter ranges, higher than the defaults (15, 7 and 5 %)
/// only to keep the drain short; the vehicle knows the charge only from BATTERY_STATUS, in
/// whole percent.
#[test]
fn com_low_bat_act_each_value_is_flown_on_a_pack_drained_in_flight() {
    // PX4 retired 1 (return mode): the table refuses it, so there is nothing to fly.
    let mut store = autopilot::params::ParamStore::default();
    assert!(store.set("COM_LOW_BAT_ACT", 1.0).is_err());
    let mut sim = take_off_to(&airframe::quad_x(), params(), ideal(), 35, 10.0);
    reposition_from_home(&mut sim, 40.0, 0.0);
    let sensed = |s: &mut Sim| {
        let v = s.vehicle_mut().expect("vehicle");
        v.status().battery.expect("a battery").remaining
    };
    let full = sensed(&mut sim);
    let t0 = sim.time_s();
    run_until(&mut sim, 900.0, |s| sensed(s) <= 0.31).expect("drained to 31 %");
    println!(
        "{:.0} % (sensed after the takeoff) to 31 % in {:.0} s of hover, {:.2} V",
        full * 100.0,
        sim.time_s() - t0,
        sim.truth().battery.voltage_v
    );
    let (low, critical) = (0.30, 0.25);
    // COM_LOW_BAT_ACT, BAT_EMERGEN_THR, what critical flies, what emergency flies.
    let cases = [
        (0, 0.20, Flown::GoesOn, Flown::GoesOn),
        (2, 0.20, Flown::Land, Flown::Land),
        (3, 0.10, Flown::Return, Flown::Return),
        (3, 0.24, Flown::Return, Flown::Land),
    ];
    for (act, emergency, at_critical, at_emergency) in cases {
        // Warn only flies all of it, on past emergency; the others stop once landed.
        let (r, p) = fly_case(&sim, 150.0, |p| {
            p.commander.com_low_bat_act = act;
            p.commander.bat_low_thr = low;
            p.commander.bat_crit_thr = critical;
            p.commander.bat_emergen_thr = emergency;
        });
        let case = format!("COM_LOW_BAT_ACT {act}, BAT_EMERGEN_THR {emergency}");
        let first_at = |below: f64| {
            r.samples
                .iter()
                .find(|s| s.battery.is_some_and(|b| b <= below))
        };
        // The warning comes as the charge reaches BAT_LOW_THR, and changes nothing.
        let low_at = first_at(low).expect("drains to BAT_LOW_THR");
        let crit_at = first_at(critical).expect("drains to BAT_CRIT_THR");
        assert_eq!(
            r.said("Low battery: 30% remaining"),
            Some(low_at.t_s),
            "{case}"
        );
        let before_critical = r.samples.iter().filter(|s| s.t_s < crit_at.t_s);
        assert!(
            before_critical.clone().all(|s| s.mode == Mode::Loiter),
            "{case}"
        );
        let drift = before_critical
            .map(|s| horiz(&s.pos_ned_m, &low_at.pos_ned_m))
            .fold(0.0f64, f64::max);
        assert!(
            drift <= HOLD_M,
            "{case}: holds until critical: {drift:.3} m"
        );
        assert_eq!(
            r.said("Critical battery: 25% remaining"),
            Some(crit_at.t_s),
            "{case}"
        );
        let emergency_at = first_at(emergency);
        let mut figures = format!(
            "{case}: low {:.1} s after the drain began, critical {:.1} s later (held within \
             {drift:.3} m)",
            low_at.t_s - t0,
            crit_at.t_s - low_at.t_s
        );
        // Critical: its action acts at once.
        let critical_mode = match at_critical {
            Flown::GoesOn => Mode::Loiter,
            Flown::Land => Mode::Land,
            _ => Mode::Rtl,
        };
        assert_eq!(crit_at.mode, critical_mode, "{case}");
        if at_critical == at_emergency {
            figures += &format!("; {}", judge(&case, &r, &p, at_critical, crit_at));
        }
        match (at_critical, at_emergency) {
            (Flown::GoesOn, _) => {
                // Warn only: every level said, the hold never left.
                let e = emergency_at.expect("drains to BAT_EMERGEN_THR");
                assert_eq!(
                    r.said("Emergency battery: 20% remaining"),
                    Some(e.t_s),
                    "{case}"
                );
                let drift = r
                    .samples
                    .iter()
                    .map(|s| horiz(&s.pos_ned_m, &low_at.pos_ned_m))
                    .fold(0.0f64, f64::max);
                let lasted = r.samples.last().expect("frames").t_s - e.t_s;
                assert!(
                    lasted >= 20.0,
                    "{case}: flew on {lasted:.1} s past emergency"
                );
                assert!(drift <= HOLD_M, "{case}: holds on: {drift:.3} m");
                figures += &format!(
                    "; emergency {:.1} s after critical, still holding within {drift:.3} m \
                     {lasted:.0} s later",
                    e.t_s - crit_at.t_s
                );
            }
            (Flown::Return, Flown::Return) => {
                // Home and landed before the pack reaches emergency.
                assert!(
                    emergency_at.is_none_or(|e| !e.armed),
                    "{case}: {emergency_at:?}"
                );
                assert_eq!(r.said("Emergency battery"), None, "{case}");
            }
            (Flown::Return, Flown::Land) => {
                // Emergency on the way home: lands where it is.
                let e = emergency_at.expect("drains to BAT_EMERGEN_THR on the way");
                assert_eq!(e.mode, Mode::Land, "{case}");
                assert_eq!(r.entered(Mode::Land).map(|s| s.t_s), Some(e.t_s), "{case}");
                let (was, away) = (
                    from_takeoff_m(&crit_at.pos_ned_m),
                    from_takeoff_m(&e.pos_ned_m),
                );
                assert!(
                    away > 10.0 && away < was - 5.0,
                    "{case}: on the way home, {was:.1} m from it at critical, {away:.1} m now"
                );
                figures += &format!(
                    "; emergency {:.1} s after critical: {}",
                    e.t_s - crit_at.t_s,
                    judge(&case, &r, &p, Flown::Land, e)
                );
            }
            _ => {}
        }
        println!("{figures}");
    }
}

/// COM_POS_FS_DELAY: in a hold 10 m up the GPS goes off; the vehicle dead-reckons until its
/// own estimate says the horizontal position is no longer valid, and lands that delay later,
/// not sooner, for two delays.
#[test]
fn position_loss_lands_com_pos_fs_delay_after_the_estimate_gives_it_up() {
    use sim_plant::faults::{Fault, SensorFault, SensorKind};
    let mut sim = take_off_to(&airframe::quad_x(), params(), ideal(), 37, 10.0);
    sim.run_for(3.0);
    let gps_off = Fault::sensor(SensorKind::Gps, 0, SensorFault::Off);
    sim.plant_mut().apply_fault(gps_off).expect("GPS off");
    let off_s = sim.time_s();
    for delay in [1.0, 5.0] {
        let (r, p) = fly_case(&sim, 150.0, |p| p.commander.com_pos_fs_delay = delay);
        let case = format!("COM_POS_FS_DELAY {delay}");
        let invalid = r
            .samples
            .iter()
            .find(|s| !s.pos_valid)
            .expect("the estimate gives the position up");
        let acted = r.acted().expect("the loss acts");
        assert_eq!(acted.mode, Mode::Land, "{case}");
        // Invalid all along the delay (a valid frame would restart it), and no sooner.
        assert!(
            r.samples
                .iter()
                .filter(|s| s.t_s >= invalid.t_s && s.t_s <= acted.t_s)
                .all(|s| !s.pos_valid),
            "{case}"
        );
        let after = acted.t_s - invalid.t_s;
        let on_time = delay..=delay + THREE_FRAMES_S;
        assert!(on_time.contains(&after), "{case}: acted {after:.3} s after");
        assert_eq!(
            r.said("Failsafe: position estimate lost, landing"),
            Some(acted.t_s),
            "{case}"
        );
        let figures = judge(&case, &r, &p, Flown::Land, acted);
        println!(
            "{case}: {figures}; the estimate gave the position up {:.1} s after the GPS went off, \
             landing {after:.3} s later",
            invalid.t_s - off_s
        );
    }
}
