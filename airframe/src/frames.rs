//! Conventions shared by both cores, defined once.
//!
//! - Inertial frame: local NED (x north, y east, z down), origin at home on the ground.
//! - Body frame: FRD (x forward, y right, z down), origin at the centre of mass.
//! - Attitude: unit quaternion `[w, x, y, z]` rotating body vectors into NED
//!   (`v_ned = q * v_body`). ZYX Euler angles (yaw ψ, pitch θ, roll φ) are for display and
//!   logs only.
//! - SI units and radians everywhere inside; degrees only at the user-facing edge.

use nalgebra::{UnitQuaternion, Vector3};

/// Standard gravity, m/s² (the value PX4 and ISA use).
pub const GRAVITY_MPS2: f64 = 9.80665;

/// WGS-84 semi-major axis, m.
const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 first eccentricity squared.
const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// ZYX Euler angles in radians (roll φ about x, pitch θ about y, yaw ψ about z).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Euler {
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
}

impl Euler {
    /// The body-to-NED rotation R = Rz(ψ)·Ry(θ)·Rx(φ) as a quaternion.
    pub fn to_quaternion(self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(self.roll_rad, self.pitch_rad, self.yaw_rad)
    }

    /// ZYX angles of a body-to-NED quaternion; yaw in (−π, π].
    pub fn from_quaternion(q: &UnitQuaternion<f64>) -> Self {
        let (roll_rad, pitch_rad, yaw_rad) = q.euler_angles();
        Self {
            roll_rad,
            pitch_rad,
            yaw_rad,
        }
    }
}

/// The ZYX yaw of a body-to-NED quaternion, in (−π, π]: [`Euler::from_quaternion`]'s yaw
/// (to a few ulps) without its roll and pitch, for a heading logged at every sample.
pub fn yaw_rad(q: &UnitQuaternion<f64>) -> f64 {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    // Pitched to ±90° (|R₂₀| = 1) Euler puts the whole turn in roll, as here.
    if (2.0 * (x * z - w * y)).abs() >= 1.0 {
        return 0.0;
    }
    // R₁₀ and R₀₀ of the rotation matrix; Euler divides both by cos θ > 0 first.
    (2.0 * (x * y + w * z)).atan2(w * w + x * x - y * y - z * z)
}

/// A geodetic position on WGS-84: latitude and longitude in degrees, altitude above mean sea
/// level in metres (the geoid is taken as the ellipsoid; SITL needs no undulation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_amsl_m: f64,
}

impl Geodetic {
    /// Meridian and prime-vertical radii of curvature at this latitude, m.
    fn radii_m(&self) -> (f64, f64) {
        let s = self.lat_deg.to_radians().sin();
        let w = (1.0 - WGS84_E2 * s * s).sqrt();
        let r_prime_vertical = WGS84_A_M / w;
        let r_meridian = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w);
        (r_meridian, r_prime_vertical)
    }

    /// The point `ned_m` metres from this one (north, east, down), on the local tangent plane
    /// scaled by the radii of curvature here: exact to millimetres over a few kilometres.
    pub fn offset_ned(&self, ned_m: &Vector3<f64>) -> Geodetic {
        let (rm, rn) = self.radii_m();
        let lat_rad = self.lat_deg.to_radians();
        Geodetic {
            lat_deg: self.lat_deg + (ned_m.x / (rm + self.alt_amsl_m)).to_degrees(),
            lon_deg: self.lon_deg
                + (ned_m.y / ((rn + self.alt_amsl_m) * lat_rad.cos())).to_degrees(),
            alt_amsl_m: self.alt_amsl_m - ned_m.z,
        }
    }

    /// The NED offset of `other` from this point: the inverse of [`Geodetic::offset_ned`].
    pub fn ned_to(&self, other: &Geodetic) -> Vector3<f64> {
        self.tangent_plane().ned_to(other)
    }

    /// This point's tangent plane, for many [`ned_to`](Self::ned_to)s from it: its radii
    /// and cosine computed once.
    pub fn tangent_plane(&self) -> TangentPlane {
        let (rm, rn) = self.radii_m();
        TangentPlane {
            origin: *self,
            north_m_per_rad: rm + self.alt_amsl_m,
            east_m_per_rad: rn + self.alt_amsl_m,
            cos_lat: self.lat_deg.to_radians().cos(),
        }
    }
}

/// The local tangent plane at a [`Geodetic`] origin (see [`Geodetic::tangent_plane`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentPlane {
    origin: Geodetic,
    north_m_per_rad: f64,
    /// Along the prime vertical; times the latitude's cosine, along a parallel.
    east_m_per_rad: f64,
    cos_lat: f64,
}

impl TangentPlane {
    /// The plane's origin.
    pub fn origin(&self) -> &Geodetic {
        &self.origin
    }

    /// The NED offset of `other` from the origin, as [`Geodetic::ned_to`] gives it.
    pub fn ned_to(&self, other: &Geodetic) -> Vector3<f64> {
        let o = &self.origin;
        Vector3::new(
            (other.lat_deg - o.lat_deg).to_radians() * self.north_m_per_rad,
            (other.lon_deg - o.lon_deg).to_radians() * self.east_m_per_rad * self.cos_lat,
            o.alt_amsl_m - other.alt_amsl_m,
        )
    }
}

/// The default home: 47.397742 N, 8.545594 E, 488 m AMSL (PX4 SITL's Zurich field).
pub const DEFAULT_HOME: Geodetic = Geodetic {
    lat_deg: 47.397742,
    lon_deg: 8.545594,
    alt_amsl_m: 488.0,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_and_quaternion_agree() {
        let e = Euler {
            roll_rad: 0.3,
            pitch_rad: -0.2,
            yaw_rad: 1.1,
        };
        let q = e.to_quaternion();
        let back = Euler::from_quaternion(&q);
        assert!((back.roll_rad - e.roll_rad).abs() < 1e-12);
        assert!((back.pitch_rad - e.pitch_rad).abs() < 1e-12);
        assert!((back.yaw_rad - e.yaw_rad).abs() < 1e-12);
        // The seed's explicit ZYX matrix, element by element.
        let (sf, cf) = e.roll_rad.sin_cos();
        let (st, ct) = e.pitch_rad.sin_cos();
        let (sp, cp) = e.yaw_rad.sin_cos();
        let r = q.to_rotation_matrix();
        let m = r.matrix();
        let expect = [
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ];
        for (i, row) in expect.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!((m[(i, j)] - v).abs() < 1e-12, "R[{i}][{j}]");
            }
        }
        assert!((m * m.transpose() - nalgebra::Matrix3::identity()).norm() < 1e-12);
        assert!((m.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn yaw_alone_is_the_euler_yaw() {
        for (roll, pitch) in [(0.0, 0.0), (0.3, -0.2), (-2.5, 1.4), (3.0, -1.5)] {
            for i in -8..=8 {
                let yaw = f64::from(i) * 0.39;
                let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
                let want = Euler::from_quaternion(&q).yaw_rad;
                assert!((yaw_rad(&q) - want).abs() < 1e-12, "{roll} {pitch} {yaw}");
            }
        }
        // Pitched straight up or down: the yaw Euler gives (all of the turn in roll).
        for pitch in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
            let q = UnitQuaternion::from_euler_angles(0.3, pitch, 0.7);
            let want = Euler::from_quaternion(&q).yaw_rad;
            assert!(
                (yaw_rad(&q) - want).abs() < 1e-9,
                "{pitch}: {} {want}",
                yaw_rad(&q)
            );
        }
        // Exactly up, |R₂₀| rounding to 1 or more: Euler's yaw is 0, whatever the turn.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let (s, c) = 0.5f64.sin_cos();
        let up = nalgebra::Quaternion::new(c * h, -s * h, c * h, s * h);
        let up = UnitQuaternion::new_unchecked(up);
        assert_eq!(Euler::from_quaternion(&up).yaw_rad, 0.0);
        assert_eq!(yaw_rad(&up), 0.0);
    }

    #[test]
    fn geodetic_round_trip() {
        let ned = Vector3::new(1234.5, -987.25, -30.0);
        let p = DEFAULT_HOME.offset_ned(&ned);
        assert!((p.alt_amsl_m - 518.0).abs() < 1e-12);
        assert!((DEFAULT_HOME.ned_to(&p) - ned).norm() < 1e-9);
        let plane = DEFAULT_HOME.tangent_plane();
        assert_eq!(plane.ned_to(&p), DEFAULT_HOME.ned_to(&p));
        assert_eq!(plane.origin(), &DEFAULT_HOME);
        // One degree of latitude is about 111.2 km here.
        let north = DEFAULT_HOME.offset_ned(&Vector3::new(111_200.0, 0.0, 0.0));
        assert!((north.lat_deg - DEFAULT_HOME.lat_deg - 1.0).abs() < 0.01);
    }
}
