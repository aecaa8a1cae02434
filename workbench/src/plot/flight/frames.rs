//! PX4's logged attitudes and geodetic points in the plots' terms, through the project's one
//! definition of each frame (`airframe::frames`): ZYX Euler angles in degrees from a
//! body→NED quaternion `[w, x, y, z]`, and the local NED offset of a geodetic point from the
//! local frame's origin on the tangent plane (flat earth, exact to millimetres over a few
//! kilometres).

use airframe::frames::{Euler, Geodetic};
use nalgebra::{Quaternion, UnitQuaternion};

/// Roll, pitch and yaw in degrees (ZYX, yaw in (−180, 180]) of the body→NED quaternion
/// `q = [w, x, y, z]` as PX4 logs it; a quaternion that is not unit length is normalised.
pub fn euler_deg(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let e = Euler::from_quaternion(&UnitQuaternion::from_quaternion(Quaternion::new(
        w, x, y, z,
    )));
    [
        e.roll_rad.to_degrees(),
        e.pitch_rad.to_degrees(),
        e.yaw_rad.to_degrees(),
    ]
}

/// A geodetic point (deg, deg, m AMSL) in the local NED frame whose origin is `origin`
/// (PX4's `ref_lat`, `ref_lon`, `ref_alt`), m.
pub fn local_ned(origin: [f64; 3], point: [f64; 3]) -> [f64; 3] {
    let geodetic = |[lat_deg, lon_deg, alt_amsl_m]: [f64; 3]| Geodetic {
        lat_deg,
        lon_deg,
        alt_amsl_m,
    };
    let ned = geodetic(origin).ned_to(&geodetic(point));
    [ned.x, ned.y, ned.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol)
    }

    #[test]
    fn a_quarter_turn_about_down_is_yaw_90() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(close(euler_deg([h, 0.0, 0.0, h]), [0.0, 0.0, 90.0], 1e-9));
        assert!(close(euler_deg([1.0, 0.0, 0.0, 0.0]), [0.0; 3], 1e-12));
    }

    #[test]
    fn roll_and_pitch_keep_their_signs() {
        // 30° right wing down: rotation about +x (forward).
        let (s, c) = 15f64.to_radians().sin_cos();
        assert!(close(euler_deg([c, s, 0.0, 0.0]), [30.0, 0.0, 0.0], 1e-9));
        // 20° nose up: rotation about +y (right), scaled by 2 to check the normalisation.
        let (s, c) = 10f64.to_radians().sin_cos();
        assert!(close(
            euler_deg([2.0 * c, 0.0, 2.0 * s, 0.0]),
            [0.0, 20.0, 0.0],
            1e-9
        ));
    }

    #[test]
    fn euler_angles_compose_zyx() {
        // q = qz(ψ)·qy(θ)·qx(φ) must read back as (φ, θ, ψ).
        let (phi, theta, psi) = (10f64.to_radians(), -25f64.to_radians(), 140f64.to_radians());
        let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
        let got = euler_deg([q.w, q.i, q.j, q.k]);
        assert!(close(got, [10.0, -25.0, 140.0], 1e-9), "{got:?}");
    }

    #[test]
    fn a_point_north_east_and_above_the_origin() {
        let origin = [47.397742, 8.545594, 488.0];
        // 0.001° of latitude is about 111.2 m; of longitude, cos(47.4°) of that.
        let ned = local_ned(origin, [47.398742, 8.546594, 498.0]);
        assert!((ned[0] - 111.2).abs() < 0.3, "{ned:?}");
        assert!(
            (ned[1] - 111.2 * 47.3977f64.to_radians().cos()).abs() < 0.3,
            "{ned:?}"
        );
        assert!((ned[2] + 10.0).abs() < 1e-9, "{ned:?}");
        assert!(close(local_ned(origin, origin), [0.0; 3], 1e-9));
    }
}
