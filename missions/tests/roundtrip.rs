//! Plans generated at random, written as `.plan` and as WPL and read back: the same plan.

mod common;

use common::assert_same;
use missions::{
    Altitude, Fence, FenceRegion, FenceShape, GlobalPosition, LatLon, Mission, MissionItem,
    PayloadCommand, Plan, Waypoint, plan_file, read_text, wpl,
};
use proptest::prelude::*;

/// Everything happens within about 1 km of this point, inside a 5 km inclusion fence.
const BASE: LatLon = LatLon {
    lat_deg: 47.397742,
    lon_deg: 8.545594,
};
const SPAN_DEG: f64 = 0.01;

fn lat_lon() -> impl Strategy<Value = (f64, f64)> {
    (-SPAN_DEG..SPAN_DEG, -SPAN_DEG..SPAN_DEG)
        .prop_map(|(a, b)| (BASE.lat_deg + a, BASE.lon_deg + b))
}

fn altitude() -> impl Strategy<Value = Altitude> {
    prop_oneof![
        (1.0..500.0).prop_map(Altitude::AboveHome),
        (-500.0..5_000.0).prop_map(Altitude::Amsl),
    ]
}

fn position() -> impl Strategy<Value = GlobalPosition> {
    (lat_lon(), altitude()).prop_map(|((lat_deg, lon_deg), alt)| GlobalPosition {
        lat_deg,
        lon_deg,
        alt,
    })
}

fn yaw() -> impl Strategy<Value = Option<f64>> {
    prop::option::of(-360.0..360.0)
}

/// An item of a mission of `count` items (a jump goes anywhere but to itself: fixed after).
fn item(count: usize) -> impl Strategy<Value = MissionItem> {
    let param = prop_oneof![Just(f64::NAN), -1e6..1e6, Just(0.0), Just(-1.0)];
    prop_oneof![
        (
            position(),
            0.0..3600.0,
            prop::option::of(0.1..1000.0),
            yaw()
        )
            .prop_map(|(position, hold_s, acceptance_radius_m, yaw_deg)| {
                MissionItem::Waypoint(Waypoint {
                    position,
                    hold_s,
                    acceptance_radius_m,
                    yaw_deg,
                })
            }),
        ((1.0..100.0), prop::option::of(lat_lon()), yaw()).prop_map(|(h, lat_lon_deg, yaw_deg)| {
            MissionItem::Takeoff {
                alt: Altitude::AboveHome(h),
                lat_lon_deg,
                yaw_deg,
            }
        }),
        (position(), 0.0..86_400.0, yaw()).prop_map(|(position, time_s, yaw_deg)| {
            MissionItem::LoiterTime {
                position,
                time_s,
                yaw_deg,
            }
        }),
        (prop::option::of(lat_lon()), yaw()).prop_map(|(lat_lon_deg, yaw_deg)| MissionItem::Land {
            lat_lon_deg,
            yaw_deg
        }),
        Just(MissionItem::ReturnToLaunch),
        prop::option::of(0.0..50.0).prop_map(|speed_mps| MissionItem::ChangeSpeed { speed_mps }),
        (0..count as u16, -1..100i32)
            .prop_map(|(target, repeat)| MissionItem::Jump { target, repeat }),
        (0.0..86_400.0).prop_map(|time_s| MissionItem::Delay { time_s }),
        (
            prop::sample::select(PayloadCommand::ALL.to_vec()),
            prop::array::uniform7(param)
        )
            .prop_map(|(command, params)| MissionItem::Payload { command, params }),
    ]
}

fn items() -> impl Strategy<Value = Vec<MissionItem>> {
    (1..25usize)
        .prop_flat_map(|n| prop::collection::vec(item(n), n))
        .prop_map(|mut items| {
            let n = items.len();
            for (i, item) in items.iter_mut().enumerate() {
                if let MissionItem::Jump { target, .. } = item
                    && *target as usize == i
                {
                    if n == 1 {
                        *item = MissionItem::ReturnToLaunch;
                    } else {
                        *target = ((i + 1) % n) as u16;
                    }
                }
            }
            items
        })
}

/// A regular `n`-gon of `radius_deg` around `center`.
fn polygon(center: LatLon, radius_deg: f64, n: usize, phase: f64) -> Vec<LatLon> {
    (0..n)
        .map(|k| {
            let a = phase + k as f64 * std::f64::consts::TAU / n as f64;
            LatLon {
                lat_deg: center.lat_deg + radius_deg * a.cos(),
                lon_deg: center.lon_deg + radius_deg * a.sin(),
            }
        })
        .collect()
}

/// An inclusion around everything, and exclusions well away from it (polygons first, as a
/// `.plan` keeps them).
fn fence() -> impl Strategy<Value = Fence> {
    let away = |k: usize| LatLon {
        lat_deg: BASE.lat_deg + 0.2 + 0.05 * k as f64,
        lon_deg: BASE.lon_deg,
    };
    (
        prop::bool::ANY,
        3..12usize,
        0.0..1.0,
        prop::collection::vec((3..8usize, 0.001..0.01), 0..3),
        prop::collection::vec(1.0..2_000.0, 0..3),
    )
        .prop_map(move |(with_inclusion, n, phase, polygons, circles)| {
            let mut regions = Vec::new();
            if with_inclusion {
                regions.push(FenceRegion {
                    inclusion: true,
                    shape: FenceShape::Polygon(polygon(BASE, 0.05, n, phase)),
                });
            }
            for (k, (n, r)) in polygons.into_iter().enumerate() {
                regions.push(FenceRegion {
                    inclusion: false,
                    shape: FenceShape::Polygon(polygon(away(k), r, n, phase)),
                });
            }
            for (k, radius_m) in circles.into_iter().enumerate() {
                regions.push(FenceRegion {
                    inclusion: false,
                    shape: FenceShape::Circle {
                        center: away(10 + k),
                        radius_m,
                    },
                });
            }
            Fence { regions }
        })
}

fn plan() -> impl Strategy<Value = Plan> {
    let rally = prop::collection::vec(
        (lat_lon(), 1.0..200.0).prop_map(|((lat_deg, lon_deg), h)| GlobalPosition {
            lat_deg,
            lon_deg,
            alt: Altitude::AboveHome(h),
        }),
        0..4,
    );
    let home = prop::option::of((lat_lon(), -100.0..3_000.0).prop_map(
        |((lat_deg, lon_deg), a)| GlobalPosition {
            lat_deg,
            lon_deg,
            alt: Altitude::Amsl(a),
        },
    ));
    (items(), fence(), rally, home).prop_map(|(items, fence, rally, planned_home)| Plan {
        mission: Mission { items },
        fence,
        rally,
        planned_home,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn a_plan_written_as_a_plan_file_reads_back_the_same(plan in plan()) {
        let text = plan_file::write_plan(&plan).unwrap();
        let (back, _) = read_text(&text, "generated.plan").map_err(|e| TestCaseError::fail(e.to_string()))?;
        assert_same(&back, &plan, &text);
    }

    #[test]
    fn a_plan_written_as_wpl_reads_back_its_mission_and_home(plan in plan()) {
        let plan = Plan { fence: Fence::default(), rally: Vec::new(), ..plan };
        let text = wpl::write(&plan);
        let (back, _) = read_text(&text, "generated.waypoints").map_err(|e| TestCaseError::fail(e.to_string()))?;
        assert_same(&back, &plan, &text);
    }
}
