//! The attitude loop: quaternion P control on the reduced attitude, after PX4's
//! `AttitudeControl` (Brescianini, Hehn & D'Andrea 2013, "Nonlinear quadrocopter attitude
//! control").
//!
//! Tilt first: the thrust axis is turned onto the setpoint's by the shortest rotation,
//! whatever the yaw error. Yaw second: only the fraction MC_YAW_WEIGHT of the remaining
//! heading error is added to that target, and the yaw gain is divided by the weight so small
//! yaw errors still see MC_YAW_P. A rotor-limited vehicle (a quad after a motor loss) thereby
//! gives up heading before it gives up level.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::params::ControlParams;

/// 1 + cos θ below this means the thrust axes are within 0.5° of opposite (PX4's test,
/// |q_red.x or .y| > 1 − 1e-5, written on the dot product): no unique shortest tilt exists.
const OPPOSITE_AXES: f64 = 4e-5;

/// The attitude controller (stateless apart from its gains).
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeController {
    gain: Vector3<f64>,
    yaw_weight: f64,
    rate_max_radps: Vector3<f64>,
}

impl AttitudeController {
    /// A controller with `params`' gains and rate limits.
    pub fn new(params: &ControlParams) -> Self {
        let mut c = Self {
            gain: Vector3::zeros(),
            yaw_weight: 0.0,
            rate_max_radps: Vector3::zeros(),
        };
        c.set_params(params);
        c
    }

    /// Take new gains and limits.
    pub fn set_params(&mut self, params: &ControlParams) {
        let w = if params.mc_yaw_weight.is_finite() {
            params.mc_yaw_weight.clamp(0.0, 1.0)
        } else {
            0.0
        };
        // The weighted target is w of the heading error away, so dividing by w keeps the
        // small-error yaw gain at MC_YAW_P (PX4 does the same).
        let yaw_gain = if w > 1e-4 {
            params.mc_yaw_p / w
        } else {
            params.mc_yaw_p
        };
        self.gain = Vector3::new(params.mc_roll_p, params.mc_pitch_p, yaw_gain);
        self.yaw_weight = w;
        self.rate_max_radps = params.rate_max_radps();
    }

    /// Body-rate setpoint (rad/s, FRD) that turns attitude `q` toward `q_sp` (both body→NED),
    /// plus `yaw_rate_ff_radps` about NED down (ignored if not finite), within the rate limits.
    pub fn update(
        &self,
        q: &UnitQuaternion<f64>,
        q_sp: &UnitQuaternion<f64>,
        yaw_rate_ff_radps: f64,
    ) -> Vector3<f64> {
        let target = self.reduced_target(q, q_sp);
        let qe = canonical(*(q.inverse() * target).quaternion());
        // 2·sin(α/2)·axis: the error rotation, in body axes.
        let mut rate = (qe.imag() * 2.0).component_mul(&self.gain);
        if yaw_rate_ff_radps.is_finite() {
            rate += q.inverse_transform_vector(&Vector3::z()) * yaw_rate_ff_radps;
        }
        Vector3::from_fn(|i, _| {
            let r = rate[i];
            if r.is_finite() {
                r.clamp(-self.rate_max_radps[i], self.rate_max_radps[i])
            } else {
                0.0
            }
        })
    }

    /// The setpoint with full tilt and only the yaw-weighted part of the heading change.
    fn reduced_target(
        &self,
        q: &UnitQuaternion<f64>,
        q_sp: &UnitQuaternion<f64>,
    ) -> UnitQuaternion<f64> {
        let e_z = q * Vector3::z();
        let e_z_sp = q_sp * Vector3::z();
        let dot = e_z.dot(&e_z_sp);
        if 1.0 + dot < OPPOSITE_AXES {
            // Any tilt axis is as short as any other; the full setpoint then tilts and yaws
            // in one rotation, which is as good as any choice (PX4).
            return *q_sp;
        }
        // Shortest rotation taking e_z onto e_z_sp (world frame), applied to q: the setpoint's
        // thrust axis with the present heading.
        let cross = e_z.cross(&e_z_sp);
        let tilt =
            UnitQuaternion::new_normalize(Quaternion::new(1.0 + dot, cross.x, cross.y, cross.z));
        let reduced = tilt * q;
        // What is left is a pure rotation about the shared thrust axis, by φ with φ/2 =
        // atan2(k, w) ∈ [−π/2, π/2] once canonical (PX4 writes it as acos/asin): take w·φ.
        let heading = canonical(*(reduced.inverse() * q_sp).quaternion());
        let (sin, cos) = (self.yaw_weight * heading.k.atan2(heading.w)).sin_cos();
        let partial = Quaternion::new(cos, 0.0, 0.0, sin);
        reduced * UnitQuaternion::new_unchecked(partial)
    }

    /// Nothing to reset: kept so every loop has the same shape.
    pub fn reset(&mut self) {}
}

/// The representative with w ≥ 0: the rotation by at most 180°, i.e. the shortest way round.
fn canonical(q: Quaternion<f64>) -> Quaternion<f64> {
    if q.w < 0.0 { -q } else { q }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn euler(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(
            roll_deg.to_radians(),
            pitch_deg.to_radians(),
            yaw_deg.to_radians(),
        )
    }

    fn with(f: impl FnOnce(&mut ControlParams)) -> AttitudeController {
        let mut p = ControlParams::default();
        f(&mut p);
        AttitudeController::new(&p)
    }

    #[test]
    fn at_the_setpoint_the_rate_is_the_feed_forward() {
        let c = with(|_| {});
        let q = euler(10.0, -5.0, 70.0);
        assert!(c.update(&q, &q, f64::NAN).norm() < 1e-12);
        let level = euler(0.0, 0.0, 30.0);
        let r = c.update(&level, &level, 0.5);
        assert!((r - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        // Rolled 30° right, a turn about NED down needs body yaw and (negative) pitch rate.
        let rolled = euler(30.0, 0.0, 0.0);
        let r = c.update(&rolled, &rolled, 1.0);
        let expect = Vector3::new(0.0, (30f64).to_radians().sin(), (30f64).to_radians().cos());
        assert!((r - expect).norm() < 1e-12, "{r}");
    }

    #[test]
    fn small_errors_see_the_plain_p_gains() {
        let p = ControlParams::default();
        let c = with(|_| {});
        let r = c.update(&euler(0.0, 0.0, 0.0), &euler(2.0, -1.0, 0.0), f64::NAN);
        assert!((r.x - p.mc_roll_p * 2f64.to_radians()).abs() < 2e-3, "{r}");
        assert!((r.y + p.mc_pitch_p * 1f64.to_radians()).abs() < 2e-3, "{r}");
        let r = c.update(&euler(0.0, 0.0, 0.0), &euler(0.0, 0.0, 1.0), f64::NAN);
        assert!((r.z - p.mc_yaw_p * 1f64.to_radians()).abs() < 1e-4, "{r}");
    }

    #[test]
    fn yaw_weight_zero_is_pure_tilt_and_one_is_full_attitude() {
        let q = euler(5.0, 0.0, 0.0);
        let q_sp = euler(-15.0, 10.0, 90.0);
        let tilt_only = with(|p| p.mc_yaw_weight = 0.0).update(&q, &q_sp, f64::NAN);
        assert!(
            tilt_only.z.abs() < 1e-12,
            "no yaw while weight is 0: {tilt_only}"
        );
        // Its x/y part is the shortest tilt: about e_z × e_z_sp, seen in body axes.
        let axis = q.inverse_transform_vector(&(q * Vector3::z()).cross(&(q_sp * Vector3::z())));
        assert!(tilt_only.normalize().dot(&axis.normalize()) > 1.0 - 1e-9);

        let full = with(|p| {
            p.mc_yaw_weight = 1.0;
            p.mc_yaw_p = p.mc_roll_p;
            p.mc_rollrate_max = 1e6;
            p.mc_pitchrate_max = 1e6;
            p.mc_yawrate_max = 1e6;
        })
        .update(&q, &q_sp, f64::NAN);
        let qe = canonical(*(q.inverse() * q_sp).quaternion());
        let expect = qe.imag() * 2.0 * ControlParams::default().mc_roll_p;
        assert!((full - expect).norm() < 1e-9, "{full} vs {expect}");
    }

    #[test]
    fn reduced_attitude_weights_a_large_heading_error() {
        let p = ControlParams::default();
        let c = with(|p| p.mc_yawrate_max = 1e6);
        let r = c.update(&euler(0.0, 0.0, 0.0), &euler(0.0, 0.0, 120.0), f64::NAN);
        // (MC_YAW_P / w)·2·sin(w·60°): less than full-attitude P would ask (2.8 · 2 sin 60°).
        let w = p.mc_yaw_weight;
        let expect = p.mc_yaw_p / w * 2.0 * (w * PI / 3.0).sin();
        assert!((r.z - expect).abs() < 1e-9, "{} vs {expect}", r.z);
    }

    #[test]
    fn tilt_is_corrected_first_whatever_the_heading_error() {
        // The same setpoint thrust axis (20° of roll in NED) with a heading error of 0 or
        // 150°: with MC_YAW_WEIGHT 0.4 the tilt part of the command is turned away from the
        // pure tilt correction far less than full-attitude control (weight 1) turns it.
        let q = euler(0.0, 0.0, 0.0);
        let tilt_dir = |c: &AttitudeController, yaw_deg: f64| {
            let q_sp = euler(20.0, 0.0, 0.0) * euler(0.0, 0.0, yaw_deg);
            let r = c.update(&q, &q_sp, f64::NAN);
            r.y.atan2(r.x)
        };
        let weighted = with(|_| {});
        let full = with(|p| p.mc_yaw_weight = 1.0);
        let reference = tilt_dir(&weighted, 0.0);
        let turn_weighted = (tilt_dir(&weighted, 150.0) - reference).abs();
        let turn_full = (tilt_dir(&full, 150.0) - reference).abs();
        assert!(
            turn_weighted < 0.5 * turn_full,
            "{turn_weighted} vs {turn_full}"
        );
    }

    #[test]
    fn heading_errors_take_the_shortest_way_round() {
        let c = with(|_| {});
        let q = euler(0.0, 0.0, 170.0);
        // 170° → −170° is 20° to the right, not 340° to the left.
        assert!(c.update(&q, &euler(0.0, 0.0, -170.0), f64::NAN).z > 0.0);
        assert!(c.update(&euler(0.0, 0.0, -170.0), &q, f64::NAN).z < 0.0);
        // Exactly opposite heading and exactly opposite thrust axis: defined, finite, moving.
        let r = c.update(&euler(0.0, 0.0, 0.0), &euler(0.0, 0.0, 180.0), f64::NAN);
        assert!(r.iter().all(|v| v.is_finite()) && r.z.abs() > 1.0, "{r}");
        let r = c.update(&euler(0.0, 0.0, 0.0), &euler(180.0, 0.0, 0.0), f64::NAN);
        assert!(r.iter().all(|v| v.is_finite()) && r.norm() > 1.0, "{r}");
    }

    #[test]
    fn rate_setpoints_are_limited() {
        let p = ControlParams::default();
        let c = with(|_| {});
        let r = c.update(&euler(0.0, 0.0, 0.0), &euler(90.0, 0.0, 0.0), 100.0);
        let max = p.rate_max_radps();
        assert!(
            (r.x - max.x).abs() < 1e-12,
            "a 90° roll error saturates: {r}"
        );
        assert!(
            (r.z - max.z).abs() < 1e-12,
            "so does a huge yaw feed-forward: {r}"
        );
        let r = c.update(&euler(0.0, 0.0, 0.0), &euler(0.0, -90.0, 0.0), -100.0);
        assert!(
            (r.y + max.y).abs() < 1e-12 && (r.z + max.z).abs() < 1e-12,
            "{r}"
        );
    }

    #[test]
    fn nan_attitude_gives_zero_rates() {
        let c = with(|_| {});
        let bad = UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
        let r = c.update(&bad, &euler(0.0, 0.0, 0.0), 1.0);
        assert_eq!(r, Vector3::zeros());
    }
}
