//! Where the mission's geodetic positions lie in the estimator's local NED frame. Relative
//! altitudes count from home, or from the origin while there is no home.

use airframe::frames::Geodetic;
use missions::{Altitude, GlobalPosition};
use nalgebra::Vector3;

use super::NavInput;

/// The local frame as one frame's input describes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    origin: Geodetic,
    home_local: Vector3<f64>,
    home_alt_amsl_m: f64,
}

impl Frame {
    /// The frame of `input` (None: its origin is not usable).
    pub fn new(input: &NavInput) -> Option<Frame> {
        let o = input.origin;
        if !(o.lat_deg.is_finite() && o.lon_deg.is_finite() && o.alt_amsl_m.is_finite()) {
            return None;
        }
        let home = input.home.filter(|h| {
            h.local_ned_m.iter().all(|v| v.is_finite()) && h.position.alt_amsl_m.is_finite()
        });
        Some(match home {
            Some(h) => Frame {
                origin: o,
                home_local: h.local_ned_m,
                home_alt_amsl_m: h.position.alt_amsl_m,
            },
            None => Frame {
                origin: o,
                home_local: Vector3::zeros(),
                home_alt_amsl_m: o.alt_amsl_m,
            },
        })
    }

    /// Home (or the origin), local NED m.
    pub fn home(&self) -> Vector3<f64> {
        self.home_local
    }

    /// Height of a local down-coordinate above home, m.
    pub fn height_above_home(&self, z_m: f64) -> f64 {
        self.home_local.z - z_m
    }

    /// The local down-coordinate of an altitude AMSL.
    pub fn z_of_amsl(&self, alt_amsl_m: f64) -> Option<f64> {
        finite(self.origin.alt_amsl_m - alt_amsl_m)
    }

    /// The local down-coordinate of a mission altitude.
    pub fn z_of(&self, alt: &Altitude) -> Option<f64> {
        self.z_of_amsl(alt.amsl_m(self.home_alt_amsl_m))
    }

    /// A latitude and longitude (degrees) at a local down-coordinate, local NED m.
    pub fn at(&self, lat_deg: f64, lon_deg: f64, z_m: f64) -> Option<Vector3<f64>> {
        let p = self.origin.ned_to(&Geodetic {
            lat_deg,
            lon_deg,
            alt_amsl_m: self.origin.alt_amsl_m,
        });
        let p = Vector3::new(p.x, p.y, z_m);
        p.iter().all(|v| v.is_finite()).then_some(p)
    }

    /// A mission position, local NED m.
    pub fn position(&self, p: &GlobalPosition) -> Option<Vector3<f64>> {
        self.at(p.lat_deg, p.lon_deg, self.z_of(&p.alt)?)
    }

    /// A geodetic point, local NED m.
    pub fn geodetic(&self, g: &Geodetic) -> Option<Vector3<f64>> {
        self.at(g.lat_deg, g.lon_deg, self.z_of_amsl(g.alt_amsl_m)?)
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::status::Home;
    use airframe::frames::DEFAULT_HOME;

    fn input(home: Option<Home>) -> NavInput {
        NavInput {
            time_us: 0,
            pos_ned_m: Vector3::zeros(),
            vel_ned_mps: Vector3::zeros(),
            yaw_rad: 0.0,
            origin: DEFAULT_HOME.offset_ned(&Vector3::new(0.0, 0.0, -10.0)),
            home,
            landed: false,
        }
    }

    #[test]
    fn relative_altitudes_count_from_home_or_the_origin() {
        let origin = input(None).origin;
        let home_local = Vector3::new(1.0, 2.0, 10.0);
        let home = Home {
            position: origin.offset_ned(&home_local),
            local_ned_m: home_local,
            yaw_rad: 0.0,
        };
        let f = Frame::new(&input(Some(home))).unwrap();
        let wp = origin.offset_ned(&Vector3::new(30.0, -20.0, 0.0));
        let p = f
            .position(&GlobalPosition {
                lat_deg: wp.lat_deg,
                lon_deg: wp.lon_deg,
                alt: Altitude::AboveHome(15.0),
            })
            .unwrap();
        assert!((p - Vector3::new(30.0, -20.0, -5.0)).norm() < 1e-6, "{p}");
        assert!((f.height_above_home(-5.0) - 15.0).abs() < 1e-9);
        assert_eq!(f.z_of(&Altitude::Amsl(origin.alt_amsl_m + 3.0)), Some(-3.0));
        let no_home = Frame::new(&input(None)).unwrap();
        assert_eq!(no_home.z_of(&Altitude::AboveHome(4.0)), Some(-4.0));
    }

    #[test]
    fn unusable_positions_are_refused() {
        let f = Frame::new(&input(None)).unwrap();
        assert_eq!(f.at(f64::NAN, 8.0, 0.0), None);
        assert_eq!(f.z_of(&Altitude::AboveHome(f64::INFINITY)), None);
        let mut bad = input(None);
        bad.origin.lat_deg = f64::NAN;
        assert!(Frame::new(&bad).is_none());
    }
}
