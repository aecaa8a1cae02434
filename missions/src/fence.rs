//! The geofence: inclusion and exclusion polygons and circles (MAV_MISSION_TYPE_FENCE,
//! QGroundControl's `geoFence`), checked as PX4 checks them: a position is allowed when it
//! lies inside at least one inclusion (if there are any) and inside no exclusion.
//!
//! Geometry is on the local tangent plane at the point judged, which is exact to
//! centimetres over the few kilometres a fence spans.
//!
//! A straight leg is judged exactly rather than sampled ([`Fence::first_outside_along`]):
//! whether a point is allowed changes only where the leg crosses a region's boundary, so the
//! leg is cut at every such crossing and each piece judged by its middle.

use airframe::frames::Geodetic;
use nalgebra::Vector3;

/// A point's latitude and longitude, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatLon {
    pub lat_deg: f64,
    pub lon_deg: f64,
}

impl LatLon {
    fn geodetic(&self) -> Geodetic {
        Geodetic {
            lat_deg: self.lat_deg,
            lon_deg: self.lon_deg,
            alt_amsl_m: 0.0,
        }
    }

    /// North and east of `origin`, m.
    pub fn ne_from(&self, origin: &LatLon) -> (f64, f64) {
        let d = origin.geodetic().ned_to(&self.geodetic());
        (d.x, d.y)
    }

    /// The point `north_m`, `east_m` from this one (the inverse of [`LatLon::ne_from`]).
    pub fn offset(&self, north_m: f64, east_m: f64) -> LatLon {
        let g = self
            .geodetic()
            .offset_ned(&Vector3::new(north_m, east_m, 0.0));
        LatLon {
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
        }
    }
}

/// What a region encloses.
#[derive(Debug, Clone, PartialEq)]
pub enum FenceShape {
    /// Vertices in order (either sense), not repeating the first at the end.
    Polygon(Vec<LatLon>),
    Circle {
        center: LatLon,
        radius_m: f64,
    },
}

/// One region: the vehicle must stay inside it (inclusion) or out of it (exclusion).
#[derive(Debug, Clone, PartialEq)]
pub struct FenceRegion {
    pub inclusion: bool,
    pub shape: FenceShape,
}

/// Every region of a fence (no regions: no fence).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Fence {
    pub regions: Vec<FenceRegion>,
}

/// Why a fence region is refused; the region's index is beside it in [`FenceError`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum RegionError {
    #[error("a polygon needs at least 3 vertices, this one has {0}")]
    TooFewVertices(usize),
    #[error("edges {0} and {1} cross")]
    SelfCrossing(usize, usize),
    #[error("vertex {index}: latitude {lat} or longitude {lon} out of range")]
    Vertex { index: usize, lat: f64, lon: f64 },
    #[error("circle radius {0} m is not positive")]
    Radius(f64),
    #[error("circle centre: latitude {0} or longitude {1} out of range")]
    Center(f64, f64),
}

/// A refused region and where it is in the fence.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("fence region {region}: {error}")]
pub struct FenceError {
    pub region: usize,
    pub error: RegionError,
}

fn on_globe(p: &LatLon) -> bool {
    p.lat_deg.is_finite()
        && p.lon_deg.is_finite()
        && (-90.0..=90.0).contains(&p.lat_deg)
        && (-180.0..=180.0).contains(&p.lon_deg)
}

/// Whether segments ab and cd cross at a point inside both (touching ends do not count).
fn segments_cross(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> bool {
    let orient = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0)
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// The fractions `t` in 0..=1 at which the leg from the plane's origin to `b` meets the
/// segment pq (none when they are parallel: a leg along an edge crosses nothing there).
fn leg_meets_segment(b: (f64, f64), p: (f64, f64), q: (f64, f64)) -> Option<f64> {
    let cross = |u: (f64, f64), v: (f64, f64)| u.0 * v.1 - u.1 * v.0;
    let e = (q.0 - p.0, q.1 - p.1);
    let denom = cross(b, e);
    if denom.abs() < 1e-12 {
        return None;
    }
    let t = cross(p, e) / denom;
    let u = cross(p, b) / denom;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)).then_some(t)
}

impl FenceRegion {
    /// Checks the region's numbers and shape.
    pub fn validate(&self) -> Result<(), RegionError> {
        match &self.shape {
            FenceShape::Circle { center, radius_m } => {
                if !on_globe(center) {
                    return Err(RegionError::Center(center.lat_deg, center.lon_deg));
                }
                if !(radius_m.is_finite() && *radius_m > 0.0) {
                    return Err(RegionError::Radius(*radius_m));
                }
                Ok(())
            }
            FenceShape::Polygon(vertices) => {
                if let Some((index, v)) = vertices.iter().enumerate().find(|(_, v)| !on_globe(v)) {
                    return Err(RegionError::Vertex {
                        index,
                        lat: v.lat_deg,
                        lon: v.lon_deg,
                    });
                }
                let n = vertices.len();
                if n < 3 {
                    return Err(RegionError::TooFewVertices(n));
                }
                let ne: Vec<(f64, f64)> =
                    vertices.iter().map(|v| v.ne_from(&vertices[0])).collect();
                let edge = |i: usize| (ne[i], ne[(i + 1) % n]);
                for i in 0..n {
                    // Neighbouring edges share a vertex; the rest must not meet.
                    for j in (i + 2)..n {
                        if i == 0 && j == n - 1 {
                            continue;
                        }
                        let ((a, b), (c, d)) = (edge(i), edge(j));
                        if segments_cross(a, b, c, d) {
                            return Err(RegionError::SelfCrossing(i, j));
                        }
                    }
                }
                Ok(())
            }
        }
    }

    /// Whether `p` lies inside the region's shape (on the edge counts as inside).
    pub fn encloses(&self, p: &LatLon) -> bool {
        match &self.shape {
            FenceShape::Circle { center, radius_m } => {
                let (n, e) = center.ne_from(p);
                n.hypot(e) <= *radius_m
            }
            FenceShape::Polygon(vertices) => {
                // Ray casting toward +east on the tangent plane at p.
                let ne: Vec<(f64, f64)> = vertices.iter().map(|v| v.ne_from(p)).collect();
                let mut inside = false;
                for i in 0..ne.len() {
                    let (a, b) = (ne[i], ne[(i + 1) % ne.len()]);
                    if (a.0 > 0.0) != (b.0 > 0.0) {
                        let east_at_crossing = a.1 + (0.0 - a.0) * (b.1 - a.1) / (b.0 - a.0);
                        if east_at_crossing > 0.0 {
                            inside = !inside;
                        }
                    }
                }
                inside
            }
        }
    }

    /// Pushes to `ts` the fractions along the leg from `a` to `b` (`b_ne`: b north and east
    /// of a) at which it crosses this region's boundary.
    fn crossings(&self, a: &LatLon, b_ne: (f64, f64), ts: &mut Vec<f64>) {
        match &self.shape {
            FenceShape::Circle { center, radius_m } => {
                // |t·b − c|² = r²: a quadratic in t.
                let c = center.ne_from(a);
                let qa = b_ne.0 * b_ne.0 + b_ne.1 * b_ne.1;
                let qb = -2.0 * (b_ne.0 * c.0 + b_ne.1 * c.1);
                let qc = c.0 * c.0 + c.1 * c.1 - radius_m * radius_m;
                let disc = qb * qb - 4.0 * qa * qc;
                if qa > 0.0 && disc >= 0.0 {
                    for sign in [-1.0, 1.0] {
                        let t = (-qb + sign * disc.sqrt()) / (2.0 * qa);
                        if (0.0..=1.0).contains(&t) {
                            ts.push(t);
                        }
                    }
                }
            }
            FenceShape::Polygon(vertices) => {
                let ne: Vec<(f64, f64)> = vertices.iter().map(|v| v.ne_from(a)).collect();
                for i in 0..ne.len() {
                    if let Some(t) = leg_meets_segment(b_ne, ne[i], ne[(i + 1) % ne.len()]) {
                        ts.push(t);
                    }
                }
            }
        }
    }
}

impl Fence {
    /// Checks every region; the first refused one, by index.
    pub fn validate(&self) -> Result<(), FenceError> {
        for (region, r) in self.regions.iter().enumerate() {
            r.validate().map_err(|error| FenceError { region, error })?;
        }
        Ok(())
    }

    /// Whether `p` is allowed: inside at least one inclusion (when there is one) and inside
    /// no exclusion.
    pub fn allows(&self, p: &LatLon) -> bool {
        let mut inclusions = self.regions.iter().filter(|r| r.inclusion).peekable();
        let included = inclusions.peek().is_none() || inclusions.any(|r| r.encloses(p));
        included && !self.regions.iter().any(|r| !r.inclusion && r.encloses(p))
    }

    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }

    /// How far along the straight leg from `a` to `b` it first leaves what the fence allows,
    /// m (0 when `a` itself is not allowed); `None` when the whole leg stays allowed. Exact up
    /// to single points where the leg only touches a boundary.
    pub fn first_outside_along(&self, a: &LatLon, b: &LatLon) -> Option<f64> {
        let b_ne = b.ne_from(a);
        let length_m = b_ne.0.hypot(b_ne.1);
        let mut ts = vec![0.0, 1.0];
        for r in &self.regions {
            r.crossings(a, b_ne, &mut ts);
        }
        ts.sort_by(f64::total_cmp);
        ts.dedup();
        let at = |t: f64| a.offset(t * b_ne.0, t * b_ne.1);
        if !self.allows(a) {
            return Some(0.0);
        }
        for w in ts.windows(2) {
            if !self.allows(&at(0.5 * (w[0] + w[1]))) {
                return Some(w[0] * length_m);
            }
        }
        (!self.allows(b)).then_some(length_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `north_m`, `east_m` from Zurich's field.
    fn at(north_m: f64, east_m: f64) -> LatLon {
        let g = airframe::frames::DEFAULT_HOME
            .offset_ned(&nalgebra::Vector3::new(north_m, east_m, 0.0));
        LatLon {
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
        }
    }

    fn square(inclusion: bool, half_m: f64) -> FenceRegion {
        let h = half_m;
        FenceRegion {
            inclusion,
            shape: FenceShape::Polygon(vec![at(-h, -h), at(h, -h), at(h, h), at(-h, h)]),
        }
    }

    #[test]
    fn polygons_and_circles_enclose_what_they_should() {
        let sq = square(true, 50.0);
        assert!(sq.encloses(&at(0.0, 0.0)));
        assert!(sq.encloses(&at(49.0, -49.0)));
        assert!(!sq.encloses(&at(51.0, 0.0)));
        assert!(!sq.encloses(&at(0.0, -51.0)));
        let circle = FenceRegion {
            inclusion: false,
            shape: FenceShape::Circle {
                center: at(100.0, 0.0),
                radius_m: 20.0,
            },
        };
        assert!(circle.encloses(&at(119.0, 0.0)));
        assert!(!circle.encloses(&at(121.0, 0.0)));
        assert!(!circle.encloses(&at(100.0, 21.0)));
    }

    #[test]
    fn a_fence_allows_inside_an_inclusion_and_outside_every_exclusion() {
        let fence = Fence {
            regions: vec![square(true, 100.0), square(false, 10.0)],
        };
        assert!(fence.allows(&at(50.0, 50.0)));
        assert!(!fence.allows(&at(0.0, 0.0)), "inside the exclusion");
        assert!(!fence.allows(&at(150.0, 0.0)), "outside the inclusion");
        let only_exclusion = Fence {
            regions: vec![square(false, 10.0)],
        };
        assert!(only_exclusion.allows(&at(500.0, 0.0)));
        assert!(Fence::default().allows(&at(1e4, 0.0)));
    }

    #[test]
    fn a_leg_is_judged_along_its_whole_length() {
        let close = |got: Option<f64>, want_m: f64| got.is_some_and(|d| (d - want_m).abs() < 0.01);
        let boxed = Fence {
            regions: vec![square(true, 50.0)],
        };
        assert_eq!(
            boxed.first_outside_along(&at(0.0, 0.0), &at(40.0, 40.0)),
            None
        );
        let out = boxed.first_outside_along(&at(0.0, 0.0), &at(80.0, 0.0));
        assert!(close(out, 50.0), "{out:?}");
        // Starting outside: at once.
        assert_eq!(
            boxed.first_outside_along(&at(60.0, 0.0), &at(0.0, 0.0)),
            Some(0.0)
        );
        // Both ends allowed, the middle in an exclusion.
        let holed = Fence {
            regions: vec![
                square(true, 100.0),
                FenceRegion {
                    inclusion: false,
                    shape: FenceShape::Circle {
                        center: at(0.0, 0.0),
                        radius_m: 10.0,
                    },
                },
            ],
        };
        let through = holed.first_outside_along(&at(-50.0, 0.0), &at(50.0, 0.0));
        assert!(close(through, 40.0), "{through:?}");
        // Passing 10.5 m from the centre misses it.
        assert_eq!(
            holed.first_outside_along(&at(-50.0, 10.5), &at(50.0, 10.5)),
            None
        );
        // A U: both ends in the arms, the leg across the gap between them.
        let u = Fence {
            regions: vec![FenceRegion {
                inclusion: true,
                shape: FenceShape::Polygon(vec![
                    at(0.0, 0.0),
                    at(30.0, 0.0),
                    at(30.0, 10.0),
                    at(10.0, 10.0),
                    at(10.0, 20.0),
                    at(30.0, 20.0),
                    at(30.0, 30.0),
                    at(0.0, 30.0),
                ]),
            }],
        };
        assert!(u.allows(&at(20.0, 5.0)) && u.allows(&at(20.0, 25.0)));
        let gap = u.first_outside_along(&at(20.0, 5.0), &at(20.0, 25.0));
        assert!(close(gap, 5.0), "{gap:?}");
        assert_eq!(u.first_outside_along(&at(5.0, 5.0), &at(5.0, 25.0)), None);
        // Two overlapping inclusions: leaving one inside the other is no exit.
        let two = Fence {
            regions: vec![
                FenceRegion {
                    inclusion: true,
                    shape: FenceShape::Circle {
                        center: at(0.0, 0.0),
                        radius_m: 30.0,
                    },
                },
                FenceRegion {
                    inclusion: true,
                    shape: FenceShape::Circle {
                        center: at(0.0, 40.0),
                        radius_m: 30.0,
                    },
                },
            ],
        };
        assert_eq!(
            two.first_outside_along(&at(0.0, -20.0), &at(0.0, 60.0)),
            None
        );
        let past = two.first_outside_along(&at(0.0, -20.0), &at(0.0, 80.0));
        assert!(close(past, 90.0), "{past:?}");
        // No fence allows every leg.
        assert_eq!(
            Fence::default().first_outside_along(&at(0.0, 0.0), &at(1e4, 0.0)),
            None
        );
    }

    #[test]
    fn offset_inverts_ne_from() {
        let origin = at(0.0, 0.0);
        let p = origin.offset(123.4, -56.7);
        let (n, e) = p.ne_from(&origin);
        assert!(
            (n - 123.4).abs() < 1e-6 && (e + 56.7).abs() < 1e-6,
            "{n} {e}"
        );
    }

    #[test]
    fn refused_regions_say_why() {
        let poly = |v: Vec<LatLon>| FenceRegion {
            inclusion: true,
            shape: FenceShape::Polygon(v),
        };
        assert_eq!(
            poly(vec![at(0.0, 0.0), at(1.0, 0.0)]).validate(),
            Err(RegionError::TooFewVertices(2))
        );
        // A bow tie: edges 0 and 2 cross.
        let bow = poly(vec![
            at(0.0, 0.0),
            at(10.0, 10.0),
            at(10.0, 0.0),
            at(0.0, 10.0),
        ]);
        assert_eq!(bow.validate(), Err(RegionError::SelfCrossing(0, 2)));
        assert_eq!(square(true, 5.0).validate(), Ok(()));
        let mut bad = square(true, 5.0);
        if let FenceShape::Polygon(v) = &mut bad.shape {
            v[2].lat_deg = 91.0;
        }
        assert!(matches!(
            bad.validate(),
            Err(RegionError::Vertex { index: 2, .. })
        ));
        let circle = |radius_m| FenceRegion {
            inclusion: true,
            shape: FenceShape::Circle {
                center: at(0.0, 0.0),
                radius_m,
            },
        };
        assert_eq!(circle(0.0).validate(), Err(RegionError::Radius(0.0)));
        assert!(matches!(
            circle(f64::NAN).validate(),
            Err(RegionError::Radius(_))
        ));
        let fence = Fence {
            regions: vec![square(true, 5.0), bow],
        };
        let e = fence.validate().unwrap_err();
        assert_eq!(e.region, 1);
        assert_eq!(e.to_string(), "fence region 1: edges 0 and 2 cross");
    }
}
