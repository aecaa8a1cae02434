//! The setpoints that pass between the loops, PX4's `trajectory_setpoint` and
//! `vehicle_attitude_setpoint` in our own types.

use nalgebra::{UnitQuaternion, Vector3};

/// What the position controller is asked to follow; NaN marks a component unused, as in
/// PX4 (position NaN → velocity control on that axis, position and velocity NaN →
/// acceleration only; yaw NaN → keep the present heading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySetpoint {
    /// Position, NED m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity (feed-forward when a position is given), NED m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Acceleration feed-forward, NED m/s².
    pub acc_ned_mps2: Vector3<f64>,
    /// Heading, rad from north, clockwise seen from above.
    pub yaw_rad: f64,
    /// Heading rate feed-forward, rad/s about NED down.
    pub yaw_rate_radps: f64,
}

impl Default for TrajectorySetpoint {
    /// Everything unused.
    fn default() -> Self {
        let nan = Vector3::repeat(f64::NAN);
        Self {
            pos_ned_m: nan,
            vel_ned_mps: nan,
            acc_ned_mps2: nan,
            yaw_rad: f64::NAN,
            yaw_rate_radps: f64::NAN,
        }
    }
}

impl TrajectorySetpoint {
    /// Hold `pos_ned_m` facing `yaw_rad`.
    pub fn position(pos_ned_m: Vector3<f64>, yaw_rad: f64) -> Self {
        Self {
            pos_ned_m,
            yaw_rad,
            ..Self::default()
        }
    }
}

/// What the attitude and rate loops are asked to follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSetpoint {
    /// Attitude, body→NED.
    pub q_sp: UnitQuaternion<f64>,
    /// Collective thrust, fraction of the maximum total thrust.
    pub thrust_norm: f64,
    /// Heading rate feed-forward, rad/s about NED down (0 when unused).
    pub yaw_rate_ff_radps: f64,
}
