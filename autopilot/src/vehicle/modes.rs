//! What each mode flies: entering a mode starts its task; every frame the present mode's
//! pilot — the navigator, the sticks or an offboard stream — makes the setpoint the flight
//! core flies. Which pilot and when it lifts off are the mode's own data (`Mode::flown_by`,
//! `Mode::liftoff`).

use airframe::frames::Geodetic;
use nalgebra::Vector3;

use super::manual::{self, StickScale, Sticks};
use super::{NAV_PERIOD_US, Stamped, Vehicle};
use crate::commander::{FlownBy, Liftoff, Mode, Severity};
use crate::control::TrajectorySetpoint;
use crate::flight::Setpoint;
use crate::navigator::{NavEvent, ReturnTo, Task};

impl Vehicle {
    /// Switches mode and starts what the mode flies.
    pub(super) fn enter_mode(&mut self, mode: Mode) {
        let changed = mode != self.mode;
        self.mode = mode;
        self.nav_setpoint = None;
        if matches!(mode.flown_by(), FlownBy::Sticks { .. }) {
            self.manual.reset();
        }
        if self.armed {
            self.start_task();
        }
        if changed {
            self.notice(Severity::Info, format!("Mode: {}", mode.name()));
        }
        if mode == Mode::Rtl && self.armed {
            self.say_return_destination();
        }
    }

    /// Where the return just started goes, when it is not home.
    fn say_return_destination(&mut self) {
        let Some(input) = self.nav_input() else {
            return;
        };
        if let ReturnTo::Rally(i) = self.navigator.return_destination(&input)
            && let Some(r) = self.navigator.rally().get(i)
        {
            let here = input.origin.offset_ned(&input.pos_ned_m);
            let to = Geodetic {
                lat_deg: r.lat_deg,
                lon_deg: r.lon_deg,
                alt_amsl_m: here.alt_amsl_m,
            };
            let away_m = here.ned_to(&to).xy().norm();
            self.notice(
                Severity::Info,
                format!("Returning to rally point {i}, {away_m:.0} m away"),
            );
        }
    }

    /// Starts the navigator on the task the present mode flies (armed only).
    pub(super) fn start_task(&mut self) {
        let Some(input) = self.nav_input() else {
            return;
        };
        let task = match self.mode {
            Mode::Takeoff => {
                let alt = self
                    .pending_takeoff_amsl_m
                    .take()
                    .unwrap_or_else(|| self.default_takeoff_amsl_m());
                Task::Takeoff { alt_amsl_m: alt }
            }
            Mode::Loiter => Task::Loiter,
            Mode::Mission => Task::Mission,
            Mode::Rtl => Task::Rtl,
            Mode::Land => Task::Land,
            Mode::PosCtl | Mode::AltCtl | Mode::Offboard => return,
        };
        self.navigator.start(task, &input);
    }

    /// MIS_TAKEOFF_ALT above where the vehicle is now, m AMSL.
    pub(super) fn default_takeoff_amsl_m(&self) -> f64 {
        let here = self.position().map_or(0.0, |p| p.alt_amsl_m);
        here + self.params.navigator.mis_takeoff_alt
    }

    /// What the flight core flies this frame.
    pub(super) fn setpoint(&mut self) -> Setpoint {
        if !self.armed {
            return Setpoint::Idle;
        }
        if self.mode.flown_by() == FlownBy::Offboard
            && let Some(sp) = self.offboard_sp
        {
            return sp.value;
        }
        // The navigator runs on the ground too: it sees the landing it flew end (a mission's
        // land item is reached there).
        if self.time_us >= self.next_nav_us || self.nav_setpoint.is_none() {
            self.nav_setpoint = self.nav_tick();
            self.next_nav_us = self.time_us + NAV_PERIOD_US;
        }
        let touched_down = self.land.ground_contact() && self.landing_descent_mps().is_some();
        if touched_down || (self.land.landed() && !self.wants_to_leave_ground()) {
            // Armed on the ground: spin at idle, as PX4 does, until something lifts off. An
            // automatic landing idles from the ground contact on.
            return Setpoint::Rates {
                rate_radps: Vector3::zeros(),
                thrust_norm: 0.0,
            };
        }
        match self.nav_setpoint {
            Some(sp) => Setpoint::Trajectory(sp),
            // No origin yet: nothing given means "hold still" on every axis the estimate
            // supports (the flight core drops the rest: level, hover thrust).
            None => Setpoint::Trajectory(TrajectorySetpoint::default()),
        }
    }

    /// Whether the present mode is taking the vehicle off the ground.
    pub(super) fn wants_to_leave_ground(&self) -> bool {
        match self.mode.liftoff() {
            Liftoff::Now => true,
            Liftoff::UnlessLanding => !self.navigator.is_landing(),
            Liftoff::OnClimbStick => self.sticks.is_some_and(|s| s.value.wants_climb()),
            Liftoff::Never => false,
        }
    }

    /// One 50 Hz tick of the navigator or the manual modes.
    pub(super) fn nav_tick(&mut self) -> Option<TrajectorySetpoint> {
        let input = self.nav_input()?;
        let dt = self
            .last_nav_us
            .filter(|&t| self.time_us > t)
            .map_or(NAV_PERIOD_US as f64 * 1e-6, |t| {
                ((self.time_us - t) as f64 * 1e-6).min(0.1)
            });
        self.last_nav_us = Some(self.time_us);
        if let FlownBy::Sticks { hold_position } = self.mode.flown_by() {
            let fresh = |s: &Stamped<Sticks>| {
                self.client_us.saturating_sub(s.client_us) as f64 * 1e-6 <= manual::STICKS_STALE_S
            };
            let sticks = self
                .sticks
                .filter(fresh)
                .map_or(Sticks::CENTRE, |s| s.value);
            let scale = StickScale::new(&self.params.manual, &self.params.flight.control);
            return Some(self.manual.update(
                &scale,
                &sticks,
                hold_position,
                input.pos_ned_m,
                input.vel_ned_mps,
                input.yaw_rad,
                dt,
            ));
        }
        if self.navigator.task().is_none() {
            self.start_task();
        }
        let mut events = Vec::new();
        let sp = self.navigator.step(&input, &mut events);
        for e in events {
            self.on_nav_event(e);
        }
        Some(sp)
    }

    pub(super) fn on_nav_event(&mut self, event: NavEvent) {
        match event {
            NavEvent::TakeoffDone if self.mode == Mode::Takeoff => {
                // The navigator goes on to hold the takeoff altitude itself (as PX4's loiter
                // after takeoff holds the takeoff setpoint): switch mode, keep its task.
                self.mode = Mode::Loiter;
                self.notice(Severity::Info, "Takeoff complete: holding");
                self.notice(Severity::Info, format!("Mode: {}", Mode::Loiter.name()));
            }
            NavEvent::ReturnRequested if self.mode == Mode::Mission => {
                self.enter_mode(Mode::Rtl);
            }
            NavEvent::MissionDone => {
                self.notice(Severity::Info, "Mission finished");
            }
            NavEvent::LandingStarted => {
                self.notice(Severity::Info, "Landing");
            }
            _ => {}
        }
        self.nav_events.push(event);
    }
}
