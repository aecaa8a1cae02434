//! The navigator: flies the AUTO modes (takeoff, hold, mission, return, land, go-to) as
//! smooth trajectories for the position controller. Pure: the commander passes the
//! vehicle's state and simulated time in; mission positions become local NED through the
//! estimator's origin.
//!
//! Every activity plans straight legs in one [`trajectory::Trajectory`] (jerk-limited,
//! corners rounded within a corridor) and the setpoint carries its position, velocity and
//! acceleration, so the position controller tracks it closely. An activity starts from the
//! last setpoint when the navigator was flying (continuous), else from the vehicle's
//! estimated position and velocity, braking first.

mod corridor;
mod feasibility;
mod frame;
mod land;
mod mission;
mod navigate;
mod params;
mod profile;
mod progress;
mod rtl;
mod smooth;
mod trajectory;

#[doc(hidden)]
pub use corridor::distance_to_polyline;
pub use feasibility::{FenceContext, Infeasible, InfeasibleWhy, check_mission};
pub use navigate::Navigator;
pub use params::NavigatorParams;
pub use rtl::{ReturnTo, return_destination};

use airframe::frames::Geodetic;
use nalgebra::Vector3;

use crate::status::Home;
use frame::Frame;
use trajectory::{Speeds, Trajectory};

/// Legs shorter than this horizontally keep the heading instead of facing along, m.
const FACE_ALONG_M: f64 = 1.0;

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
    /// Home, if set: where RTL returns and relative altitudes count from.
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
    /// Climb to RTL_RETURN_ALT if lower, fly home or to a rally point (RTL_TYPE), descend,
    /// land.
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

/// What an activity does this step besides the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Guide {
    /// Vertical velocity control (down +, m/s) and its acceleration, instead of the
    /// trajectory's vertical position: the landing descent.
    pub descent: Option<(f64, f64)>,
    /// Heading to turn to (None: the trajectory's, else the one held).
    pub yaw: Option<f64>,
}

/// What an activity sees and may change in one step.
pub(crate) struct Ctx<'a> {
    pub p: &'a NavigatorParams,
    pub traj: &'a mut Trajectory,
    pub input: &'a NavInput,
    pub frame: Frame,
    /// Simulated time, s, and the time since the last step.
    pub t: f64,
    pub dt: f64,
    /// The cruise speed set by DO_CHANGE_SPEED (None: MPC_XY_CRUISE).
    pub cruise: &'a mut Option<f64>,
    pub events: &'a mut Vec<NavEvent>,
}

impl Ctx<'_> {
    /// Leg speeds at cruise speed `cruise` (None: MPC_XY_CRUISE), within MPC_XY_VEL_MAX.
    pub fn speeds(&self, cruise: Option<f64>) -> Speeds {
        let xy = cruise
            .filter(|s| s.is_finite() && *s > 0.0)
            .unwrap_or(self.p.mpc_xy_cruise);
        Speeds {
            xy: xy.min(self.p.mpc_xy_vel_max),
            up: self.p.mpc_z_v_auto_up,
            down: self.p.mpc_z_v_auto_dn,
        }
    }

    /// Speeds of a takeoff climb (MPC_TKO_SPEED).
    pub fn takeoff_speeds(&self) -> Speeds {
        Speeds {
            up: self.p.mpc_tko_speed,
            ..self.speeds(None)
        }
    }

    /// The heading to fly a leg with: the item's, else along the leg (MIS_YAWMODE 1) when
    /// it is long enough to have a direction, else none (keep the heading).
    pub fn leg_yaw(
        &self,
        item_yaw: Option<f64>,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
    ) -> Option<f64> {
        let d = to - from;
        item_yaw.or_else(|| {
            (self.p.mis_yawmode == 1 && d.xy().norm() > FACE_ALONG_M).then(|| d.y.atan2(d.x))
        })
    }
}

#[cfg(test)]
mod tests;
