//! Attitude from gravity and the magnetic field: the initial alignment both filters start
//! from, the magnetic heading both fuse, and the Earth field the EKF checks its attitude
//! against.

use airframe::frames::{Euler, GRAVITY_MPS2};
use nalgebra::{UnitQuaternion, Vector3};

use super::state::wrap_pi;
use crate::sensors::SensorInput;

/// A window is accepted only if the mean specific force is within this fraction of g: the
/// vehicle was not accelerating, so the mean is gravity.
const STILL_TOLERANCE: f64 = 0.1;
/// Without a magnetometer sample, alignment waits this many windows, then levels with an
/// arbitrary heading (flagged: `heading_from_mag` false).
const MAG_WAIT_WINDOWS: u64 = 5;
/// A horizontal field weaker than this (gauss) gives no heading (near a magnetic pole or
/// a failed sensor).
const MIN_HORIZONTAL_GAUSS: f64 = 0.02;

/// The result of an alignment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// Body → NED.
    pub att: UnitQuaternion<f64>,
    /// Whether the heading came from the magnetometer (false: heading 0, unknown).
    pub heading_from_mag: bool,
    /// The Earth field in NED learned from the window (see [`earth_field`]), gauss.
    pub field_ned: Option<Vector3<f64>>,
}

/// Averages accelerometer and magnetometer over a window, then levels and heads.
#[derive(Debug, Clone, Default)]
pub struct Aligner {
    start_us: Option<u64>,
    accel_sum: Vector3<f64>,
    accel_n: u32,
    mag_sum: Vector3<f64>,
    mag_n: u32,
}

impl Aligner {
    /// Add one frame; returns the alignment once a still window of `window_s` is complete.
    pub fn update(
        &mut self,
        input: &SensorInput,
        window_s: f64,
        decl_rad: f64,
    ) -> Option<Alignment> {
        let now = input.imu.time_us;
        let start = *self.start_us.get_or_insert(now);
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if let Some(a) = input.imu.accel_mps2.filter(finite) {
            self.accel_sum += a;
            self.accel_n += 1;
        }
        if let Some(m) = input.mag.filter(|m| finite(&m.field_gauss)) {
            self.mag_sum += m.field_gauss;
            self.mag_n += 1;
        }
        let window_us = (window_s * 1e6) as u64;
        let elapsed = now.saturating_sub(start);
        if elapsed < window_us || self.accel_n == 0 {
            return None;
        }
        let f = self.accel_sum / f64::from(self.accel_n);
        if (f.norm() / GRAVITY_MPS2 - 1.0).abs() > STILL_TOLERANCE {
            *self = Self::default();
            return None;
        }
        let tilt = tilt_from_accel(&f);
        let mag = (self.mag_n > 0).then(|| self.mag_sum / f64::from(self.mag_n));
        let heading = mag.and_then(|m| mag_heading_error(&tilt, &m, decl_rad));
        match heading {
            Some(h) => Some(Alignment {
                att: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), h) * tilt,
                heading_from_mag: true,
                field_ned: mag.and_then(|m| earth_field(&tilt, &m, decl_rad)),
            }),
            None if elapsed >= MAG_WAIT_WINDOWS * window_us => Some(Alignment {
                att: tilt,
                heading_from_mag: false,
                field_ned: None,
            }),
            None => None,
        }
    }
}

/// The level attitude (yaw 0) under which a still accelerometer reads `f`: specific force is
/// −g along NED down, so the body's down axis is −f/|f| (ZYX roll and pitch from it).
pub fn tilt_from_accel(f: &Vector3<f64>) -> UnitQuaternion<f64> {
    Euler {
        roll_rad: (-f.y).atan2(-f.z),
        pitch_rad: f.x.atan2((f.y * f.y + f.z * f.z).sqrt()),
        yaw_rad: 0.0,
    }
    .to_quaternion()
}

/// The rotation about NED down that would turn `att` onto the magnetic heading: the field
/// measured in the body, rotated to NED with `att`, should point `decl_rad` east of north.
/// Uses only the horizontal part, so an error in the field's inclination cannot enter.
/// None if the horizontal field is too weak to give a direction.
pub fn mag_heading_error(
    att: &UnitQuaternion<f64>,
    field_body: &Vector3<f64>,
    decl_rad: f64,
) -> Option<f64> {
    let m = att.transform_vector(field_body);
    if m.x.hypot(m.y) < MIN_HORIZONTAL_GAUSS {
        return None;
    }
    Some(wrap_pi(decl_rad - m.y.atan2(m.x)))
}

/// The Earth field in NED from a body-frame sample under `att`, gauss: its strength and
/// inclination as measured, its direction `decl_rad` east of north by definition. Only the
/// tilt of `att` enters (a heading error cannot), so a level-and-still alignment learns
/// what the filter is not told (EKF2 looks inclination and strength up in the WMM tables;
/// here the first samples are the table). None if the horizontal field is too weak.
pub fn earth_field(
    att: &UnitQuaternion<f64>,
    field_body: &Vector3<f64>,
    decl_rad: f64,
) -> Option<Vector3<f64>> {
    let m = att.transform_vector(field_body);
    let h = m.x.hypot(m.y);
    (h >= MIN_HORIZONTAL_GAUSS).then(|| Vector3::new(h * decl_rad.cos(), h * decl_rad.sin(), m.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_and_heads_from_a_tilted_still_vehicle() {
        let truth = Euler {
            roll_rad: 0.3,
            pitch_rad: -0.2,
            yaw_rad: 2.0,
        }
        .to_quaternion();
        let decl = 3f64.to_radians();
        let (si, ci) = 63.3f64.to_radians().sin_cos();
        let field_ned = 0.48 * Vector3::new(ci * decl.cos(), ci * decl.sin(), si);
        let f = truth.inverse_transform_vector(&Vector3::new(0.0, 0.0, -GRAVITY_MPS2));
        let m = truth.inverse_transform_vector(&field_ned);
        let tilt = tilt_from_accel(&f);
        let h = mag_heading_error(&tilt, &m, decl).unwrap();
        let att = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), h) * tilt;
        assert!(att.angle_to(&truth) < 1e-12, "{}", att.angle_to(&truth));
        // The field is learned whatever the heading the tilt came with.
        let learned = earth_field(&tilt, &m, decl).unwrap();
        assert!((learned - field_ned).norm() < 1e-12, "{learned:?}");
    }
}
