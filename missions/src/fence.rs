//! The geofence: inclusion and exclusion polygons and circles (MAV_MISSION_TYPE_FENCE,
//! QGroundControl's `geoFence`), checked as PX4 checks them: a position is allowed when it
//! lies inside at least one inclusion (if there are any) and inside no exclusion.
//!
//! Geometry is on the local tangent plane at the point judged, which is exact to
//! centimetres over the few kilometres a fence spans.

use airframe::frames::Geodetic;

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
