//! The navigator: flies the AUTO modes (takeoff, hold, mission, return, land, go-to) as
//! smooth trajectories for the position controller. Pure: the commander passes the
//! vehicle's state and simulated time in; mission positions become local NED through the
//! estimator's origin.

mod params;
mod stub;
pub use stub::Navigator;

pub use params::NavigatorParams;

use airframe::frames::Geodetic;
use nalgebra::Vector3;

use crate::status::Home;

/// What the navigator needs to know about the vehicle each frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavInput {
    /// Simulated time, µs.
    pub time_us: u64,
    /// Estimated position, local NED m.
    pub pos_ned_m: Vector3<f64>,
    /// Estimated velocity, NED m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Estimated heading, rad.
    pub yaw_rad: f64,
    /// The local frame's origin (mission positions are converted through it).
    pub origin: Geodetic,
    pub home: Option<Home>,
    /// The land detector's verdict.
    pub landed: bool,
}

/// An activity the commander asks the navigator to fly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Task {
    /// Climb straight up to this altitude, then hold.
    Takeoff { alt_amsl_m: f64 },
    /// Hold where the vehicle is (stopping smoothly).
    Loiter,
    /// Fly the mission from its current item (taking off first when landed).
    Mission,
    /// Climb to RTL_RETURN_ALT if lower, fly home, descend, land.
    Rtl,
    /// Land where the vehicle is.
    Land,
    /// Fly to a point and hold there (DO_REPOSITION), facing `yaw_rad` if given.
    GoTo {
        target: Geodetic,
        yaw_rad: Option<f64>,
    },
}

/// What happened during a navigator step, for the commander and telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavEvent {
    /// The takeoff altitude is reached (the commander switches to hold).
    TakeoffDone,
    /// A mission item is reached (MISSION_ITEM_REACHED).
    ItemReached(u16),
    /// The current mission item changed (MISSION_CURRENT).
    CurrentChanged(u16),
    /// The last mission item is done; the vehicle holds there.
    MissionDone,
    /// A mission RTL item asks for the return (the commander switches to AUTO.RTL).
    ReturnRequested,
    /// The final descent to land has begun.
    LandingStarted,
}
