//! Starting in the air: a simulation that begins with the vehicle hovering (a Monte Carlo
//! trial of a hover, an upset, a fault in flight) skips the ground's state machine — arming,
//! pre-arm checks, takeoff — and starts where a takeoff would have left it: armed, flown
//! since arming, airborne by the land detector's account, in AUTO.LOITER. The hold point is
//! taken by the navigator at the first frame with a local origin, as after a takeoff.

use super::Vehicle;
use crate::commander::{Mode, Severity};

impl Vehicle {
    /// Puts a new vehicle in the air, `height_above_ground_m` above the ground, armed and
    /// holding (AUTO.LOITER at its first valid position). Call before the first frame; a
    /// vehicle never told so starts disarmed on the ground.
    pub fn start_airborne(&mut self, height_above_ground_m: f64) {
        self.armed = true;
        self.armed_client_us = Some(self.client_us);
        self.flown_since_arm = true;
        self.landed_after_flight.reset();
        self.mode = Mode::Loiter;
        self.nav_setpoint = None;
        self.awaiting_estimate = true;
        // The local origin is the first fix, taken up here: the ground is below it.
        self.land.set_airborne(height_above_ground_m);
        self.notice(Severity::Info, "Armed (started in the air): holding");
    }
}
