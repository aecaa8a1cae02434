//! What a plan asks to be flown, as `fly` judges it: the planned path (the straight segments
//! between consecutive position items, in the plant's NED frame from home on the ground)
//! and the simulated time the plan needs.

use airframe::frames::Geodetic;
use autopilot::navigator::NavigatorParams;
use missions::{GlobalPosition, Mission, MissionItem};
use nalgebra::Vector3;

/// Simulated time allowed beyond what the plan needs at cruise speed: arming, the
/// estimator's alignment, corners and the landing's last metre, s.
const MARGIN_S: f64 = 120.0;
/// The plan's own time is stretched by this much for braking, corners and wind.
const STRETCH: f64 = 1.5;

/// A position item's place in the flattened mission, and where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedPoint {
    pub seq: u16,
    /// Plant NED from home on the ground, m.
    pub ned_m: Vector3<f64>,
}

fn ned(home: &Geodetic, lat_deg: f64, lon_deg: f64, alt_amsl_m: f64) -> Vector3<f64> {
    home.ned_to(&Geodetic {
        lat_deg,
        lon_deg,
        alt_amsl_m,
    })
}

/// Where `p` is, NED from `home`, m.
pub fn at(home: &Geodetic, p: &GlobalPosition) -> Vector3<f64> {
    ned(home, p.lat_deg, p.lon_deg, p.alt.amsl_m(home.alt_amsl_m))
}

/// The items of `mission` in the order they are flown: DO_JUMPs taken their repeat count
/// of times (one that repeats for ever, once), capped at a length no plan needs.
pub fn flown_order(mission: &Mission) -> Vec<usize> {
    const MAX_FLOWN: usize = 100_000;
    let items = &mission.items;
    let mut left: Vec<i32> = items
        .iter()
        .map(|i| match i {
            MissionItem::Jump { repeat, .. } if *repeat < 0 => 1,
            MissionItem::Jump { repeat, .. } => *repeat,
            _ => 0,
        })
        .collect();
    let mut order = Vec::new();
    let mut k = 0;
    while k < items.len() && order.len() < MAX_FLOWN {
        order.push(k);
        match items[k] {
            MissionItem::Jump { target, .. } if left[k] > 0 && (target as usize) < items.len() => {
                left[k] -= 1;
                k = target as usize;
            }
            _ => k += 1,
        }
    }
    order
}

/// The position items of `mission` as they are flown (jumps taken), each where the vehicle
/// is to be. A takeoff without a horizontal target climbs above where the vehicle was (the
/// point before it, or home); a landing without one comes down there.
pub fn planned_points(mission: &Mission, home: &Geodetic) -> Vec<PlannedPoint> {
    let mut points: Vec<PlannedPoint> = Vec::new();
    let mut here = Vector3::zeros();
    for k in flown_order(mission) {
        if let Some(ned_m) = position_of(&mission.items[k], &here, home) {
            here = ned_m;
            points.push(PlannedPoint {
                seq: k as u16,
                ned_m,
            });
        }
    }
    points
}

/// Where a position item puts the vehicle, coming from `here` (`None` for other items).
fn position_of(item: &MissionItem, here: &Vector3<f64>, home: &Geodetic) -> Option<Vector3<f64>> {
    Some(match item {
        MissionItem::Waypoint(w) => at(home, &w.position),
        MissionItem::LoiterTime { position, .. } => at(home, position),
        MissionItem::Takeoff {
            alt, lat_lon_deg, ..
        } => {
            let up_m = alt.amsl_m(home.alt_amsl_m) - home.alt_amsl_m;
            match lat_lon_deg {
                Some((lat, lon)) => ned(home, *lat, *lon, home.alt_amsl_m + up_m),
                None => Vector3::new(here.x, here.y, -up_m),
            }
        }
        MissionItem::Land { lat_lon_deg, .. } => match lat_lon_deg {
            Some((lat, lon)) => ned(home, *lat, *lon, home.alt_amsl_m),
            None => Vector3::new(here.x, here.y, 0.0),
        },
        _ => return None,
    })
}

/// The path `fly` judges the truth against: from home on the ground, through every position
/// item as flown.
pub fn planned_path(points: &[PlannedPoint]) -> Vec<Vector3<f64>> {
    std::iter::once(Vector3::zeros())
        .chain(points.iter().map(|p| p.ned_m))
        .collect()
}

/// Whether the mission ends the flight itself: its last item that does something is a
/// landing or a return.
pub fn ends_in_landing(mission: &Mission) -> bool {
    mission
        .items
        .iter()
        .rev()
        .find(|i| i.is_nav() || matches!(i, MissionItem::Jump { .. }))
        .is_some_and(|i| matches!(i, MissionItem::Land { .. } | MissionItem::ReturnToLaunch))
}

/// The simulated time the plan needs, s: its legs at cruise speed (DO_CHANGE_SPEED taken),
/// its climbs and descents at the automatic rates, its holds, loiters and delays, each as
/// often as it is flown (DO_JUMP loops taken), a return home and a landing, stretched and
/// with a margin.
pub fn time_needed_s(mission: &Mission, home: &Geodetic, nav: &NavigatorParams) -> f64 {
    let mut speed = nav.mpc_xy_cruise;
    let mut t = 0.0;
    let mut from = Vector3::zeros();
    for k in flown_order(mission) {
        let item = &mission.items[k];
        match item {
            MissionItem::ChangeSpeed { speed_mps } => {
                speed = speed_mps.filter(|s| *s > 0.0).unwrap_or(nav.mpc_xy_cruise);
            }
            MissionItem::Delay { time_s } => t += time_s,
            MissionItem::LoiterTime { time_s, .. } => t += time_s,
            MissionItem::Waypoint(w) => t += w.hold_s,
            _ => {}
        }
        if let Some(to) = position_of(item, &from, home) {
            t += leg_s(&from, &to, speed, nav);
            from = to;
        }
    }
    // A plan that does not land where it ends comes home (its own return, or the one `fly`
    // adds): up to the return altitude, home at cruise, down at the landing speed.
    let lands_there = mission
        .items
        .iter()
        .rev()
        .find(|i| i.is_nav())
        .is_some_and(|i| matches!(i, MissionItem::Land { .. }));
    if !lands_there {
        let top = nav.rtl_return_alt.max(-from.z);
        t += (top + from.z) / nav.mpc_z_v_auto_up
            + from.xy().norm() / nav.mpc_xy_cruise
            + top / nav.mpc_land_speed;
    }
    t * STRETCH + MARGIN_S
}

/// A leg's time: horizontal at `speed`, vertical at the climb or descent rate, whichever
/// is longer.
fn leg_s(a: &Vector3<f64>, b: &Vector3<f64>, speed: f64, nav: &NavigatorParams) -> f64 {
    let d = b - a;
    let vertical_rate = if d.z < 0.0 {
        nav.mpc_z_v_auto_up
    } else {
        nav.mpc_z_v_auto_dn
    };
    (d.xy().norm() / speed).max(d.z.abs() / vertical_rate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use missions::{Altitude, Waypoint};

    fn wp(home: &Geodetic, n: f64, e: f64, up: f64) -> MissionItem {
        let g = home.offset_ned(&Vector3::new(n, e, 0.0));
        MissionItem::Waypoint(Waypoint {
            position: GlobalPosition {
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
                alt: Altitude::AboveHome(up),
            },
            hold_s: 0.0,
            acceptance_radius_m: None,
            yaw_deg: None,
        })
    }

    #[test]
    fn the_planned_path_climbs_flies_its_points_and_lands_where_it_says() {
        let home = airframe::frames::DEFAULT_HOME;
        let mission = Mission {
            items: vec![
                MissionItem::Takeoff {
                    alt: Altitude::AboveHome(10.0),
                    lat_lon_deg: None,
                    yaw_deg: None,
                },
                wp(&home, 40.0, 0.0, 10.0),
                MissionItem::ChangeSpeed {
                    speed_mps: Some(2.0),
                },
                wp(&home, 40.0, 40.0, 20.0),
                MissionItem::Land {
                    lat_lon_deg: None,
                    yaw_deg: None,
                },
            ],
        };
        let p = planned_points(&mission, &home);
        let seqs: Vec<u16> = p.iter().map(|p| p.seq).collect();
        assert_eq!(seqs, [0, 1, 3, 4]);
        let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() < 1e-3;
        assert!(close(p[0].ned_m, Vector3::new(0.0, 0.0, -10.0)));
        assert!(close(p[1].ned_m, Vector3::new(40.0, 0.0, -10.0)));
        assert!(close(p[2].ned_m, Vector3::new(40.0, 40.0, -20.0)));
        assert!(close(p[3].ned_m, Vector3::new(40.0, 40.0, 0.0)));
        assert!(ends_in_landing(&mission));
        // Climb 10 m, 40 m at cruise, 40 m at 2 m/s (its 10 m climb is quicker), then 20 m
        // down where it is: no return.
        let nav = NavigatorParams::default();
        let plan_s = 10.0 / nav.mpc_z_v_auto_up
            + 40.0 / nav.mpc_xy_cruise
            + 40.0 / 2.0
            + 20.0 / nav.mpc_z_v_auto_dn;
        let t = time_needed_s(&mission, &home, &nav);
        assert!(
            (t - (plan_s * STRETCH + MARGIN_S)).abs() < 1e-6,
            "{t} vs {plan_s}"
        );
        // Ending in a return instead: home from 40, 40 at 20 m, and down.
        let mut returning = mission.clone();
        *returning.items.last_mut().unwrap() = MissionItem::ReturnToLaunch;
        let back_s = (40f64 * 40.0 * 2.0).sqrt() / nav.mpc_xy_cruise
            + nav.rtl_return_alt.max(20.0) / nav.mpc_land_speed
            + (nav.rtl_return_alt.max(20.0) - 20.0) / nav.mpc_z_v_auto_up;
        let plan_s = plan_s - 20.0 / nav.mpc_z_v_auto_dn + back_s;
        let t = time_needed_s(&returning, &home, &nav);
        assert!(
            (t - (plan_s * STRETCH + MARGIN_S)).abs() < 1e-6,
            "{t} vs {plan_s}"
        );
    }

    #[test]
    fn a_plan_that_stops_in_the_air_does_not_end_in_a_landing() {
        let home = airframe::frames::DEFAULT_HOME;
        let mut mission = Mission {
            items: vec![wp(&home, 10.0, 0.0, 10.0)],
        };
        assert!(!ends_in_landing(&mission));
        mission.items.push(MissionItem::ReturnToLaunch);
        mission
            .items
            .push(MissionItem::ChangeSpeed { speed_mps: None });
        assert!(ends_in_landing(&mission), "a DO item after the return");
    }
}
