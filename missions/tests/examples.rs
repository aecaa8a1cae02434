//! The example plans in `missions/examples/`: each valid around PX4 SITL's Zurich field, each
//! what its name says, each short.

mod common;

use std::collections::HashMap;

use common::{HOME, examples, ne, read_ok};
use missions::{Altitude, FenceShape, LatLon, MissionItem, Plan};
use serde_json::Value;

/// PX4's defaults the estimate flies at: MPC_XY_CRUISE (the brief's 5 m/s), MPC_TKO_SPEED,
/// MPC_LAND_SPEED.
const CRUISE_MPS: f64 = 5.0;
const CLIMB_MPS: f64 = 1.5;
const LAND_MPS: f64 = 0.7;

fn height(alt: &Altitude) -> f64 {
    alt.amsl_m(488.0) - 488.0
}

/// Where the vehicle goes, in order (north, east, height above home, m), and how long that
/// takes, s: straight legs at the cruise speed, climbs and descents at PX4's rates, holds
/// and loiters whole, jumps taken as often as they say.
fn flight(plan: &Plan) -> (Vec<(f64, f64, f64)>, f64) {
    let items = &plan.mission.items;
    let mut at = (0.0, 0.0, 0.0);
    let mut path = vec![at];
    let mut t = 0.0;
    let mut speed = CRUISE_MPS;
    let mut go = |to: (f64, f64, f64), speed: f64, t: &mut f64, at: &mut (f64, f64, f64)| {
        let climb = to.2 - at.2;
        *t += (to.0 - at.0).hypot(to.1 - at.1) / speed
            + if climb > 0.0 {
                climb / CLIMB_MPS
            } else {
                -climb / LAND_MPS
            };
        *at = to;
        path.push(to);
    };
    let mut left: HashMap<usize, i32> = HashMap::new();
    let mut i = 0;
    while let Some(item) = items.get(i) {
        i += 1;
        match *item {
            MissionItem::Takeoff {
                alt, lat_lon_deg, ..
            } => {
                let (n, e) = lat_lon_deg.map_or((at.0, at.1), |(la, lo)| ne(la, lo));
                go((n, e, height(&alt)), speed, &mut t, &mut at);
            }
            MissionItem::Waypoint(w) => {
                let (n, e) = ne(w.position.lat_deg, w.position.lon_deg);
                go((n, e, height(&w.position.alt)), speed, &mut t, &mut at);
                t += w.hold_s;
            }
            MissionItem::LoiterTime {
                position, time_s, ..
            } => {
                let (n, e) = ne(position.lat_deg, position.lon_deg);
                go((n, e, height(&position.alt)), speed, &mut t, &mut at);
                t += time_s;
            }
            MissionItem::Land { lat_lon_deg, .. } => {
                let (n, e) = lat_lon_deg.map_or((at.0, at.1), |(la, lo)| ne(la, lo));
                go((n, e, at.2), speed, &mut t, &mut at);
                go((n, e, 0.0), speed, &mut t, &mut at);
                break;
            }
            MissionItem::ReturnToLaunch => {
                go((0.0, 0.0, at.2), speed, &mut t, &mut at);
                go((0.0, 0.0, 0.0), speed, &mut t, &mut at);
                break;
            }
            MissionItem::ChangeSpeed { speed_mps } => speed = speed_mps.unwrap_or(CRUISE_MPS),
            MissionItem::Jump { target, repeat } => {
                let n = left.entry(i - 1).or_insert(repeat);
                if *n > 0 {
                    *n -= 1;
                    i = target as usize;
                }
            }
            MissionItem::Delay { time_s } => t += time_s,
            MissionItem::Payload { .. } => {}
        }
    }
    (path, t)
}

#[test]
fn every_example_is_valid_short_and_ends_on_the_ground() {
    let all = examples();
    let names: Vec<&str> = all.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "delivery.plan",
            "fenced.plan",
            "figure_eight.plan",
            "identify.plan",
            "square.plan",
            "survey.plan"
        ]
    );
    for (name, text) in &all {
        let (plan, warnings) = read_ok(text, name);
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
        let home = plan.planned_home.expect("a planned home");
        assert_eq!(
            (home.lat_deg, home.lon_deg),
            (HOME.lat_deg, HOME.lon_deg),
            "{name}"
        );
        assert_eq!(home.alt, Altitude::Amsl(488.0), "{name}");
        let (path, t) = flight(&plan);
        println!("{name}: {} legs, {t:.0} s", path.len() - 1);
        assert!(t <= 120.0, "{name}: {t:.0} s at {CRUISE_MPS} m/s");
        assert_eq!(
            path.last().map(|p| p.2),
            Some(0.0),
            "{name}: ends on the ground"
        );
        assert!(
            matches!(
                plan.mission.items.first(),
                Some(MissionItem::Takeoff { .. })
            ),
            "{name}: starts with a takeoff"
        );
    }
}

fn plan_of(name: &str) -> (Plan, Value) {
    let text = examples()
        .into_iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t)
        .unwrap();
    (read_ok(&text, name).0, serde_json::from_str(&text).unwrap())
}

#[test]
fn the_square_has_40_m_sides_and_returns() {
    let (plan, _) = plan_of("square.plan");
    let (path, _) = flight(&plan);
    // Home, up, the four corners (the last back over home), back down.
    let corners = &path[2..6];
    for (i, w) in corners.windows(2).enumerate() {
        let side = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        assert!((side - 40.0).abs() < 0.02, "side {i}: {side} m");
    }
    assert!((path[1].0 - path[5].0).hypot(path[1].1 - path[5].1) < 0.01);
    assert_eq!(
        plan.mission.items.last(),
        Some(&MissionItem::ReturnToLaunch)
    );
}

#[test]
fn the_survey_is_a_survey_item_with_its_generated_transects() {
    let (plan, json) = plan_of("survey.plan");
    let items = json["mission"]["items"].as_array().unwrap();
    let survey = items.iter().find(|i| i["type"] == "ComplexItem").unwrap();
    assert_eq!(survey["complexItemType"], "survey");
    let generated = survey["TransectStyleComplexItem"]["Items"]
        .as_array()
        .unwrap();
    // Takeoff, the generated items, RTL.
    assert_eq!(plan.mission.items.len(), generated.len() + 2);
    let (path, _) = flight(&plan);
    // Three 60 m transects, 15 m apart, alternating direction.
    let legs: Vec<(f64, f64)> = path
        .windows(2)
        .map(|w| (w[1].0 - w[0].0, w[1].1 - w[0].1))
        .collect();
    let transects: Vec<f64> = legs
        .iter()
        .filter(|l| (l.0.abs() - 60.0).abs() < 0.1 && l.1 == 0.0)
        .map(|l| l.0)
        .collect();
    assert_eq!(transects.len(), 3, "{legs:?}");
    assert!(transects[0] > 0.0 && transects[1] < 0.0 && transects[2] > 0.0);
    assert_eq!(
        plan.mission.items.last(),
        Some(&MissionItem::ReturnToLaunch)
    );
}

#[test]
fn the_figure_eight_crosses_itself_and_flies_twice() {
    let (plan, _) = plan_of("figure_eight.plan");
    let jump = plan.mission.items.iter().find_map(|i| match i {
        MissionItem::Jump { target, repeat } => Some((*target, *repeat)),
        _ => None,
    });
    assert_eq!(
        jump,
        Some((2, 1)),
        "back to the first loop point, once more"
    );
    let (path, _) = flight(&plan);
    // East of the crossing on one loop, west on the other, on each lap.
    let east = path.iter().filter(|p| p.1 > 20.0).count();
    let west = path.iter().filter(|p| p.1 < -20.0).count();
    assert_eq!((east, west), (4, 4), "{path:?}");
}

#[test]
fn the_delivery_flies_out_200_m_loiters_10_s_and_lands_there() {
    let (plan, _) = plan_of("delivery.plan");
    let items = &plan.mission.items;
    let MissionItem::LoiterTime {
        position, time_s, ..
    } = items[1]
    else {
        panic!("{:?}", items[1])
    };
    assert_eq!(time_s, 10.0);
    let (n, e) = ne(position.lat_deg, position.lon_deg);
    // Within the 1.5 cm a tangent plane at sea level and one at the field's 488 m differ by.
    assert!((n.hypot(e) - 200.0).abs() < 0.05, "{n} {e}");
    assert_eq!(
        items[2],
        MissionItem::Land {
            lat_lon_deg: Some((position.lat_deg, position.lon_deg)),
            yaw_deg: None
        }
    );
}

#[test]
fn the_fenced_plan_flies_around_its_exclusion_inside_its_inclusion() {
    let (plan, _) = plan_of("fenced.plan");
    let regions = &plan.fence.regions;
    assert!(matches!(&regions[0], r if r.inclusion && matches!(r.shape, FenceShape::Polygon(_))));
    assert!(
        matches!(&regions[1], r if !r.inclusion && matches!(r.shape, FenceShape::Circle { .. }))
    );
    assert_eq!(plan.rally.len(), 1);
    assert_eq!(
        plan.mission.items.last(),
        Some(&MissionItem::ReturnToLaunch)
    );
    // Every metre of every leg, the return home included, is allowed: not only the
    // waypoints, which is all the validation checks.
    let (path, _) = flight(&plan);
    let to_lat_lon = |n: f64, e: f64| {
        let g = airframe::frames::DEFAULT_HOME.offset_ned(&nalgebra::Vector3::new(n, e, 0.0));
        LatLon {
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
        }
    };
    let mut closest = f64::INFINITY;
    let FenceShape::Circle { center, radius_m } = regions[1].shape else {
        unreachable!()
    };
    for w in path.windows(2) {
        let steps = ((w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let f = k as f64 / steps as f64;
            let p = to_lat_lon(
                w[0].0 + f * (w[1].0 - w[0].0),
                w[0].1 + f * (w[1].1 - w[0].1),
            );
            assert!(plan.fence.allows(&p), "{p:?} on the leg {w:?}");
            let (n, e) = center.ne_from(&p);
            closest = closest.min(n.hypot(e) - radius_m);
        }
    }
    // Around it with room to spare, not merely outside.
    assert!(closest > 10.0, "{closest:.1} m from the exclusion");
    let rally = plan.rally[0];
    assert!(plan.fence.allows(&LatLon {
        lat_deg: rally.lat_deg,
        lon_deg: rally.lon_deg
    }));
}
