//! The commander: arming, the mode state machine, the land detector, the geofence watch and
//! the failsafes.
//! Pure: commands and client inputs arrive as values with the clocks they were read at;
//! the simulated clock comes with each sensor frame.

mod arming;
mod failsafe;
mod geofence;
mod health;
mod land_detector;
mod mode;
mod params;
mod rotor_monitor;

pub use arming::{PrearmFacts, PrearmFailure, prearm_check};
pub use failsafe::{BatteryLevel, FailsafeFlags, FailsafeReason, failsafe_action};
pub use geofence::{
    Breach, CHECK_PERIOD_US, CLEAR_AFTER_US, FenceLimits, GeofenceChange, GeofenceMonitor,
    breach_at,
};
pub use health::{HealthChanges, HealthMonitor};
pub use land_detector::{LandDetector, LandDetectorParams, LandInput};
pub use mode::{FlownBy, Liftoff, Mode};
pub use params::{CommanderParams, FailsafeAction};
pub use rotor_monitor::{EscSample, RotorMonitor, RotorVerdict};

use airframe::frames::Geodetic;

/// A command from a ground station or script, in the vehicle's own terms (the edge decodes
/// MAVLink into these and checks every number first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Arm (`force`: skip the pre-arm checks, as PX4's 21196).
    Arm { force: bool },
    /// Disarm (`force`: also in the air).
    Disarm { force: bool },
    /// Take off to `alt_amsl_m`, or MIS_TAKEOFF_ALT above the present position when `None`.
    Takeoff { alt_amsl_m: Option<f64> },
    /// Land where the vehicle is.
    Land,
    /// Return home and land.
    ReturnToLaunch,
    /// Switch to a mode.
    SetMode(Mode),
    /// Start (or resume) the mission, optionally from item `first`.
    MissionStart { first: Option<u16> },
    /// Fly to a point and hold there; `alt_amsl_m` `None` keeps the present altitude.
    Reposition {
        lat_deg: f64,
        lon_deg: f64,
        alt_amsl_m: Option<f64>,
        yaw_rad: Option<f64>,
    },
    /// Set home here (`None`) or at a position.
    SetHome(Option<Geodetic>),
    /// Horizontal cruise speed from now on, m/s (`None`: back to MPC_XY_CRUISE).
    ChangeSpeed { speed_mps: Option<f64> },
}

/// How a command was taken (COMMAND_ACK's MAV_RESULT, with the reason a pilot reads).
#[derive(Debug, Clone, PartialEq)]
pub enum CommandResult {
    Accepted,
    /// Not now (e.g. the estimator is still converging); worth retrying.
    TemporarilyRejected(String),
    /// Not in this state (e.g. a pre-arm check fails).
    Denied(String),
    /// Accepted but it could not be carried out.
    Failed(String),
}

/// How loud a notice is (STATUSTEXT severity).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Emergency,
    Critical,
    Warning,
    Notice,
    Info,
}

/// Something a pilot must know: an arming refusal, a failsafe, a mode change.
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    pub severity: Severity,
    pub text: String,
}
