//! The plan a vehicle holds (mission, fence, rally points) as the page draws it, from home
//! on the ground: the mission's position items in the order they are flown (as `fly` plans
//! its path), each fence region's outline, the rally points.

use airframe::frames::Geodetic;
use missions::{Fence, FenceShape, GlobalPosition, LatLon, Mission};
use viewer::FenceOutline;

use crate::fly::path;

/// A circle is drawn as a polygon of this many sides.
const CIRCLE_SIDES: usize = 48;

/// What the page draws of a plan flown from `home`.
pub fn drawn(
    mission: &Mission,
    fence: &Fence,
    rally: &[GlobalPosition],
    home: &Geodetic,
) -> viewer::Mission {
    viewer::Mission {
        waypoints_ned_m: path::planned_points(mission, home)
            .iter()
            .map(|p| p.ned_m.into())
            .collect(),
        fence: fence
            .regions
            .iter()
            .map(|r| FenceOutline {
                inclusion: r.inclusion,
                ned_m: outline(&r.shape, home),
            })
            .collect(),
        rally_ned_m: rally.iter().map(|p| path::at(home, p).into()).collect(),
    }
}

/// A region's vertices on the ground, NED from `home`, m.
fn outline(shape: &FenceShape, home: &Geodetic) -> Vec<[f64; 3]> {
    let ground = |p: &LatLon| -> [f64; 3] {
        let mut ned = home.ned_to(&Geodetic {
            lat_deg: p.lat_deg,
            lon_deg: p.lon_deg,
            alt_amsl_m: home.alt_amsl_m,
        });
        ned.z = 0.0;
        ned.into()
    };
    match shape {
        FenceShape::Polygon(vertices) => vertices.iter().map(ground).collect(),
        FenceShape::Circle { center, radius_m } => (0..CIRCLE_SIDES)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / CIRCLE_SIDES as f64;
                ground(&center.offset(radius_m * a.cos(), radius_m * a.sin()))
            })
            .collect(),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use missions::{Altitude, FenceRegion, MissionItem, Waypoint};

    use super::*;

    /// A waypoint flown through, as a plan's tests want it.
    pub(crate) fn waypoint(position: GlobalPosition) -> MissionItem {
        MissionItem::Waypoint(Waypoint {
            position,
            hold_s: 0.0,
            acceptance_radius_m: None,
            yaw_deg: None,
        })
    }

    const HOME: Geodetic = Geodetic {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_amsl_m: 488.0,
    };

    fn north_east(north_m: f64, east_m: f64) -> LatLon {
        LatLon {
            lat_deg: HOME.lat_deg,
            lon_deg: HOME.lon_deg,
        }
        .offset(north_m, east_m)
    }

    #[test]
    fn a_plan_is_drawn_where_it_is_from_home() {
        let at = |north_m, east_m, up_m| {
            let p = north_east(north_m, east_m);
            GlobalPosition {
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
                alt: Altitude::AboveHome(up_m),
            }
        };
        let mission = Mission {
            items: vec![waypoint(at(20.0, 0.0, 5.0)), waypoint(at(20.0, 10.0, 8.0))],
        };
        let fence = Fence {
            regions: vec![
                FenceRegion {
                    inclusion: true,
                    shape: FenceShape::Circle {
                        center: north_east(0.0, 0.0),
                        radius_m: 50.0,
                    },
                },
                FenceRegion {
                    inclusion: false,
                    shape: FenceShape::Polygon(vec![
                        north_east(30.0, -5.0),
                        north_east(30.0, 5.0),
                        north_east(40.0, 0.0),
                    ]),
                },
            ],
        };
        let d = drawn(&mission, &fence, &[at(-10.0, 3.0, 15.0)], &HOME);
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 0.01);
        assert_eq!(d.waypoints_ned_m.len(), 2);
        assert!(close(d.waypoints_ned_m[0], [20.0, 0.0, -5.0]), "{d:?}");
        assert!(close(d.waypoints_ned_m[1], [20.0, 10.0, -8.0]), "{d:?}");
        assert_eq!(d.rally_ned_m.len(), 1);
        assert!(close(d.rally_ned_m[0], [-10.0, 3.0, -15.0]), "{d:?}");
        let circle = &d.fence[0];
        assert!(circle.inclusion && circle.ned_m.len() == CIRCLE_SIDES);
        for v in &circle.ned_m {
            assert!(
                (v[0].hypot(v[1]) - 50.0).abs() < 0.05 && v[2] == 0.0,
                "{v:?}"
            );
        }
        assert!(!d.fence[1].inclusion);
        assert!(close(d.fence[1].ned_m[2], [40.0, 0.0, 0.0]), "{d:?}");
    }
}
