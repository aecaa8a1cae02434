//! The geofence watch, as PX4's navigator keeps it (`Navigator::geofence_breach_check`): the
//! vehicle's estimated position (GF_SOURCE 0: never the GPS fix alone, never the truth) is
//! checked at 5 Hz against the uploaded fence, GF_MAX_HOR_DIST from home and GF_MAX_VER_DIST
//! above home. PX4 clears a breach at the first check back inside; here it clears after a
//! second inside ([`CLEAR_AFTER_US`]), so an estimate wandering on the boundary does not
//! switch the failsafe on and off. The present position is checked, not a predicted one
//! (PX4's GF_PREDICT, off by default, experimental there).

use airframe::frames::Geodetic;
use missions::{Fence, LatLon};

use super::params::{CommanderParams, FailsafeAction};

/// PX4's GEOFENCE_CHECK_INTERVAL_US: the fence is checked this often, µs of simulated time.
pub const CHECK_PERIOD_US: u64 = 200_000;
/// A breach clears once the vehicle has been back inside this long, µs.
pub const CLEAR_AFTER_US: u64 = 1_000_000;

/// The horizontal and vertical limits around home (0: no limit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenceLimits {
    /// GF_MAX_HOR_DIST, m.
    pub max_hor_m: f64,
    /// GF_MAX_VER_DIST, m.
    pub max_ver_m: f64,
}

impl FenceLimits {
    /// The limits `p` sets.
    pub fn of(p: &CommanderParams) -> FenceLimits {
        FenceLimits {
            max_hor_m: p.gf_max_hor_dist,
            max_ver_m: p.gf_max_ver_dist,
        }
    }

    /// Whether either limit is set.
    pub fn any(&self) -> bool {
        self.max_hor_m > 0.0 || self.max_ver_m > 0.0
    }
}

/// What a position breaches.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Breach {
    /// Outside every inclusion, or inside an exclusion.
    #[error("outside the geofence")]
    Fence,
    #[error("{distance_m:.1} m from home, beyond GF_MAX_HOR_DIST ({max_m} m)")]
    TooFar { distance_m: f64, max_m: f64 },
    #[error("{height_m:.1} m above home, above GF_MAX_VER_DIST ({max_m} m)")]
    TooHigh { height_m: f64, max_m: f64 },
}

/// What `pos` breaches, if anything: the fence first, then the limits around `home` (which
/// need a home; without one they are not judged, as in PX4). `alt_amsl_m` NaN: the
/// altitude is not judged (a point on the ground, wherever that is).
pub fn breach_at(
    pos: &Geodetic,
    home: Option<&Geodetic>,
    fence: &Fence,
    limits: FenceLimits,
) -> Option<Breach> {
    let here = LatLon {
        lat_deg: pos.lat_deg,
        lon_deg: pos.lon_deg,
    };
    if !fence.allows(&here) {
        return Some(Breach::Fence);
    }
    let home = home?;
    // PX4 counts a point exactly at the limit as outside (inside is `distance < max`).
    if limits.max_hor_m > 0.0 {
        let at_home_alt = Geodetic {
            alt_amsl_m: home.alt_amsl_m,
            ..*pos
        };
        let distance_m = home.ned_to(&at_home_alt).xy().norm();
        if distance_m >= limits.max_hor_m {
            return Some(Breach::TooFar {
                distance_m,
                max_m: limits.max_hor_m,
            });
        }
    }
    let height_m = pos.alt_amsl_m - home.alt_amsl_m;
    if limits.max_ver_m > 0.0 && height_m >= limits.max_ver_m {
        return Some(Breach::TooHigh {
            height_m,
            max_m: limits.max_ver_m,
        });
    }
    None
}

/// A change in the watch's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeofenceChange {
    Breached(Breach),
    /// Back inside for [`CLEAR_AFTER_US`].
    Cleared,
}

/// The geofence watch: when it checked last and what it found.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeofenceMonitor {
    next_check_us: u64,
    breach: Option<Breach>,
    /// When the vehicle was first seen back inside during a breach, µs.
    inside_since_us: Option<u64>,
}

impl GeofenceMonitor {
    /// The breach in force, if any.
    pub fn breach(&self) -> Option<Breach> {
        self.breach
    }

    /// One frame at `time_us`: `position` gives the estimated position (`None` while there
    /// is no valid one: nothing is judged, the verdict stands), asked for only when a check
    /// is due (every [`CHECK_PERIOD_US`]). GF_ACTION 0 watches nothing.
    pub fn update(
        &mut self,
        time_us: u64,
        position: impl FnOnce() -> Option<Geodetic>,
        home: Option<&Geodetic>,
        fence: &Fence,
        p: &CommanderParams,
    ) -> Option<GeofenceChange> {
        if FailsafeAction::from_gf_action(p.gf_action).is_none() {
            self.inside_since_us = None;
            return self.breach.take().map(|_| GeofenceChange::Cleared);
        }
        if time_us < self.next_check_us {
            return None;
        }
        self.next_check_us = time_us + CHECK_PERIOD_US;
        let position = position()?;
        match breach_at(&position, home, fence, FenceLimits::of(p)) {
            Some(b) => {
                self.inside_since_us = None;
                if self.breach.is_none() {
                    self.breach = Some(b);
                    return Some(GeofenceChange::Breached(b));
                }
                None
            }
            None if self.breach.is_some() => {
                let since = *self.inside_since_us.get_or_insert(time_us);
                if time_us - since >= CLEAR_AFTER_US {
                    self.breach = None;
                    self.inside_since_us = None;
                    return Some(GeofenceChange::Cleared);
                }
                None
            }
            None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use airframe::frames::DEFAULT_HOME;
    use missions::{FenceRegion, FenceShape};
    use nalgebra::Vector3;

    fn at(north_m: f64, east_m: f64, up_m: f64) -> Geodetic {
        DEFAULT_HOME.offset_ned(&Vector3::new(north_m, east_m, -up_m))
    }

    fn circle(radius_m: f64) -> Fence {
        let c = at(0.0, 0.0, 0.0);
        Fence {
            regions: vec![FenceRegion {
                inclusion: true,
                shape: FenceShape::Circle {
                    center: LatLon {
                        lat_deg: c.lat_deg,
                        lon_deg: c.lon_deg,
                    },
                    radius_m,
                },
            }],
        }
    }

    #[test]
    fn a_position_breaches_the_fence_then_the_limits() {
        let home = at(0.0, 0.0, 0.0);
        let limits = FenceLimits {
            max_hor_m: 40.0,
            max_ver_m: 30.0,
        };
        let fence = circle(50.0);
        let b = |n, e, up| breach_at(&at(n, e, up), Some(&home), &fence, limits);
        assert_eq!(b(10.0, 10.0, 10.0), None);
        assert_eq!(b(0.0, 55.0, 10.0), Some(Breach::Fence));
        assert!(
            matches!(b(0.0, 45.0, 10.0), Some(Breach::TooFar { distance_m, .. })
            if (distance_m - 45.0).abs() < 0.01)
        );
        assert!(
            matches!(b(0.0, 0.0, 31.0), Some(Breach::TooHigh { height_m, .. })
            if (height_m - 31.0).abs() < 1e-6)
        );
        // Exactly at the limit is outside, as in PX4.
        assert!(b(0.0, 0.0, 30.0).is_some());
        // Without a home only the fence is judged; without limits only the fence.
        assert_eq!(breach_at(&at(0.0, 45.0, 40.0), None, &fence, limits), None);
        let none = FenceLimits {
            max_hor_m: 0.0,
            max_ver_m: 0.0,
        };
        assert_eq!(
            breach_at(&at(0.0, 45.0, 400.0), Some(&home), &fence, none),
            None
        );
        assert_eq!(
            Breach::TooFar {
                distance_m: 45.04,
                max_m: 40.0
            }
            .to_string(),
            "45.0 m from home, beyond GF_MAX_HOR_DIST (40 m)"
        );
    }

    #[test]
    fn the_watch_checks_at_5_hz_and_clears_after_a_second_inside() {
        let home = at(0.0, 0.0, 0.0);
        let fence = circle(20.0);
        let p = CommanderParams::default();
        let mut m = GeofenceMonitor::default();
        let run = |m: &mut GeofenceMonitor, from_us: u64, to_us: u64, east_m: f64| {
            let mut changes = Vec::new();
            for t in (from_us..to_us).step_by(4000) {
                let pos = at(0.0, east_m, 5.0);
                if let Some(c) = m.update(t, || Some(pos), Some(&home), &fence, &p) {
                    changes.push((t, c));
                }
            }
            changes
        };
        assert!(run(&mut m, 0, 1_000_000, 10.0).is_empty());
        // Outside from 1 s on: found at the next 5 Hz check.
        let found = run(&mut m, 1_000_000, 2_000_000, 25.0);
        assert_eq!(
            found,
            [(1_000_000, GeofenceChange::Breached(Breach::Fence))]
        );
        // Back inside at 2 s: cleared a second later, not before.
        let back = run(&mut m, 2_000_000, 4_000_000, 15.0);
        assert_eq!(back, [(3_000_000, GeofenceChange::Cleared)]);
        // A dip inside shorter than a second clears nothing.
        assert!(!run(&mut m, 4_000_000, 4_200_000, 25.0).is_empty());
        assert!(run(&mut m, 4_200_000, 4_800_000, 15.0).is_empty());
        assert!(run(&mut m, 4_800_000, 6_000_000, 25.0).is_empty());
        assert!(m.breach().is_some());
        // No position: the verdict stands.
        assert_eq!(m.update(7_000_000, || None, Some(&home), &fence, &p), None);
        assert!(m.breach().is_some());
        // GF_ACTION 0 watches nothing and clears what stood.
        let off = CommanderParams { gf_action: 0, ..p };
        let pos = at(0.0, 25.0, 5.0);
        assert_eq!(
            m.update(7_200_000, || Some(pos), Some(&home), &fence, &off),
            Some(GeofenceChange::Cleared)
        );
        assert_eq!(
            m.update(7_400_000, || Some(pos), Some(&home), &fence, &off),
            None
        );
    }
}
