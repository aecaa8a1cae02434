//! Geometry between the velocity loop and the attitude loop (PX4's `ControlMath`): the
//! acceleration setpoint becomes a tilt-limited thrust vector, and the thrust vector plus a
//! heading becomes an attitude setpoint.

use airframe::frames::GRAVITY_MPS2;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector2, Vector3};

/// Thrust vector (NED, normalized: |t| is the collective) that produces `acc_ned_mps2`,
/// assuming `hover` collective holds 1 g: t_z = −hover·(g − a_z)/g, projected on the
/// tilt-limited body axis and never below `thr_min` collective. The tilt comes from the
/// horizontal acceleration against 1 g alone (PX4's default MPC_ACC_DECOUPLE), so a climb
/// or a descent command never changes the horizontal response and the axis never flips.
pub fn thrust_from_acceleration(
    acc_ned_mps2: &Vector3<f64>,
    hover: f64,
    tilt_max_rad: f64,
    thr_min: f64,
) -> Vector3<f64> {
    // Body z points along −thrust: down when hovering.
    let mut body_z = Vector3::new(-acc_ned_mps2.x, -acc_ned_mps2.y, GRAVITY_MPS2)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::z);
    limit_tilt(&mut body_z, tilt_max_rad);
    let thrust_ned_z = acc_ned_mps2.z * (hover / GRAVITY_MPS2) - hover;
    // Tilted, only the vertical share of the collective carries the weight. (A tilt limit
    // at or past 90° would divide by zero; the floor keeps it finite.)
    let cos_tilt = body_z.z.max(0.01);
    let collective = (thrust_ned_z / cos_tilt).min(-thr_min);
    body_z * collective
}

/// Tilt `body_z` toward NED down until it is at most `max_rad` from it, keeping its azimuth.
pub fn limit_tilt(body_z: &mut Vector3<f64>, max_rad: f64) {
    let down = Vector3::z();
    let cos = body_z.dot(&down).clamp(-1.0, 1.0);
    let angle = cos.acos().min(max_rad.max(0.0));
    let horizontal = (*body_z - down * cos)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    *body_z = down * angle.cos() + horizontal * angle.sin();
}

/// The attitude whose body z is along `body_z` and whose nose points to `yaw_rad` as far as
/// the tilt allows (x_B = y_C × z_B, y_C the horizontal axis 90° right of the heading).
pub fn attitude_from_body_z(body_z: &Vector3<f64>, yaw_rad: f64) -> UnitQuaternion<f64> {
    let z = body_z.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    let y_c = Vector3::new(-yaw_rad.sin(), yaw_rad.cos(), 0.0);
    let mut x = y_c.cross(&z);
    // Upside down, keep the nose toward the heading rather than behind.
    if z.z < 0.0 {
        x = -x;
    }
    let x = x.try_normalize(1e-9).unwrap_or_else(|| {
        // Thrust in the horizontal plane: the heading is undefined, any x ⟂ z will do.
        let any = if z.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        (any - z * z.dot(&any)).normalize()
    });
    let y = z.cross(&x);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    UnitQuaternion::from_rotation_matrix(&r)
}

/// `v0 + s·v1` with the largest s ∈ [0, 1] that keeps its norm ≤ `max`; `v0` has priority
/// and is itself cut to `max` if it is longer.
pub fn constrain_xy(v0: &Vector2<f64>, v1: &Vector2<f64>, max: f64) -> Vector2<f64> {
    let sum = v0 + v1;
    if sum.norm() <= max {
        return sum;
    }
    let n0 = v0.norm();
    if n0 >= max {
        return if n0 > 0.0 {
            v0 * (max / n0)
        } else {
            Vector2::zeros()
        };
    }
    // |v0 + s·v1|² = max²: the positive root (c < 0, so the discriminant is positive).
    let a = v1.norm_squared();
    let b = 2.0 * v0.dot(v1);
    let c = n0 * n0 - max * max;
    let s = ((-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)).clamp(0.0, 1.0);
    v0 + v1 * s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_acceleration_gives_level_hover_thrust() {
        let t = thrust_from_acceleration(&Vector3::zeros(), 0.22, 0.8, 0.1);
        assert!((t - Vector3::new(0.0, 0.0, -0.22)).norm() < 1e-12);
        // Free fall asked: the collective stays at its minimum.
        let t = thrust_from_acceleration(&Vector3::new(0.0, 0.0, 20.0), 0.22, 0.8, 0.1);
        assert!((t - Vector3::new(0.0, 0.0, -0.1)).norm() < 1e-12, "{t}");
    }

    #[test]
    fn tilt_is_limited_and_vertical_thrust_still_holds_weight() {
        let max = 30f64.to_radians();
        // 2 g north asks for 63° of tilt; 30° is what it gets, pointing north.
        let t =
            thrust_from_acceleration(&Vector3::new(2.0 * GRAVITY_MPS2, 0.0, 0.0), 0.2, max, 0.1);
        let tilt = (-t.z / t.norm()).acos();
        assert!((tilt - max).abs() < 1e-12, "{}", tilt.to_degrees());
        assert!(t.x > 0.0 && t.y.abs() < 1e-12);
        assert!((t.z + 0.2).abs() < 1e-12, "vertical share = hover: {t}");
    }

    #[test]
    fn attitude_from_body_z_points_z_and_nose() {
        let q = attitude_from_body_z(&Vector3::z(), 1.0);
        let (r, p, y) = q.euler_angles();
        assert!(r.abs() < 1e-12 && p.abs() < 1e-12 && (y - 1.0).abs() < 1e-12);
        let bz = Vector3::new(-0.3, 0.2, 1.0).normalize();
        let q = attitude_from_body_z(&bz, -2.0);
        assert!((q * Vector3::z() - bz).norm() < 1e-12);
        let nose = q * Vector3::x();
        assert!((nose.y.atan2(nose.x) + 2.0).abs() < 1e-12);
        // Horizontal thrust: still a valid rotation.
        let q = attitude_from_body_z(&Vector3::x(), 0.0);
        assert!((q * Vector3::z() - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn constrain_xy_keeps_the_priority_vector() {
        let v0 = Vector2::new(3.0, 0.0);
        let v1 = Vector2::new(0.0, 10.0);
        let v = constrain_xy(&v0, &v1, 5.0);
        assert!((v - Vector2::new(3.0, 4.0)).norm() < 1e-12, "{v}");
        let v = constrain_xy(&Vector2::new(0.0, 8.0), &v1, 5.0);
        assert!((v - Vector2::new(0.0, 5.0)).norm() < 1e-12);
        assert_eq!(
            constrain_xy(&v0, &Vector2::new(1.0, 0.0), 5.0),
            Vector2::new(4.0, 0.0)
        );
    }
}
