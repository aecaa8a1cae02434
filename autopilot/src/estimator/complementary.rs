//! A Mahony complementary attitude filter with gyro bias (Mahony, Hamel & Pflimlin 2008,
//! "Nonlinear complementary filters on the special orthogonal group", explicit form):
//! accelerometer for tilt, magnetic heading for yaw only. The cross-check and fallback for
//! the EKF's attitude; same input, same alignment.

use airframe::frames::GRAVITY_MPS2;
use nalgebra::{UnitQuaternion, Vector3};

use super::align::{Aligner, mag_heading_error};
use super::state::rotate_yaw;
use crate::sensors::SensorInput;

/// The accelerometer corrects tilt only while its magnitude is within this fraction of g.
const ACC_TOLERANCE: f64 = 0.15;
/// Steps longer than this (µs) are clamped, as in the EKF.
const DT_MAX_US: u64 = 20_000;
/// Gyro bias estimate limit, rad/s (PX4's attitude_estimator_q clamps at 0.05 rad/s; a
/// little wider here so an injected test bias fits).
const BIAS_MAX_RADPS: f64 = 0.1;

/// Errors larger than this (rad) do not feed the bias integrator.
const BIAS_ERR_MAX_RAD: f64 = 0.05;

/// Gains (PX4 attitude_estimator_q's ATT_W_* meanings; faster defaults so a 30° error
/// closes within 5 s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComplementaryParams {
    /// ATT_W_ACC: tilt correction gain, rad/s per rad of error.
    pub w_acc: f64,
    /// ATT_W_MAG: heading correction gain, rad/s per rad of error.
    pub w_mag: f64,
    /// ATT_W_GYRO_BIAS: bias integrator gain, (rad/s)/s per rad of error.
    pub w_gyro_bias: f64,
    /// ATT_MAG_DECL: magnetic declination, degrees east.
    pub mag_decl_deg: f64,
    /// Alignment window, s.
    pub align_s: f64,
}

impl Default for ComplementaryParams {
    fn default() -> Self {
        Self {
            w_acc: 1.0,
            w_mag: 1.0,
            w_gyro_bias: 0.05,
            mag_decl_deg: 3.0,
            align_s: 0.3,
        }
    }
}

/// The complementary filter.
#[derive(Debug, Clone)]
pub struct ComplementaryFilter {
    params: ComplementaryParams,
    aligner: Aligner,
    att: Option<UnitQuaternion<f64>>,
    gyro_bias: Vector3<f64>,
    gyro: Option<Vector3<f64>>,
    last_us: Option<u64>,
    last_mag_us: Option<u64>,
}

impl ComplementaryFilter {
    /// A filter waiting to align.
    pub fn new(params: ComplementaryParams) -> Self {
        Self {
            params,
            aligner: Aligner::default(),
            att: None,
            gyro_bias: Vector3::zeros(),
            gyro: None,
            last_us: None,
            last_mag_us: None,
        }
    }

    /// Back to the state of [`ComplementaryFilter::new`].
    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// Body → NED attitude; None until aligned.
    pub fn attitude(&self) -> Option<UnitQuaternion<f64>> {
        self.att
    }

    /// Gyro bias estimate, body, rad/s.
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.gyro_bias
    }

    /// Replace the attitude (for a test's deliberate error, or an external reset).
    pub fn reset_attitude(&mut self, attitude: UnitQuaternion<f64>) {
        self.att = Some(attitude);
    }

    /// Advance by one HIL_SENSOR frame.
    pub fn update(&mut self, input: &SensorInput) {
        let now = input.imu.time_us;
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        self.gyro = input.imu.gyro_radps.filter(finite).or(self.gyro);
        let decl = self.params.mag_decl_deg.to_radians();
        let Some(mut att) = self.att else {
            self.att = self
                .aligner
                .update(input, self.params.align_s, decl)
                .map(|a| a.att);
            self.last_us = Some(now);
            self.last_mag_us = input.mag.map(|_| now);
            return;
        };
        let Some(dt_us) = self
            .last_us
            .and_then(|t| now.checked_sub(t))
            .filter(|&d| d > 0)
        else {
            return;
        };
        self.last_us = Some(now);
        let dt = dt_us.min(DT_MAX_US) as f64 * 1e-6;
        let pr = self.params;
        // Tilt: the measured body down axis against the estimated one (Mahony's v × v̂).
        let mut err = Vector3::zeros();
        if let Some(f) = input.imu.accel_mps2 {
            let norm = f.norm();
            if (norm / GRAVITY_MPS2 - 1.0).abs() < ACC_TOLERANCE {
                let down_meas = -f / norm;
                let down_est = att.inverse_transform_vector(&Vector3::z_axis());
                err = down_meas.cross(&down_est);
            }
        }
        if let Some(g) = self.gyro {
            let rate = g - self.gyro_bias + pr.w_acc * err;
            att *= UnitQuaternion::from_scaled_axis(rate * dt);
        }
        // The bias integrates only small errors: a large one is an attitude error, not a
        // bias, and integrating it would leave a long tail after it closes.
        if err.norm() < BIAS_ERR_MAX_RAD {
            self.gyro_bias -= pr.w_gyro_bias * err * dt;
        }
        // Heading: a turn about NED down over the time since the last sample, so tilt is
        // never touched by the magnetometer.
        if let Some(m) = input.mag {
            let since = self
                .last_mag_us
                .map_or(dt, |t| now.saturating_sub(t) as f64 * 1e-6);
            self.last_mag_us = Some(now);
            if let Some(e) = mag_heading_error(&att, &m.field_gauss, decl) {
                let k = (pr.w_mag * since).min(1.0);
                att = rotate_yaw(&att, k * e);
                if e.abs() < BIAS_ERR_MAX_RAD {
                    let down_body = att.inverse_transform_vector(&Vector3::z_axis());
                    self.gyro_bias -= pr.w_gyro_bias * e * since * down_body;
                }
            }
        }
        self.gyro_bias = self
            .gyro_bias
            .map(|b| b.clamp(-BIAS_MAX_RADPS, BIAS_MAX_RADPS));
        att.renormalize_fast();
        self.att = Some(att);
    }
}
