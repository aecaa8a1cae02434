//! `.plan` and `QGC WPL 110` files: the golden files read as QGroundControl and MAVProxy mean
//! them, every format written and read back unchanged, and every refusal located.

mod common;

use common::{HOME, assert_same, data, examples, ne, read_ok};
use missions::{
    Altitude, FenceShape, GlobalPosition, MissionItem, PayloadCommand, Plan, plan_file, read_text,
    wpl,
};
use serde_json::Value;

fn near(got: (f64, f64), want: (f64, f64), what: &str) {
    let d = (got.0 - want.0).hypot(got.1 - want.1);
    assert!(d < 0.01, "{what}: {got:?}, expected {want:?} ({d} m off)");
}

fn position_of(item: &MissionItem) -> (f64, f64) {
    match item {
        MissionItem::Waypoint(w) => ne(w.position.lat_deg, w.position.lon_deg),
        MissionItem::LoiterTime { position, .. } => ne(position.lat_deg, position.lon_deg),
        other => panic!("no position: {other:?}"),
    }
}

#[test]
fn the_survey_and_the_corridor_are_flown_through_their_generated_items() {
    let (plan, warnings) = read_ok(&data("survey_fence_rally.plan"), "survey_fence_rally.plan");
    assert!(warnings.is_empty(), "{warnings:?}");
    let items = &plan.mission.items;
    // Takeoff, a waypoint, the survey's 8 items, the corridor's 4, loiter, speed, jump, RTL.
    assert_eq!(items.len(), 18);
    assert_eq!(
        items[0],
        MissionItem::Takeoff {
            alt: Altitude::AboveHome(12.0),
            lat_lon_deg: Some((HOME.lat_deg, HOME.lon_deg)),
            yaw_deg: None
        }
    );
    let MissionItem::Waypoint(w) = items[1] else {
        panic!("{:?}", items[1])
    };
    assert_eq!((w.hold_s, w.position.alt), (2.0, Altitude::AboveHome(12.0)));
    near(position_of(&items[1]), (10.0, -30.0), "the waypoint");
    // The survey: three north-south transects 15 m apart, the camera triggering every 10 m
    // from the first transect's start to the end.
    let survey: Vec<(f64, f64)> = [2, 4, 5, 6, 7, 8].map(|i| position_of(&items[i])).into();
    let transects = [
        (20.0, -15.0),
        (80.0, -15.0),
        (80.0, 0.0),
        (20.0, 0.0),
        (20.0, 15.0),
        (80.0, 15.0),
    ];
    for (i, (got, want)) in survey.iter().zip(transects).enumerate() {
        near(*got, want, &format!("survey point {i}"));
    }
    let trigger = |i: usize| match items[i] {
        MissionItem::Payload {
            command: PayloadCommand::SetCamTriggDist,
            params,
        } => params[0],
        ref other => panic!("{other:?}"),
    };
    assert_eq!((trigger(3), trigger(9)), (10.0, 0.0));
    // The corridor: two transects 10 m apart at 20 m.
    for (i, want) in [(50.0, 35.0), (90.0, 35.0), (90.0, 45.0), (50.0, 45.0)]
        .into_iter()
        .enumerate()
    {
        near(
            position_of(&items[10 + i]),
            want,
            &format!("corridor point {i}"),
        );
    }
    assert!(
        matches!(items[12], MissionItem::Waypoint(w) if w.position.alt == Altitude::AboveHome(20.0))
    );
    // Frame 0 is above sea level; QGC's `Altitude` says the same number and is not read.
    let MissionItem::LoiterTime {
        position,
        time_s,
        yaw_deg,
    } = items[14]
    else {
        panic!("{:?}", items[14])
    };
    assert_eq!(
        (position.alt, time_s, yaw_deg),
        (Altitude::Amsl(503.0), 5.0, Some(90.0))
    );
    assert_eq!(
        items[15],
        MissionItem::ChangeSpeed {
            speed_mps: Some(3.0)
        }
    );
    // doJumpId 2 is the waypoint, index 1, past the complex items' numbers.
    assert_eq!(
        items[16],
        MissionItem::Jump {
            target: 1,
            repeat: 1
        }
    );
    assert_eq!(items[17], MissionItem::ReturnToLaunch);

    let regions = &plan.fence.regions;
    assert_eq!(regions.len(), 2);
    assert!(
        regions[0].inclusion && matches!(&regions[0].shape, FenceShape::Polygon(v) if v.len() == 4)
    );
    let FenceShape::Circle { center, radius_m } = regions[1].shape else {
        panic!("{:?}", regions[1])
    };
    assert!(!regions[1].inclusion);
    assert_eq!(radius_m, 12.5);
    near(
        ne(center.lat_deg, center.lon_deg),
        (-30.0, 70.0),
        "the exclusion's centre",
    );
    let rally: Vec<Altitude> = plan.rally.iter().map(|p| p.alt).collect();
    assert_eq!(
        rally,
        [Altitude::AboveHome(20.0), Altitude::AboveHome(25.0)]
    );
    assert_eq!(
        plan.planned_home,
        Some(GlobalPosition {
            lat_deg: HOME.lat_deg,
            lon_deg: HOME.lon_deg,
            alt: Altitude::Amsl(488.0)
        })
    );
}

#[test]
fn a_mavproxy_wpl_has_home_on_line_0_and_jumps_by_wpl_index() {
    let (plan, warnings) = read_ok(&data("mavproxy.waypoints"), "mavproxy.waypoints");
    assert!(warnings.is_empty(), "{warnings:?}");
    let home = plan.planned_home.expect("line 0");
    assert_eq!(home.alt, Altitude::Amsl(488.0));
    near(ne(home.lat_deg, home.lon_deg), (0.0, 0.0), "home");
    let items = &plan.mission.items;
    assert_eq!(items.len(), 6);
    // MAVProxy's takeoff at 0°, 0° climbs where the vehicle is; its yaw 0 is north, as PX4
    // reads param4 (only NaN leaves the heading to the navigator).
    assert_eq!(
        items[0],
        MissionItem::Takeoff {
            alt: Altitude::AboveHome(15.0),
            lat_lon_deg: None,
            yaw_deg: Some(0.0)
        }
    );
    // Six decimals of a degree, as mavwp writes them: within 6 cm.
    for (i, want) in [(30.0, 0.0), (30.0, 30.0), (0.0, 30.0)]
        .into_iter()
        .enumerate()
    {
        let got = position_of(&items[1 + i]);
        assert!(
            (got.0 - want.0).hypot(got.1 - want.1) < 0.06,
            "{i}: {got:?}"
        );
    }
    // param1 2 is WPL index 2, the first corner: mission item 1.
    assert_eq!(
        items[4],
        MissionItem::Jump {
            target: 1,
            repeat: 2
        }
    );
    assert_eq!(items[5], MissionItem::ReturnToLaunch);
}

#[test]
fn each_file_written_reads_back_the_same_plan() {
    let mut files = vec![
        (
            "survey_fence_rally.plan".to_string(),
            data("survey_fence_rally.plan"),
        ),
        ("mavproxy.waypoints".to_string(), data("mavproxy.waypoints")),
    ];
    files.extend(examples());
    for (name, text) in files {
        let (plan, _) = read_ok(&text, &name);
        let as_plan = plan_file::write_plan(&plan).unwrap();
        let (back, _) = read_ok(&as_plan, &name);
        assert_same(&back, &plan, &format!("{name} as .plan"));
        assert_eq!(
            plan_file::write_plan(&back).unwrap(),
            as_plan,
            "{name}: written twice"
        );
        // A WPL keeps the mission and the home only.
        let (back, _) = read_ok(&wpl::write(&plan), &name);
        let mission_only = Plan {
            fence: Default::default(),
            rally: Vec::new(),
            ..plan.clone()
        };
        assert_same(&back, &mission_only, &format!("{name} as WPL"));
    }
}

#[test]
fn a_written_plan_has_qgcs_shape() {
    let (plan, _) = read_ok(&data("survey_fence_rally.plan"), "survey_fence_rally.plan");
    let text = plan_file::write_plan(&plan).unwrap();
    assert!(
        text.starts_with("{\n    \"fileType\": \"Plan\",\n"),
        "{text:.80}"
    );
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        (&v["version"], &v["mission"]["version"]),
        (&Value::from(1), &Value::from(2))
    );
    assert_eq!(v["mission"]["firmwareType"], 12);
    assert_eq!(
        v["mission"]["plannedHomePosition"],
        serde_json::json!([47.397742, 8.545594, 488])
    );
    let items = v["mission"]["items"].as_array().unwrap();
    assert_eq!(items.len(), 18);
    for (i, item) in items.iter().enumerate() {
        assert_eq!(item["type"], "SimpleItem", "{i}");
        assert_eq!(item["doJumpId"], i + 1, "{i}");
        assert_eq!(item["params"].as_array().unwrap().len(), 7, "{i}");
    }
    // The takeoff: above home in frame 3, yaw unset as null; QGC's editor fields beside.
    assert_eq!(items[0]["frame"], 3);
    assert_eq!(items[0]["params"][3], Value::Null);
    assert_eq!(
        (&items[0]["AltitudeMode"], &items[0]["Altitude"]),
        (&Value::from(1), &Value::from(12))
    );
    // The loiter above sea level in frame 0; the jump names doJumpId 2; RTL in frame 2
    // without altitude fields.
    assert_eq!(
        (&items[14]["frame"], &items[14]["AltitudeMode"]),
        (&Value::from(0), &Value::from(2))
    );
    assert_eq!(
        (&items[16]["command"], &items[16]["params"][0]),
        (&Value::from(177), &Value::from(2))
    );
    assert_eq!(items[17]["frame"], 2);
    assert!(items[17].get("AltitudeMode").is_none());
    let fence = &v["geoFence"];
    assert_eq!(fence["version"], 2);
    assert_eq!(fence["polygons"][0]["inclusion"], true);
    assert_eq!(fence["polygons"][0]["polygon"].as_array().unwrap().len(), 4);
    assert_eq!(fence["circles"][0]["circle"]["radius"], 12.5);
    assert_eq!(v["rallyPoints"]["points"][1][2], 25);
}

#[test]
fn a_wpl_written_has_home_first_and_jumps_counting_it() {
    let (plan, _) = read_ok(&data("survey_fence_rally.plan"), "survey_fence_rally.plan");
    let text = wpl::write(&plan);
    let lines: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split('\t').collect())
        .collect();
    assert_eq!(text.lines().next(), Some("QGC WPL 110"));
    assert_eq!(lines.len(), 19);
    assert_eq!(lines[0][..4], ["0", "1", "0", "16"]);
    assert_eq!(lines[0][8..], ["47.397742", "8.545594", "488", "1"]);
    assert!(lines.iter().all(|l| l.len() == 12));
    // Item 16, the jump to item 1, on WPL index 17 names index 2.
    assert_eq!(lines[17][..5], ["17", "0", "2", "177", "2"]);
}

#[test]
fn an_unknown_file_a_wrong_header_and_a_plan_without_home() {
    let e = read_text("hello", "notes.txt").unwrap_err();
    assert_eq!(
        e.to_string(),
        "notes.txt: is neither a QGroundControl .plan (JSON) nor a QGC WPL 110 file"
    );
    let e = read_text("QGC WPL 120\n", "old.txt").unwrap_err();
    assert_eq!(
        e.to_string(),
        "old.txt:1: header \"QGC WPL 120\": expected \"QGC WPL 110\""
    );
    // A .plan's home of 0°, 0° is none; written back it stays none.
    let text = data("survey_fence_rally.plan").replace(
        "47.397742,\n            8.545594,\n            488",
        "0,\n            0,\n            0",
    );
    let (plan, _) = read_ok(&text, "nohome.plan");
    assert_eq!(plan.planned_home, None);
    let (back, _) = read_ok(&plan_file::write_plan(&plan).unwrap(), "nohome.plan");
    assert_eq!(back.planned_home, None);
    // Without a home an altitude above sea level cannot become a rally altitude.
    let amsl = Plan {
        rally: vec![GlobalPosition {
            alt: Altitude::Amsl(500.0),
            ..plan.rally[0]
        }],
        ..plan
    };
    assert_eq!(
        plan_file::write_plan(&amsl).unwrap_err().to_string(),
        "rally point 0: an altitude above sea level needs a planned home to be written"
    );
}
