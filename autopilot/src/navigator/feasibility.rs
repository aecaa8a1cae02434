//! Whether a mission can be flown inside the geofence, as PX4's mission feasibility check
//! asks before a mission may fly ("Geofence violation for waypoint N"). PX4 checks each
//! position item against the fence and GF_MAX_HOR_DIST / GF_MAX_VER_DIST; this checks those
//! points and also the straight legs between them, since a leg between two allowed
//! waypoints can still cross an exclusion or the notch of a concave inclusion.
//!
//! The legs are the ones the navigator flies: from one position item to the next, in order;
//! from the vehicle's position to the first one when it is known (on the ground, where the
//! mission will start); over a DO_JUMP to the first position at or after its target; and an
//! RTL item's leg to the destination RTL_TYPE picks from there (the mission ends with it).
//! Vertical limits are judged at the points alone (the altitude along a leg lies between its
//! ends, as does the distance from home at its farthest), the fence along the whole leg.
//! Altitudes relative to home need a home when a limit or a fence is to be checked.

use airframe::frames::Geodetic;
use missions::{Altitude, Fence, GlobalPosition, LatLon, Mission, MissionItem};

use super::rtl::{ReturnTo, return_destination};
use crate::commander::{Breach, FenceLimits, breach_at};

/// Why a mission cannot be flown inside the fence, at item `seq`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{why}")]
pub struct Infeasible {
    pub seq: u16,
    pub why: InfeasibleWhy,
}

/// What is wrong at the item.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InfeasibleWhy {
    /// The item's position breaches the fence or a limit.
    #[error("{0}")]
    Point(Breach),
    /// The leg to the item leaves the fence `after_m` metres along; `from` is the item it
    /// starts at (`None`: the vehicle's position).
    #[error("the leg from {} leaves the geofence {after_m:.0} m along", from_name(*.from))]
    Leg { from: Option<u16>, after_m: f64 },
    /// An altitude relative to home, and no home to count it from.
    #[error("no home position to check its altitude against the geofence")]
    NoHome,
}

fn from_name(from: Option<u16>) -> String {
    match from {
        Some(seq) => format!("item {seq}"),
        None => "the vehicle's position".to_string(),
    }
}

/// Everything the check needs besides the mission.
#[derive(Debug, Clone, Copy)]
pub struct FenceContext<'a> {
    pub fence: &'a Fence,
    pub limits: FenceLimits,
    pub home: Option<&'a Geodetic>,
    /// Where the mission starts from, when known.
    pub start: Option<&'a Geodetic>,
    /// RTL_TYPE and the rally points, for an RTL item's leg.
    pub rtl_type: i32,
    pub rally: &'a [GlobalPosition],
}

/// A point on the mission's path: where it is horizontally and which item put it there.
#[derive(Debug, Clone, Copy)]
struct Mark {
    at: LatLon,
    seq: Option<u16>,
}

fn lat_lon(lat_deg: f64, lon_deg: f64) -> LatLon {
    LatLon { lat_deg, lon_deg }
}

/// `Ok` when `mission` stays inside the fence and the limits, else the first item that does
/// not.
pub fn check_mission(mission: &Mission, cx: &FenceContext) -> Result<(), Infeasible> {
    if cx.fence.is_empty() && !cx.limits.any() {
        return Ok(());
    }
    let items = &mission.items;
    let fail = |seq: usize, why| Infeasible {
        seq: seq as u16,
        why,
    };
    let amsl = |seq: usize, alt: &Altitude| match (alt, cx.home) {
        (Altitude::Amsl(a), _) => Ok(*a),
        (Altitude::AboveHome(h), Some(home)) => Ok(home.alt_amsl_m + h),
        (Altitude::AboveHome(_), None) => Err(fail(seq, InfeasibleWhy::NoHome)),
    };
    let mut prev = cx.start.map(|s| Mark {
        at: lat_lon(s.lat_deg, s.lon_deg),
        seq: None,
    });
    for (seq, item) in items.iter().enumerate() {
        let (at, alt_amsl_m) = match item {
            MissionItem::Waypoint(w) => (
                Some(lat_lon(w.position.lat_deg, w.position.lon_deg)),
                amsl(seq, &w.position.alt)?,
            ),
            MissionItem::LoiterTime { position, .. } => (
                Some(lat_lon(position.lat_deg, position.lon_deg)),
                amsl(seq, &position.alt)?,
            ),
            MissionItem::Takeoff {
                alt,
                lat_lon_deg: ll,
                ..
            } => (
                ll.map(|(lat, lon)| lat_lon(lat, lon))
                    .or(prev.map(|m| m.at)),
                amsl(seq, alt)?,
            ),
            // On the ground wherever it comes down: no altitude to judge.
            MissionItem::Land {
                lat_lon_deg: ll, ..
            } => (
                ll.map(|(lat, lon)| lat_lon(lat, lon))
                    .or(prev.map(|m| m.at)),
                f64::NAN,
            ),
            MissionItem::ReturnToLaunch => {
                if let Some(from) = prev {
                    let dest = return_point(&from.at, cx);
                    if let Some(d) = dest {
                        check_leg(seq, &from, &d, cx)?;
                    }
                }
                // The return ends the mission: nothing after it is flown.
                return Ok(());
            }
            MissionItem::Jump { target, .. } => {
                if let (Some(from), Some(to)) = (prev, first_position_from(items, *target)) {
                    check_leg(seq, &from, &to, cx)?;
                }
                continue;
            }
            _ => continue,
        };
        let Some(at) = at else {
            // A takeoff straight up from a place not known yet: its height alone.
            if let Some(home) = cx.home {
                let above = Geodetic {
                    alt_amsl_m,
                    ..*home
                };
                if let Some(b) = breach_at(&above, cx.home, &Fence::default(), cx.limits) {
                    return Err(fail(seq, InfeasibleWhy::Point(b)));
                }
            }
            continue;
        };
        let point = Geodetic {
            lat_deg: at.lat_deg,
            lon_deg: at.lon_deg,
            alt_amsl_m,
        };
        if let Some(b) = breach_at(&point, cx.home, cx.fence, cx.limits) {
            return Err(fail(seq, InfeasibleWhy::Point(b)));
        }
        if let Some(from) = prev {
            check_leg(seq, &from, &at, cx)?;
        }
        prev = Some(Mark {
            at,
            seq: Some(seq as u16),
        });
    }
    Ok(())
}

/// The leg from `from` to `to`, reported at item `seq`.
fn check_leg(seq: usize, from: &Mark, to: &LatLon, cx: &FenceContext) -> Result<(), Infeasible> {
    match cx.fence.first_outside_along(&from.at, to) {
        Some(after_m) => Err(Infeasible {
            seq: seq as u16,
            why: InfeasibleWhy::Leg {
                from: from.seq,
                after_m,
            },
        }),
        None => Ok(()),
    }
}

/// Where a return from `from` goes (`None`: home, and no home).
fn return_point(from: &LatLon, cx: &FenceContext) -> Option<LatLon> {
    let here = Geodetic {
        lat_deg: from.lat_deg,
        lon_deg: from.lon_deg,
        alt_amsl_m: 0.0,
    };
    match return_destination(cx.rtl_type, &here, cx.home, cx.rally) {
        ReturnTo::Rally(i) => cx.rally.get(i).map(|r| lat_lon(r.lat_deg, r.lon_deg)),
        ReturnTo::Home => cx.home.map(|h| lat_lon(h.lat_deg, h.lon_deg)),
    }
}

/// The first item at or after `target` with a horizontal position of its own.
fn first_position_from(items: &[MissionItem], target: u16) -> Option<LatLon> {
    items
        .iter()
        .skip(target as usize)
        .find_map(|item| match item {
            MissionItem::Waypoint(w) => Some(lat_lon(w.position.lat_deg, w.position.lon_deg)),
            MissionItem::LoiterTime { position, .. } => {
                Some(lat_lon(position.lat_deg, position.lon_deg))
            }
            MissionItem::Takeoff {
                lat_lon_deg: Some((lat, lon)),
                ..
            }
            | MissionItem::Land {
                lat_lon_deg: Some((lat, lon)),
                ..
            } => Some(lat_lon(*lat, *lon)),
            _ => None,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use airframe::frames::DEFAULT_HOME;
    use missions::{FenceRegion, FenceShape, Waypoint};
    use nalgebra::Vector3;

    fn ll(north_m: f64, east_m: f64) -> LatLon {
        let g = DEFAULT_HOME.offset_ned(&Vector3::new(north_m, east_m, 0.0));
        lat_lon(g.lat_deg, g.lon_deg)
    }

    fn pos(north_m: f64, east_m: f64, up_m: f64) -> GlobalPosition {
        let p = ll(north_m, east_m);
        GlobalPosition {
            lat_deg: p.lat_deg,
            lon_deg: p.lon_deg,
            alt: Altitude::AboveHome(up_m),
        }
    }

    fn wp(north_m: f64, east_m: f64, up_m: f64) -> MissionItem {
        MissionItem::Waypoint(Waypoint {
            position: pos(north_m, east_m, up_m),
            hold_s: 0.0,
            acceptance_radius_m: None,
            yaw_deg: None,
        })
    }

    /// A 100 m square around home with a 10 m exclusion circle 30 m north.
    fn fence() -> Fence {
        Fence {
            regions: vec![
                FenceRegion {
                    inclusion: true,
                    shape: FenceShape::Polygon(vec![
                        ll(-50.0, -50.0),
                        ll(50.0, -50.0),
                        ll(50.0, 50.0),
                        ll(-50.0, 50.0),
                    ]),
                },
                FenceRegion {
                    inclusion: false,
                    shape: FenceShape::Circle {
                        center: ll(30.0, 0.0),
                        radius_m: 10.0,
                    },
                },
            ],
        }
    }

    fn check(
        items: Vec<MissionItem>,
        fence: &Fence,
        limits: FenceLimits,
        rally: &[GlobalPosition],
    ) -> Result<(), Infeasible> {
        let cx = FenceContext {
            fence,
            limits,
            home: Some(&DEFAULT_HOME),
            start: Some(&DEFAULT_HOME),
            rtl_type: 0,
            rally,
        };
        check_mission(&Mission { items }, &cx)
    }

    const NO_LIMITS: FenceLimits = FenceLimits {
        max_hor_m: 0.0,
        max_ver_m: 0.0,
    };

    #[test]
    fn points_and_legs_inside_the_fence_and_the_limits() {
        let f = fence();
        let takeoff = MissionItem::Takeoff {
            alt: Altitude::AboveHome(10.0),
            lat_lon_deg: None,
            yaw_deg: None,
        };
        let land = MissionItem::Land {
            lat_lon_deg: None,
            yaw_deg: None,
        };
        // Around the exclusion: allowed.
        let around = vec![takeoff, wp(0.0, 20.0, 10.0), wp(40.0, 20.0, 10.0), land];
        assert_eq!(check(around, &f, NO_LIMITS, &[]), Ok(()));
        // A waypoint outside the square.
        let out = check(vec![takeoff, wp(60.0, 0.0, 10.0)], &f, NO_LIMITS, &[]);
        assert_eq!(
            out,
            Err(Infeasible {
                seq: 1,
                why: InfeasibleWhy::Point(Breach::Fence)
            })
        );
        // Both waypoints allowed, the leg between them through the exclusion: 20 m along.
        let through = check(
            vec![takeoff, wp(10.0, 0.0, 10.0), wp(45.0, 0.0, 10.0)],
            &f,
            NO_LIMITS,
            &[],
        )
        .unwrap_err();
        assert_eq!(through.seq, 2);
        assert!(
            matches!(through.why, InfeasibleWhy::Leg { from: Some(1), after_m } if (after_m - 10.0).abs() < 0.05),
            "{through:?}"
        );
        assert_eq!(
            through.to_string(),
            "the leg from item 1 leaves the geofence 10 m along"
        );
        // From the vehicle's position on the ground straight through the exclusion.
        let first = check(vec![wp(45.0, 0.0, 10.0)], &f, NO_LIMITS, &[]).unwrap_err();
        assert!(matches!(
            first,
            Infeasible {
                seq: 0,
                why: InfeasibleWhy::Leg { from: None, .. }
            }
        ));
        // GF_MAX_HOR_DIST and GF_MAX_VER_DIST at the points; no fence needed.
        let limits = FenceLimits {
            max_hor_m: 30.0,
            max_ver_m: 20.0,
        };
        let none = Fence::default();
        assert!(matches!(
            check(vec![wp(0.0, 35.0, 10.0)], &none, limits, &[]),
            Err(Infeasible {
                seq: 0,
                why: InfeasibleWhy::Point(Breach::TooFar { .. })
            })
        ));
        let high = MissionItem::Takeoff {
            alt: Altitude::AboveHome(25.0),
            lat_lon_deg: None,
            yaw_deg: None,
        };
        assert!(matches!(
            check(vec![high], &none, limits, &[]),
            Err(Infeasible {
                seq: 0,
                why: InfeasibleWhy::Point(Breach::TooHigh { .. })
            })
        ));
        // No fence, no limits: nothing is checked, no home needed.
        let cx = FenceContext {
            fence: &none,
            limits: NO_LIMITS,
            home: None,
            start: None,
            rtl_type: 0,
            rally: &[],
        };
        let far = Mission {
            items: vec![wp(5000.0, 0.0, 300.0)],
        };
        assert_eq!(check_mission(&far, &cx), Ok(()));
        // With a fence, a relative altitude needs a home.
        let cx = FenceContext { fence: &f, ..cx };
        assert_eq!(
            check_mission(&far, &cx),
            Err(Infeasible {
                seq: 0,
                why: InfeasibleWhy::NoHome
            })
        );
    }

    #[test]
    fn jumps_and_returns_are_legs_too() {
        let f = fence();
        // A loop around the exclusion whose jump back, from (45, 5) to (10, 0), passes 2.8 m
        // from its centre.
        let looped = vec![
            wp(10.0, 0.0, 10.0),
            wp(10.0, 30.0, 10.0),
            wp(45.0, 30.0, 10.0),
            wp(45.0, 5.0, 10.0),
            MissionItem::Jump {
                target: 0,
                repeat: 2,
            },
        ];
        assert_eq!(check(looped[..4].to_vec(), &f, NO_LIMITS, &[]), Ok(()));
        let err = check(looped, &f, NO_LIMITS, &[]).unwrap_err();
        assert!(
            matches!(err.why, InfeasibleWhy::Leg { from: Some(3), .. }) && err.seq == 4,
            "{err:?}"
        );
        // An RTL from the north-east corner to a rally point behind the exclusion.
        let rally = [pos(45.0, 0.0, 0.0)];
        let rtl = vec![wp(45.0, 45.0, 10.0), MissionItem::ReturnToLaunch];
        assert_eq!(check(rtl.clone(), &f, NO_LIMITS, &rally), Ok(()));
        let behind = [pos(18.0, 0.0, 0.0)];
        let rtl_south = vec![
            wp(0.0, 20.0, 10.0),
            wp(45.0, 20.0, 10.0),
            wp(45.0, 2.0, 10.0),
            MissionItem::ReturnToLaunch,
        ];
        let err = check(rtl_south, &f, NO_LIMITS, &behind).unwrap_err();
        assert!(
            matches!(err.why, InfeasibleWhy::Leg { from: Some(2), .. }) && err.seq == 3,
            "{err:?}"
        );
        // Items after the return are never flown.
        let after = vec![
            wp(0.0, 10.0, 10.0),
            MissionItem::ReturnToLaunch,
            wp(90.0, 0.0, 10.0),
        ];
        assert_eq!(check(after, &f, NO_LIMITS, &[]), Ok(()));
    }
}
