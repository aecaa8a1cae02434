//! Commands from ground stations: each checked against the vehicle's state and answered
//! with a result and, when refused, the reason a pilot reads.

use airframe::frames::{Euler, Geodetic};

use super::Vehicle;
use crate::commander::{Command, CommandResult, Mode, PrearmFacts, Severity, prearm_check};
use crate::estimator::Estimate;
use crate::navigator::Task;
use crate::status::{Health, Home};

/// The pre-arm facts as of now (`None` before the first frame).
pub(super) fn prearm_facts(v: &Vehicle, est: &Estimate, h: &Health) -> Option<PrearmFacts> {
    (v.time_us > 0).then(|| PrearmFacts {
        attitude_valid: est.flags.attitude_valid,
        tilt_valid: est.flags.tilt_valid,
        heading_aligned: est.heading_aligned,
        has_mag: v.params.flight.ekf.has_mag,
        velocity_valid: est.flags.velocity_valid,
        horiz_pos_valid: est.flags.horiz_pos_valid,
        alt_valid: est.flags.alt_valid,
        gps_3d_fix: h.gps,
        home_set: v.home.is_some(),
        gyro_ok: h.gyro,
        accel_ok: h.accel,
        baro_ok: h.baro,
        mag_ok: h.mag,
        battery_remaining: v.battery.map(|b| b.remaining),
        failsafe_active: v.failsafe.is_some(),
        geofence_breach: v.geofence.breach(),
        mode: v.mode,
    })
}

/// Carries out `cmd` or says why not.
pub(super) fn handle(v: &mut Vehicle, cmd: Command) -> CommandResult {
    let result = match cmd {
        Command::Arm { force } => arm(v, force),
        Command::Disarm { force } => disarm(v, force),
        Command::Takeoff { alt_amsl_m } => takeoff(v, alt_amsl_m),
        Command::Land => set_mode(v, Mode::Land),
        Command::ReturnToLaunch => set_mode(v, Mode::Rtl),
        Command::SetMode(mode) => set_mode(v, mode),
        Command::MissionStart { first } => mission_start(v, first),
        Command::Reposition {
            lat_deg,
            lon_deg,
            alt_amsl_m,
            yaw_rad,
        } => reposition(v, lat_deg, lon_deg, alt_amsl_m, yaw_rad),
        Command::SetHome(at) => set_home(v, at),
        Command::ChangeSpeed { speed_mps } => {
            v.navigator.set_cruise_speed(speed_mps);
            CommandResult::Accepted
        }
    };
    match &result {
        CommandResult::Denied(why)
        | CommandResult::TemporarilyRejected(why)
        | CommandResult::Failed(why) => {
            let text = why.clone();
            v.notice(Severity::Critical, text);
        }
        CommandResult::Accepted => {}
    }
    result
}

fn arm(v: &mut Vehicle, force: bool) -> CommandResult {
    if v.armed {
        return CommandResult::Accepted;
    }
    if !force {
        let est = v.core.estimate();
        let h = v.health(est);
        let Some(facts) = prearm_facts(v, est, &h) else {
            return CommandResult::TemporarilyRejected("Preflight Fail: no sensor data yet".into());
        };
        if let Err(e) = prearm_check(&facts, &v.params.commander) {
            return if e.temporary {
                CommandResult::TemporarilyRejected(e.reason)
            } else {
                CommandResult::Denied(e.reason)
            };
        }
    }
    v.armed = true;
    v.armed_client_us = Some(v.client_us);
    v.flown_since_arm = false;
    v.landed_after_flight.reset();
    v.nav_setpoint = None;
    // PX4 sets home where the vehicle arms.
    set_home_here(v);
    v.notice(
        Severity::Info,
        if force { "Armed (forced)" } else { "Armed" },
    );
    v.start_task();
    CommandResult::Accepted
}

fn disarm(v: &mut Vehicle, force: bool) -> CommandResult {
    if !v.armed {
        return CommandResult::Accepted;
    }
    if !force && !v.land.landed() {
        return CommandResult::Denied("Disarming denied: not landed".into());
    }
    v.disarm(if force { "forced" } else { "by command" });
    CommandResult::Accepted
}

fn takeoff(v: &mut Vehicle, alt_amsl_m: Option<f64>) -> CommandResult {
    let est = v.core.estimate();
    if !(est.flags.horiz_pos_valid && est.flags.velocity_valid && est.flags.alt_valid) {
        return CommandResult::TemporarilyRejected("Takeoff denied: no position estimate".into());
    }
    if v.armed && !v.land.landed() {
        return CommandResult::Denied("Takeoff denied: already flying".into());
    }
    // A target below the vehicle would be no takeoff: climb at least 1 m.
    let floor = v
        .position()
        .map_or(f64::NEG_INFINITY, |p| p.alt_amsl_m + 1.0);
    let target = match alt_amsl_m {
        Some(a) if a.is_finite() => a.max(floor),
        _ => v.default_takeoff_amsl_m(),
    };
    v.pending_takeoff_amsl_m = Some(target);
    v.enter_mode(Mode::Takeoff);
    CommandResult::Accepted
}

/// Why `mode` cannot be flown now, if it cannot.
fn mode_refusal(v: &Vehicle, mode: Mode) -> Option<String> {
    let est = v.core.estimate();
    let f = est.flags;
    let name = mode.name();
    if mode.requires_position() && !(f.horiz_pos_valid && f.velocity_valid) {
        return Some(format!("Switching to {name} denied: no position estimate"));
    }
    if mode.requires_altitude() && !f.alt_valid {
        return Some(format!("Switching to {name} denied: no altitude estimate"));
    }
    if mode.requires_home() && v.home.is_none() {
        return Some(format!("Switching to {name} denied: no home position"));
    }
    if mode == Mode::Offboard {
        let fresh = v.offboard_sp.is_some_and(|s| {
            v.client_us.saturating_sub(s.client_us) as f64 * 1e-6
                <= v.params.commander.com_of_loss_t
        });
        if !fresh {
            return Some("Switching to OFFBOARD denied: no offboard setpoints".into());
        }
    }
    None
}

fn set_mode(v: &mut Vehicle, mode: Mode) -> CommandResult {
    if let Some(why) = mode_refusal(v, mode) {
        return CommandResult::TemporarilyRejected(why);
    }
    if matches!(mode, Mode::Land | Mode::Rtl) && (!v.armed || v.land.landed()) {
        return CommandResult::Denied(format!("{} denied: not flying", mode.name()));
    }
    if mode == Mode::Mission && v.navigator.mission().items.is_empty() {
        return CommandResult::Denied("Mission denied: no mission uploaded".into());
    }
    // PX4 flies no mission its feasibility check fails (a fence or a limit set since).
    if mode == Mode::Mission
        && let Err(e) = v.check_mission(v.navigator.mission())
    {
        return CommandResult::Denied(format!("Mission denied: item {}: {e}", e.seq));
    }
    if mode == Mode::Takeoff && v.armed && !v.land.landed() {
        return CommandResult::Denied("Takeoff denied: already flying".into());
    }
    // The user takes over from a failsafe by choosing a mode, as in PX4; a failsafe that
    // still holds is not re-applied until its condition clears and returns.
    v.enter_mode(mode);
    CommandResult::Accepted
}

fn mission_start(v: &mut Vehicle, first: Option<u16>) -> CommandResult {
    if let Some(seq) = first
        && !v.navigator.set_current(seq)
    {
        return CommandResult::Denied(format!("Mission start denied: no item {seq}"));
    }
    set_mode(v, Mode::Mission)
}

fn reposition(
    v: &mut Vehicle,
    lat_deg: f64,
    lon_deg: f64,
    alt_amsl_m: Option<f64>,
    yaw_rad: Option<f64>,
) -> CommandResult {
    if !v.armed || v.land.landed() {
        return CommandResult::Denied("Reposition denied: not flying".into());
    }
    if let Some(why) = mode_refusal(v, Mode::Loiter) {
        return CommandResult::TemporarilyRejected(why);
    }
    let Some(input) = v.nav_input() else {
        return CommandResult::TemporarilyRejected("Reposition denied: no position".into());
    };
    let here = input.origin.offset_ned(&input.pos_ned_m);
    let target = Geodetic {
        lat_deg,
        lon_deg,
        alt_amsl_m: alt_amsl_m.unwrap_or(here.alt_amsl_m),
    };
    if let Some(b) = v.target_breach(&target) {
        return CommandResult::Denied(format!("Reposition denied: the target is {b}"));
    }
    v.mode = Mode::Loiter;
    v.nav_setpoint = None;
    v.navigator.start(Task::GoTo { target, yaw_rad }, &input);
    v.notice(Severity::Info, "Repositioning");
    CommandResult::Accepted
}

fn set_home(v: &mut Vehicle, at: Option<Geodetic>) -> CommandResult {
    match at {
        None => {
            if set_home_here(v) {
                CommandResult::Accepted
            } else {
                CommandResult::TemporarilyRejected("Set home denied: no position".into())
            }
        }
        Some(g) => {
            let est = v.core.estimate();
            let Some(origin) = est.origin.filter(|_| est.flags.horiz_pos_valid) else {
                return CommandResult::TemporarilyRejected("Set home denied: no position".into());
            };
            let local_ned_m = origin.ned_to(&g);
            let away_m = (local_ned_m - est.pos_ned_m).xy().norm();
            let max_m = v.params.commander.com_home_max_d;
            if away_m.is_nan() || away_m > max_m {
                return CommandResult::Denied(format!(
                    "Set home denied: {:.0} km away, more than COM_HOME_MAX_D ({:.0} km)",
                    away_m / 1e3,
                    max_m / 1e3
                ));
            }
            v.home = Some(Home {
                position: g,
                local_ned_m,
                yaw_rad: Euler::from_quaternion(&est.attitude).yaw_rad,
            });
            CommandResult::Accepted
        }
    }
}

/// Home where the vehicle is now; `false` without a valid global position.
pub(super) fn set_home_here(v: &mut Vehicle) -> bool {
    let est = v.core.estimate();
    let (Some(origin), true) = (est.origin, est.flags.horiz_pos_valid && est.flags.alt_valid)
    else {
        return false;
    };
    v.home = Some(Home {
        position: origin.offset_ned(&est.pos_ned_m),
        local_ned_m: est.pos_ned_m,
        yaw_rad: Euler::from_quaternion(&est.attitude).yaw_rad,
    });
    true
}
