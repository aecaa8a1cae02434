//! What the commander watches every frame: the land detector, home, the disarm timers, the
//! battery, the links and the failsafes. Simulated time for the vehicle's own behaviour, the
//! client clock for what waits on a person or a client (SPEC §4).

use super::Vehicle;
use super::commands::set_home_here;
use crate::commander::{
    BatteryLevel, FailsafeAction, FailsafeFlags, LandInput, Mode, RotorVerdict, Severity,
    failsafe_action,
};
use crate::sensors::{ImuEvent, VoteEvent};

fn secs(us: u64) -> f64 {
    us as f64 * 1e-6
}

/// The failsafe policy's inputs as of now.
pub(super) fn flags(v: &Vehicle) -> FailsafeFlags {
    let offboard_lost = v.offboard_sp.is_none_or(|s| {
        secs(v.client_us.saturating_sub(s.client_us)) > v.params.commander.com_of_loss_t
    });
    let position_lost =
        !v.awaiting_estimate && v.health.position_lost(v.params.commander.com_pos_fs_delay);
    FailsafeFlags {
        armed: v.armed,
        landed: v.land.landed(),
        mode: v.mode,
        data_link_lost: v.data_link_lost,
        offboard_lost,
        battery: v.battery_level,
        position_lost,
        has_home: v.home.is_some(),
        motor_lost_s: v
            .motor_lost
            .map(|(_, at)| secs(v.time_us.saturating_sub(at))),
        can_hold: v.motor_count > 4,
        imu_lost: v.core.on_imu_model(),
        geofence_breached: v.geofence.breach().is_some(),
    }
}

impl Vehicle {
    /// After the flight core stepped: update what the commander watches and act on it.
    pub(super) fn supervise(&mut self) {
        let est = *self.core.estimate();
        let landed = self.land.update(&LandInput {
            time_us: self.time_us,
            armed: self.armed,
            vel_ned_mps: [est.vel_ned_mps.x, est.vel_ned_mps.y, est.vel_ned_mps.z],
            horiz_vel_valid: est.flags.velocity_valid,
            pos_d_m: est.pos_ned_m.z,
            thrust_norm: self.core.thrust_norm(),
            hover_thrust: self.core.hover_thrust(),
            landing_descent_mps: self.landing_descent_mps(),
        });
        if self.home.is_none() && est.origin.is_some() && set_home_here(self) {
            self.notice(Severity::Info, "Home position set");
        }
        self.follow_resets(&est);
        let changes = self.health.on_estimate(&est);
        let f = est.flags;
        self.awaiting_estimate &=
            !(f.attitude_valid && f.velocity_valid && f.horiz_pos_valid && f.alt_valid);
        if changes.attitude_fault_began {
            self.notice(
                Severity::Critical,
                "Attitude estimate fault: recovering from GPS velocity and the field",
            );
        }
        if changes.attitude_fault_ended {
            self.notice(Severity::Info, "Attitude estimate recovered");
        }
        let at_s = secs(self.time_us);
        if changes.gps_lost {
            let doing = match (self.armed && !landed, self.params.flight.ekf.drag_ctrl) {
                (true, true) => ": dead reckoning on drag and wind",
                (true, false) => ": dead reckoning",
                (false, _) => "",
            };
            self.notice(
                Severity::Critical,
                format!("GPS lost at {at_s:.1} s{doing}"),
            );
        }
        if changes.gps_stuck {
            self.notice(
                Severity::Critical,
                format!("GPS stuck at {at_s:.1} s: the same fix while moving, not used"),
            );
        }
        if changes.heading_found {
            self.notice(
                Severity::Info,
                format!("Heading found from GPS velocity at {at_s:.1} s: position modes available"),
            );
        }
        if changes.baro_failed {
            let doing = if self.health.gps_3d_fix() {
                "height held on GPS velocity"
            } else {
                "height held on the accelerometers alone"
            };
            self.notice(
                Severity::Critical,
                format!("Baro failed at {at_s:.1} s: {doing}"),
            );
        }
        if changes.baro_back {
            self.notice(Severity::Info, format!("Baro back at {at_s:.1} s"));
        }
        if changes.gps_regained {
            self.notice(Severity::Info, format!("GPS regained at {at_s:.1} s"));
        }
        self.watch_rotors(&est);
        self.watch_imus();
        if self.armed {
            self.watch_disarm_timers(landed);
        }
        self.watch_battery();
        self.watch_data_link();
        self.watch_geofence();
        self.apply_failsafes();
    }

    /// The descent the navigator commands while it lands (auto modes only).
    pub(super) fn landing_descent_mps(&self) -> Option<f64> {
        if !(self.mode.is_auto() && self.navigator.is_landing()) {
            return None;
        }
        self.nav_setpoint
            .map(|sp| sp.vel_ned_mps.z)
            .filter(|vz| vz.is_finite())
    }

    fn watch_disarm_timers(&mut self, landed: bool) {
        let p = self.params.commander;
        if !landed {
            self.flown_since_arm = true;
        }
        let on_ground = self
            .landed_after_flight
            .track(landed && self.flown_since_arm, self.time_us);
        if !landed {
            return;
        }
        if let Some(on_ground_us) = on_ground {
            if p.com_disarm_land > 0.0 && secs(on_ground_us) >= p.com_disarm_land {
                self.notice(Severity::Info, "Landing detected");
                self.disarm("landed");
            }
        } else if p.com_disarm_prflt > 0.0
            && !self.wants_to_leave_ground()
            && let Some(at) = self.armed_client_us
            && secs(self.client_us.saturating_sub(at)) >= p.com_disarm_prflt
        {
            self.disarm("no takeoff");
        }
    }

    /// Move every held position with the estimate's resets (the vehicle stays where it
    /// is), and say when the filter gave in to a GPS it had been rejecting.
    fn follow_resets(&mut self, est: &crate::estimator::Estimate) {
        let (now, seen) = (est.resets, self.resets_seen);
        self.resets_seen = now;
        if now.yaw_count != seen.yaw_count {
            let delta = now.yaw_sum_rad - seen.yaw_sum_rad;
            self.navigator.shift_yaw(delta);
            self.manual.shift_yaw(delta);
            if let Some(sp) = &mut self.nav_setpoint {
                sp.yaw_rad += delta;
            }
        }
        if now.pos_count == seen.pos_count {
            return;
        }
        let delta = now.pos_sum_ned_m - seen.pos_sum_ned_m;
        self.navigator.shift(&delta);
        self.manual.shift(&delta);
        if let Some(sp) = &mut self.nav_setpoint {
            sp.pos_ned_m += delta;
        }
        if now.pos_to_rejected_gps != seen.pos_to_rejected_gps {
            self.notice(
                Severity::Warning,
                format!(
                    "Position estimate reset to GPS at {:.1} s: {:.1} m, its fixes disagreed for \
                     {:.0} s",
                    secs(self.time_us),
                    delta.xy().norm(),
                    self.params.flight.ekf.reset_tout_s
                ),
            );
        }
    }

    /// Rotor failures from the vehicle's own response and its ESCs: fly on without a lost
    /// rotor (a quad spinning on three, a hexa re-allocated) and say so.
    fn watch_rotors(&mut self, est: &crate::estimator::Estimate) {
        let commanded = self
            .armed
            .then(|| self.core.trace().allocation.map(|a| a.rotor_thrust_norm))
            .flatten();
        let clear = self.clear_of_ground(est);
        let verdict = self.rotors.update(
            self.time_us,
            est.rate_body_radps,
            commanded.as_ref(),
            self.esc.as_ref(),
            clear,
        );
        let at_s = secs(self.time_us);
        match verdict {
            Some(RotorVerdict::Lost { index, by_esc }) => {
                let name = self.rotor_name(index);
                let how = if by_esc {
                    "ESC telemetry"
                } else {
                    "its response"
                };
                let doing = if !self.core.on_rotor_lost(index) {
                    "no way to fly on"
                } else if self.motor_count == 4 {
                    "flying on three rotors, yaw given up"
                } else if self.core.heading_free() {
                    "re-allocated over the others, heading left free"
                } else {
                    "re-allocated over the others"
                };
                self.motor_lost = Some((index, self.time_us));
                self.notice(
                    Severity::Emergency,
                    format!("{name} lost at {at_s:.1} s (from {how}): {doing}"),
                );
            }
            Some(RotorVerdict::EscAgrees { index }) => {
                let name = self.rotor_name(index);
                self.notice(
                    Severity::Critical,
                    format!("{name} stopped: ESC telemetry agrees at {at_s:.1} s"),
                );
            }
            Some(RotorVerdict::Weak { index }) => {
                let name = self.rotor_name(index);
                self.notice(
                    Severity::Warning,
                    format!("{name} weak at {at_s:.1} s: less thrust than commanded"),
                );
            }
            None => {}
        }
    }

    /// Say what the IMU vote decided: an instance failed and what is flown on now, or one
    /// back as a spare.
    fn watch_imus(&mut self) {
        let mut events = Vec::new();
        self.core.take_imu_events(&mut events);
        let at_s = secs(self.time_us);
        for ImuEvent { kind, event } in events {
            let name = kind.name();
            let (severity, text) = match event {
                VoteEvent::Failed {
                    instance,
                    why,
                    now_using,
                } => {
                    let doing = match now_using {
                        Some(j) if j != instance => {
                            format!("switched to {} {}", name.to_lowercase(), j + 1)
                        }
                        Some(j) => format!("still on {} {}", name.to_lowercase(), j + 1),
                        None => format!(
                            "no {} left, flying on the airframe's model of it, landing",
                            name.to_lowercase()
                        ),
                    };
                    let severity = if now_using.is_some() {
                        Severity::Critical
                    } else {
                        Severity::Emergency
                    };
                    (
                        severity,
                        format!(
                            "{name} {} failed at {at_s:.1} s ({}): {doing}",
                            instance + 1,
                            why.word()
                        ),
                    )
                }
                VoteEvent::Back { instance } => (
                    Severity::Info,
                    format!("{name} {} back at {at_s:.1} s", instance + 1),
                ),
            };
            self.notice(severity, text);
        }
    }

    fn watch_battery(&mut self) {
        let Some(b) = self.battery else { return };
        let level = BatteryLevel::of(b.remaining, &self.params.commander);
        if level > self.battery_level {
            let pct = (b.remaining * 100.0).round();
            let (severity, text) = match level {
                BatteryLevel::Low => (Severity::Warning, format!("Low battery: {pct}% remaining")),
                BatteryLevel::Critical => (
                    Severity::Critical,
                    format!("Critical battery: {pct}% remaining"),
                ),
                BatteryLevel::Emergency => (
                    Severity::Emergency,
                    format!("Emergency battery: {pct}% remaining"),
                ),
                BatteryLevel::Ok => (Severity::Info, String::new()),
            };
            self.notice(severity, text);
        }
        self.battery_level = level;
    }

    fn watch_data_link(&mut self) {
        let Some(last) = self.gcs_heartbeat_client_us else {
            return;
        };
        let lost = secs(self.client_us.saturating_sub(last)) > self.params.commander.com_dl_loss_t;
        if lost && !self.data_link_lost {
            self.data_link_lost = true;
            self.notice(Severity::Critical, "Data link lost");
        }
    }

    /// Acts when the failsafe policy asks for more than what is acting now.
    fn apply_failsafes(&mut self) {
        let decided = failsafe_action(&flags(self), &self.params.commander);
        let Some((action, reason)) = decided else {
            if self.failsafe.take().is_some() {
                self.notice(Severity::Info, "Failsafe cleared");
            }
            return;
        };
        if self.failsafe.is_some_and(|a| a >= action) {
            return;
        }
        self.failsafe = Some(action);
        let (mode, doing) = match action {
            FailsafeAction::Hold => (Mode::Loiter, "holding"),
            FailsafeAction::Return => (Mode::Rtl, "returning"),
            FailsafeAction::Land => (Mode::Land, "landing"),
            FailsafeAction::Terminate => {
                self.notice(
                    Severity::Emergency,
                    format!("Failsafe: {}, terminating the flight", reason.text()),
                );
                self.disarm("flight termination");
                return;
            }
            FailsafeAction::None => return,
        };
        self.notice(
            Severity::Critical,
            format!("Failsafe: {}, {doing}", reason.text()),
        );
        if self.mode != mode {
            self.enter_mode(mode);
        }
    }
}
