//! What the estimator tells the rest of the autopilot.

use airframe::frames::Geodetic;
use nalgebra::{UnitQuaternion, Vector2, Vector3};

/// Which parts of the estimate may be used (each from the filter's own uncertainty and
/// aiding, so a controller or the commander can trust it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EstimatorFlags {
    /// Aligned, tilt and heading uncertainties within their bounds.
    pub attitude_valid: bool,
    /// Aligned, tilt uncertainty within its bound (the heading may be unknown yet).
    pub tilt_valid: bool,
    /// Horizontal velocity uncertainty within its bound.
    pub velocity_valid: bool,
    /// A local origin exists and the horizontal position uncertainty is within its bound.
    pub horiz_pos_valid: bool,
    /// Height uncertainty within its bound.
    pub alt_valid: bool,
}

/// Each part's 1 σ over the bound it is judged valid against (the EKF's live
/// COM_VEL_FS_EVH, COM_POS_FS_EPH, COM_POS_FS_EPV, EKF2_YAW_VALID): below 1 is valid, as
/// for PX4's ESTIMATOR_STATUS ratios.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TestRatios {
    /// Horizontal velocity (its accuracy √(σ_N² + σ_E²)).
    pub vel: f64,
    /// Horizontal position (its accuracy √(σ_N² + σ_E²)).
    pub pos_horiz: f64,
    /// Height.
    pub pos_vert: f64,
    /// Heading.
    pub heading: f64,
}

/// Measurements rejected by the innovation gates since start, per sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RejectCounts {
    /// GPS horizontal position fixes.
    pub gps_pos: u32,
    /// GPS heights.
    pub gps_hgt: u32,
    /// GPS velocities.
    pub gps_vel: u32,
    /// Barometer samples.
    pub baro: u32,
    /// Magnetometer headings.
    pub mag: u32,
}

/// Steps the estimate took by itself (resets to a sensor), counted and summed since start,
/// so that whatever holds a position in the estimate's frame moves it with them and the
/// vehicle stays where it is (PX4's reset counters and deltas). A consumer keeps the sums
/// it last saw; the difference is what to move by, however many resets came between.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Resets {
    /// Position resets, and the sum of their steps, NED m.
    pub pos_count: u32,
    pub pos_sum_ned_m: Vector3<f64>,
    /// Velocity resets, and the sum of their steps, NED m/s.
    pub vel_count: u32,
    pub vel_sum_ned_mps: Vector3<f64>,
    /// Of the position resets, those to a GPS whose fixes had been rejected for
    /// EKF2_RESET_TOUT (a persistent offset the filter gave in to).
    pub pos_to_rejected_gps: u32,
    /// Heading resets, and the sum of their steps, rad.
    pub yaw_count: u32,
    pub yaw_sum_rad: f64,
}

/// The estimator's output at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Time of the IMU sample this estimate is for, µs.
    pub time_us: u64,
    /// Body → NED.
    pub attitude: UnitQuaternion<f64>,
    /// Bias-corrected gyro rate, body FRD, rad/s.
    pub rate_body_radps: Vector3<f64>,
    /// NED velocity, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// NED position from `origin`, m (from the alignment point before there is one).
    pub pos_ned_m: Vector3<f64>,
    /// The local origin: the first good 3-D GPS fix.
    pub origin: Option<Geodetic>,
    /// Gyro bias, body, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// Accelerometer bias, body, m/s².
    pub accel_bias: Vector3<f64>,
    /// Baro offset: pressure altitude − estimated altitude, m.
    pub baro_offset_m: f64,
    /// Horizontal wind, NED north and east, m/s (toward; learnt by drag fusion).
    pub wind_ne_mps: Vector2<f64>,
    /// Validity of each part.
    pub flags: EstimatorFlags,
    /// How close each part is to its validity bound.
    pub ratios: TestRatios,
    /// Attitude error 1 σ about NED north, east, down, rad.
    pub att_sigma_rad: Vector3<f64>,
    /// Velocity 1 σ per NED axis, m/s.
    pub vel_sigma_mps: Vector3<f64>,
    /// Position 1 σ per NED axis, m.
    pub pos_sigma_m: Vector3<f64>,
    /// Rejected measurements per sensor.
    pub rejected: RejectCounts,
    /// Attitude faults (a gross error the gyro never saw) detected since start.
    pub attitude_faults: u32,
    /// Whether an attitude fault is being recovered from now.
    pub attitude_fault: bool,
    /// The estimate's own steps so far.
    pub resets: Resets,
    /// The GPS repeats one fix while the vehicle moves: its fixes are not used.
    pub gps_stuck: bool,
    /// The barometer is rejected or silent: the height is held on GPS.
    pub baro_failed: bool,
    /// The heading is known (from the magnetometer at alignment, or since found from GPS
    /// velocity in flight).
    pub heading_aligned: bool,
    /// GPS position or velocity fused within EKF2_NOAID_TOUT.
    pub gps_aided: bool,
}

impl Estimate {
    /// The estimated position on the globe, once there is an origin.
    pub fn global_position(&self) -> Option<Geodetic> {
        self.origin.map(|o| o.offset_ned(&self.pos_ned_m))
    }
}

impl Default for Estimate {
    /// Before alignment: level, at rest at the origin, nothing valid.
    fn default() -> Self {
        Estimate {
            time_us: 0,
            attitude: UnitQuaternion::identity(),
            rate_body_radps: Vector3::zeros(),
            vel_ned_mps: Vector3::zeros(),
            pos_ned_m: Vector3::zeros(),
            origin: None,
            gyro_bias: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
            baro_offset_m: 0.0,
            wind_ne_mps: Vector2::zeros(),
            flags: EstimatorFlags::default(),
            ratios: TestRatios::default(),
            att_sigma_rad: Vector3::zeros(),
            vel_sigma_mps: Vector3::zeros(),
            pos_sigma_m: Vector3::zeros(),
            rejected: RejectCounts::default(),
            attitude_faults: 0,
            attitude_fault: false,
            resets: Resets::default(),
            gps_stuck: false,
            baro_failed: false,
            heading_aligned: false,
            gps_aided: false,
        }
    }
}
