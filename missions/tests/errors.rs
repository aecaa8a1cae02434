//! Every refusal of a file, and every warning, in one line that says where: the file, the
//! line (WPL) or the place in the JSON (.plan), the mission item and its command, and what.

mod common;

use common::{HOME, data};
use missions::{
    Altitude, Caution, Fence, FenceRegion, FenceShape, GlobalPosition, LatLon, Mission,
    MissionItem, Place, Plan, PlanError, Problem, RegionError, Waypoint, read_text, validate_plan,
};
use serde_json::{Value, json};

fn simple(command: u16, frame: u8, params: Value) -> Value {
    json!({"type": "SimpleItem", "autoContinue": true, "command": command, "frame": frame, "params": params})
}

/// A waypoint `north_m` north of home at 10 m.
fn wp(north_m: f64) -> Value {
    let lat = HOME.lat_deg + north_m / 111_200.0;
    simple(16, 3, json!([0, 0, 0, null, lat, HOME.lon_deg, 10]))
}

fn takeoff() -> Value {
    simple(
        22,
        3,
        json!([0, 0, 0, null, HOME.lat_deg, HOME.lon_deg, 10]),
    )
}

fn rtl() -> Value {
    simple(20, 2, json!([0, 0, 0, 0, 0, 0, 0]))
}

fn plan(items: Vec<Value>) -> Value {
    let items: Vec<Value> = items
        .into_iter()
        .enumerate()
        .map(|(i, mut item)| {
            if item["type"] == "SimpleItem" && item.get("doJumpId").is_none() {
                item["doJumpId"] = json!(i + 1);
            }
            item
        })
        .collect();
    json!({
        "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
        "mission": {
            "version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15,
            "hoverSpeed": 5, "plannedHomePosition": [HOME.lat_deg, HOME.lon_deg, 488],
            "items": items,
        },
        "geoFence": {"version": 2, "polygons": [], "circles": []},
        "rallyPoints": {"version": 2, "points": []},
    })
}

fn ok_plan() -> Value {
    plan(vec![takeoff(), wp(30.0), wp(60.0), rtl()])
}

/// The one-line error reading `v` as `bad.plan`.
fn refusal(v: &Value) -> String {
    let text = serde_json::to_string_pretty(v).unwrap();
    match read_text(&text, "bad.plan") {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

fn square(half_m: f64, inclusion: bool) -> Value {
    let d = half_m / 111_200.0;
    let e = half_m / 75_300.0;
    let (la, lo) = (HOME.lat_deg, HOME.lon_deg);
    json!({"inclusion": inclusion, "version": 1,
           "polygon": [[la - d, lo - e], [la + d, lo - e], [la + d, lo + e], [la - d, lo + e]]})
}

#[test]
fn each_plan_refusal_says_where_and_what() {
    let mut cases: Vec<(&str, Value, &str)> = Vec::new();
    let mut with = |what, f: &dyn Fn(&mut Value), want| {
        let mut v = ok_plan();
        f(&mut v);
        cases.push((what, v, want));
    };
    with(
        "an unknown file version",
        &|v| v["version"] = json!(2),
        "bad.plan: file version 2 is not supported (version 1 is)",
    );
    with(
        "another file type",
        &|v| v["fileType"] = json!("Mission"),
        "bad.plan: fileType \"Mission\": expected \"Plan\"",
    );
    with(
        "an unknown mission version",
        &|v| v["mission"]["version"] = json!(3),
        "bad.plan: mission.version 3 is not supported (version 2 is)",
    );
    with(
        "an unknown fence version",
        &|v| v["geoFence"]["version"] = json!(1),
        "bad.plan: geoFence.version 1 is not supported (version 2 is)",
    );
    with(
        "no items",
        &|v| {
            v["mission"].as_object_mut().unwrap().remove("items");
        },
        "bad.plan: mission.items: missing",
    );
    with(
        "an empty mission",
        &|v| v["mission"]["items"] = json!([]),
        "bad.plan: mission: has no items",
    );
    with(
        "a latitude out of range",
        &|v| v["mission"]["items"][2]["params"][4] = json!(91.2),
        "bad.plan: mission item 2 (NAV_WAYPOINT): latitude 91.2 is outside −90..90",
    );
    with(
        "a longitude out of range",
        &|v| v["mission"]["items"][1]["params"][5] = json!(-181),
        "bad.plan: mission item 1 (NAV_WAYPOINT): longitude -181 is outside −180..180",
    );
    with(
        "a latitude of null",
        &|v| v["mission"]["items"][1]["params"][4] = Value::Null,
        "bad.plan: mission item 1 (NAV_WAYPOINT): latitude NaN is outside −90..90",
    );
    with(
        "an altitude out of the limits",
        &|v| v["mission"]["items"][1]["params"][6] = json!(25_000),
        "bad.plan: mission item 1 (NAV_WAYPOINT): altitude 25000 m is not usable",
    );
    with(
        "an unknown command",
        &|v| v["mission"]["items"][1]["command"] = json!(31_000),
        "bad.plan: mission item 1 (command 31000): unsupported command",
    );
    with(
        "a command this vehicle does not fly",
        &|v| v["mission"]["items"][1]["command"] = json!(17),
        "bad.plan: mission item 1 (NAV_LOITER_UNLIM): unsupported command",
    );
    with(
        "a terrain frame",
        &|v| v["mission"]["items"][1]["frame"] = json!(10),
        "bad.plan: mission item 1 (NAV_WAYPOINT): frame 10 (GLOBAL_TERRAIN_ALT) is not supported for this command",
    );
    with(
        "a local frame",
        &|v| v["mission"]["items"][2]["frame"] = json!(1),
        "bad.plan: mission item 2 (NAV_WAYPOINT): frame 1 (LOCAL_NED) is not supported for this command",
    );
    with(
        "six parameters",
        &|v| {
            v["mission"]["items"][1]["params"]
                .as_array_mut()
                .unwrap()
                .pop();
        },
        "bad.plan: mission.items[1].params: expected 7 parameters",
    );
    with(
        "a command as text",
        &|v| v["mission"]["items"][0]["command"] = json!("22"),
        "bad.plan: mission.items[0].command: expected a MAV_CMD number",
    );
    with(
        "an item of no known type",
        &|v| v["mission"]["items"][3]["type"] = json!("Fancy"),
        "bad.plan: mission.items[3].type: expected \"SimpleItem\" or \"ComplexItem\"",
    );
    with(
        "a structure scan",
        &|v| {
            v["mission"]["items"][2] =
                json!({"type": "ComplexItem", "complexItemType": "StructureScan", "version": 3})
        },
        "bad.plan: mission.items[2]: complex item \"StructureScan\" is not supported: it carries no generated items",
    );
    with(
        "a takeoff that does not climb",
        &|v| v["mission"]["items"][0]["params"][6] = json!(0),
        "bad.plan: mission item 0 (NAV_TAKEOFF): takeoff altitude 0 m above home does not climb",
    );
    with(
        "a takeoff above sea level below home",
        &|v| {
            v["mission"]["items"][0]["frame"] = json!(0);
            v["mission"]["items"][0]["params"][6] = json!(480);
        },
        "bad.plan: mission item 0 (NAV_TAKEOFF): takeoff altitude -8 m above home does not climb",
    );
    with(
        "a jump to a doJumpId no item has",
        &|v| {
            v["mission"]["items"]
                .as_array_mut()
                .unwrap()
                .insert(3, simple(177, 2, json!([99, 1, 0, 0, 0, 0, 0])));
        },
        "bad.plan: mission item 3 (DO_JUMP): jumps to doJumpId 99, which no item has",
    );
    with(
        "a jump to itself",
        &|v| {
            v["mission"]["items"].as_array_mut().unwrap().insert(3, json!({"type": "SimpleItem", "autoContinue": true, "command": 177, "doJumpId": 9, "frame": 2, "params": [9, 1, 0, 0, 0, 0, 0]}));
        },
        "bad.plan: mission item 3 (DO_JUMP): jumps to itself",
    );
    with(
        "a jump repeated −2 times",
        &|v| {
            v["mission"]["items"]
                .as_array_mut()
                .unwrap()
                .insert(3, simple(177, 2, json!([2, -2, 0, 0, 0, 0, 0])));
        },
        "bad.plan: mission item 3 (DO_JUMP): parameter repeat = -2 is out of range",
    );
    with(
        "a negative hold",
        &|v| v["mission"]["items"][2]["params"][0] = json!(-1),
        "bad.plan: mission item 2 (NAV_WAYPOINT): parameter hold = -1 is out of range",
    );
    with(
        "a delay until a time of day",
        &|v| {
            v["mission"]["items"]
                .as_array_mut()
                .unwrap()
                .insert(2, simple(93, 2, json!([-1, 14, 30, 0, 0, 0, 0])));
        },
        "bad.plan: mission item 2 (NAV_DELAY): a delay until a time of day is not supported",
    );
    with(
        "a fence polygon of two vertices",
        &|v| {
            let mut p = square(100.0, true);
            p["polygon"].as_array_mut().unwrap().truncate(2);
            v["geoFence"]["polygons"] = json!([p]);
        },
        "bad.plan: fence region 0 at geoFence.polygons[0]: a polygon needs at least 3 vertices, this one has 2",
    );
    with(
        "a fence polygon crossing itself",
        &|v| {
            let mut p = square(100.0, true);
            p["polygon"].as_array_mut().unwrap().swap(1, 2);
            v["geoFence"]["polygons"] = json!([square(200.0, true), p]);
        },
        "bad.plan: fence region 1 at geoFence.polygons[1]: edges 0 and 2 cross",
    );
    with(
        "a circle of no radius",
        &|v| {
            v["geoFence"]["circles"] = json!([{"inclusion": false, "version": 1, "circle": {"center": [HOME.lat_deg, HOME.lon_deg + 0.01], "radius": 0}}]);
            v["geoFence"]["polygons"] = json!([square(100.0, true)]);
        },
        "bad.plan: fence region 1 at geoFence.circles[0]: circle radius 0 m is not positive",
    );
    with(
        "home outside the inclusion fence",
        &|v| {
            let mut p = square(20.0, true);
            // 1 km north: home and the mission outside.
            for c in p["polygon"].as_array_mut().unwrap() {
                c[0] = json!(c[0].as_f64().unwrap() + 0.009);
            }
            v["geoFence"]["polygons"] = json!([p]);
        },
        "bad.plan: planned home at mission.plannedHomePosition: is outside the geofence",
    );
    with(
        "a waypoint outside the inclusion fence",
        &|v| v["geoFence"]["polygons"] = json!([square(45.0, true)]),
        "bad.plan: mission item 2 (NAV_WAYPOINT): is outside the geofence",
    );
    with(
        "a waypoint inside an exclusion",
        &|v| {
            let c = HOME.lat_deg + 30.0 / 111_200.0;
            v["geoFence"]["circles"] = json!([{"inclusion": false, "version": 1, "circle": {"center": [c, HOME.lon_deg], "radius": 5}}]);
        },
        "bad.plan: mission item 1 (NAV_WAYPOINT): is outside the geofence",
    );
    with(
        "a rally point off the globe",
        &|v| v["rallyPoints"]["points"] = json!([[100, 8.5, 20]]),
        "bad.plan: rally point 0 at rallyPoints.points[0]: latitude 100 is outside −90..90",
    );
    with(
        "a rally point without altitude",
        &|v| v["rallyPoints"]["points"] = json!([[47.4, 8.5]]),
        "bad.plan: rallyPoints.points[0]: expected [latitude, longitude, altitude]",
    );
    with(
        "a planned home off the globe",
        &|v| v["mission"]["plannedHomePosition"] = json!([47.4, 200, 488]),
        "bad.plan: planned home at mission.plannedHomePosition: longitude 200 is outside −180..180",
    );
    for (what, v, want) in cases {
        assert_eq!(refusal(&v), want, "{what}");
    }
}

#[test]
fn malformed_json_is_located_by_line_and_column() {
    let text = "{\n    \"fileType\": \"Plan\",\n    \"version\": 1,\n    \"mission\": {\n        \"items\": [ 1, ]\n";
    assert_eq!(
        read_text(text, "cut.plan").unwrap_err().to_string(),
        "cut.plan:5:23: malformed JSON: trailing comma"
    );
    let cut = &data("survey_fence_rally.plan")[..500];
    let e = read_text(cut, "cut.plan").unwrap_err().to_string();
    assert!(
        e.starts_with("cut.plan:") && e.contains(": malformed JSON: EOF while parsing"),
        "{e}"
    );
    assert_eq!(
        read_text("[1, 2]", "array.plan").unwrap_err().to_string(),
        "array.plan: is neither a QGroundControl .plan (JSON) nor a QGC WPL 110 file"
    );
    assert_eq!(
        read_text("{\"version\": 1}", "bare.plan")
            .unwrap_err()
            .to_string(),
        "bare.plan: fileType: missing"
    );
}

#[test]
fn an_item_a_survey_generated_is_located_inside_it() {
    let mut v: Value = serde_json::from_str(&data("survey_fence_rally.plan")).unwrap();
    v["mission"]["items"][2]["TransectStyleComplexItem"]["Items"][3]["params"][4] = json!(-95);
    assert_eq!(
        refusal(&v),
        "bad.plan: mission item 5 (NAV_WAYPOINT) at mission.items[2].TransectStyleComplexItem.Items[3]: latitude -95 is outside −90..90"
    );
    // A corridor's items are numbered on after the survey's.
    let mut v: Value = serde_json::from_str(&data("survey_fence_rally.plan")).unwrap();
    v["mission"]["items"][3]["TransectStyleComplexItem"]["Items"][0]["frame"] = json!(11);
    assert_eq!(
        refusal(&v),
        "bad.plan: mission item 10 (NAV_WAYPOINT) at mission.items[3].TransectStyleComplexItem.Items[0]: frame 11 (GLOBAL_TERRAIN_ALT_INT) is not supported for this command"
    );
    // Items past the complex items: the file's index and the mission's differ.
    let mut v: Value = serde_json::from_str(&data("survey_fence_rally.plan")).unwrap();
    v["mission"]["items"][4]["params"][0] = json!(-5);
    assert_eq!(
        refusal(&v),
        "bad.plan: mission item 14 (NAV_LOITER_TIME) at mission.items[4]: parameter loiter time = -5 is out of range"
    );
}

#[test]
fn warnings_leave_the_plan_accepted() {
    // First waypoint 1.2 km north (no takeoff item to stand at home), another below home.
    let mut v = plan(vec![wp(1200.0), wp(1230.0), rtl()]);
    v["mission"]["items"][1]["params"][6] = json!(-5);
    let text = serde_json::to_string_pretty(&v).unwrap();
    let (plan, warnings) = read_text(&text, "far.plan").unwrap();
    assert_eq!(plan.mission.items.len(), 3);
    let said: Vec<String> = warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(
        said,
        [
            "mission item 0 (NAV_WAYPOINT): the first waypoint is 1200 m from the planned home, more than 900 m: is this the mission for this field?",
            "mission item 1 (NAV_WAYPOINT): 5.0 m below home",
        ]
    );
    // 890 m is within PX4's MIS_DIST_1WP default.
    let near = plan_text(vec![wp(890.0), rtl()]);
    assert!(read_text(&near, "near.plan").unwrap().1.is_empty());
}

fn plan_text(items: Vec<Value>) -> String {
    serde_json::to_string_pretty(&plan(items)).unwrap()
}

/// MAVProxy's golden file with line `n` (1-based, the header is 1) replaced.
fn wpl_with(n: usize, line: &str) -> String {
    let text = data("mavproxy.waypoints");
    let mut lines: Vec<&str> = text.lines().collect();
    lines[n - 1] = line;
    lines.join("\n") + "\n"
}

#[test]
fn each_wpl_refusal_says_which_line() {
    let wp = |index: &str, lat: &str| {
        format!(
            "{index}\t0\t3\t16\t0.000000\t0.000000\t0.000000\t0.000000\t{lat}\t8.545594\t15.000000\t1"
        )
    };
    let line5 = wp("2", "47.398012");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "a truncated line",
            wpl_with(5, "3\t0\t3\t16\t0.000000\t0.000000\t0.0"),
            "m.waypoints:5: truncated line: 7 fields, expected 12",
        ),
        (
            "a line too long",
            wpl_with(5, &(line5.clone() + "\t0")),
            "m.waypoints:5: 13 fields, expected 12",
        ),
        (
            "a latitude that is not a number",
            wpl_with(5, &wp("2", "47.39x")),
            "m.waypoints:5: x (latitude) \"47.39x\" is not a number",
        ),
        (
            "an index out of order",
            wpl_with(5, &wp("7", "47.398012")),
            "m.waypoints:5: index 7 where 2 was expected",
        ),
        (
            "a latitude out of range",
            wpl_with(5, &wp("2", "91.2")),
            "m.waypoints:5: mission item 1 (NAV_WAYPOINT): latitude 91.2 is outside −90..90",
        ),
        (
            "an unknown command",
            wpl_with(3, "1\t0\t3\t31000\t0\t0\t0\t0\t0\t0\t15\t1"),
            "m.waypoints:3: mission item 0 (command 31000): unsupported command",
        ),
        (
            "a terrain frame",
            wpl_with(5, "2\t0\t10\t16\t0\t0\t0\t0\t47.398\t8.5456\t15\t1"),
            "m.waypoints:5: mission item 1 (NAV_WAYPOINT): frame 10 (GLOBAL_TERRAIN_ALT) is not supported for this command",
        ),
        (
            "a jump to home",
            wpl_with(8, "5\t0\t3\t177\t0\t2\t0\t0\t0\t0\t0\t1"),
            "m.waypoints:8: mission item 4 (DO_JUMP): jumps to index 0, the home position",
        ),
        (
            "a jump past the end",
            wpl_with(8, "5\t0\t3\t177\t10\t2\t0\t0\t0\t0\t0\t1"),
            "m.waypoints:8: mission item 4 (DO_JUMP): jump target 9 is outside the mission of 6 items",
        ),
        (
            "a jump to itself",
            wpl_with(8, "5\t0\t3\t177\t5\t2\t0\t0\t0\t0\t0\t1"),
            "m.waypoints:8: mission item 4 (DO_JUMP): jumps to itself",
        ),
        (
            "a home off the globe",
            wpl_with(2, "0\t0\t0\t16\t0\t0\t0\t0\t95\t8.5\t488\t1"),
            "m.waypoints:2: planned home: latitude 95 is outside −90..90",
        ),
        (
            "no home line",
            "QGC WPL 110\n\n# nothing\n".to_string(),
            "m.waypoints: no home line (index 0)",
        ),
        (
            "home only",
            "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.4\t8.5\t488\t1\n".to_string(),
            "m.waypoints: mission: has no items",
        ),
    ];
    for (what, text, want) in cases {
        match read_text(&text, "m.waypoints") {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => assert_eq!(e.to_string(), want, "{what}"),
        }
    }
}

#[test]
fn a_wpl_with_spaces_crlf_and_nan_reads_as_mission_planner_and_mavwp_allow() {
    let text = "QGC WPL 110\r\n0 1 0 16 0 0 0 0 47.397742 8.545594 488 1\r\n\r\n1 0 3 16 0 0 0 nan 47.398 8.5456 10 1\r\n";
    let (plan, _) = read_text(text, "spaces.waypoints").unwrap();
    let MissionItem::Waypoint(w) = plan.mission.items[0] else {
        panic!("{:?}", plan.mission.items)
    };
    assert_eq!(w.yaw_deg, None);
}

/// A plan built in code: each problem found, all of them, in the plan's order.
#[test]
fn validate_plan_reports_every_error_with_its_place() {
    let here = |alt| GlobalPosition {
        lat_deg: HOME.lat_deg,
        lon_deg: HOME.lon_deg,
        alt,
    };
    let waypoint = |lat_deg| {
        MissionItem::Waypoint(Waypoint {
            position: GlobalPosition {
                lat_deg,
                ..here(Altitude::AboveHome(10.0))
            },
            hold_s: 0.0,
            acceptance_radius_m: None,
            yaw_deg: None,
        })
    };
    let plan = Plan {
        mission: Mission {
            items: vec![
                waypoint(HOME.lat_deg),
                waypoint(95.0),
                MissionItem::Jump {
                    target: 2,
                    repeat: 1,
                },
                MissionItem::Jump {
                    target: 7,
                    repeat: 1,
                },
            ],
        },
        fence: Fence {
            regions: vec![FenceRegion {
                inclusion: true,
                shape: FenceShape::Polygon(vec![
                    HOME,
                    LatLon {
                        lat_deg: 47.4,
                        ..HOME
                    },
                ]),
            }],
        },
        rally: vec![here(Altitude::AboveHome(f64::NAN))],
        planned_home: Some(here(Altitude::Amsl(488.0))),
    };
    let (errors, warnings) = validate_plan(&plan);
    assert!(warnings.is_empty(), "{warnings:?}");
    let item = |index, command| Place::Item { index, command };
    let places: Vec<(Place, String)> = errors
        .iter()
        .map(|e| (e.at, e.problem.to_string()))
        .collect();
    assert_eq!(
        places,
        [
            (
                Place::FenceRegion(0),
                "a polygon needs at least 3 vertices, this one has 2".into()
            ),
            (item(1, 16), "latitude 95 is outside −90..90".into()),
            (item(2, 177), "jumps to itself".into()),
            (
                item(3, 177),
                "jump target 7 is outside the mission of 4 items".into()
            ),
            (Place::Rally(0), "altitude NaN m is not usable".into()),
        ]
    );
    assert_eq!(
        errors[0],
        PlanError {
            at: Place::FenceRegion(0),
            problem: Problem::Region(RegionError::TooFewVertices(2))
        }
    );
    let too_many = Plan {
        mission: Mission {
            items: vec![MissionItem::ReturnToLaunch; missions::MAX_ITEMS + 1],
        },
        ..Plan::default()
    };
    assert_eq!(
        validate_plan(&too_many).0[0].to_string(),
        "mission: has 2001 items, more than the 2000 a vehicle holds"
    );
    // No home: neither the first waypoint's distance nor a takeoff's height can be judged.
    let far = Plan {
        mission: Mission {
            items: vec![waypoint(48.0)],
        },
        ..Plan::default()
    };
    assert_eq!(validate_plan(&far), (vec![], vec![]));
    let with_home = Plan {
        planned_home: Some(here(Altitude::Amsl(488.0))),
        ..far
    };
    assert!(matches!(
        validate_plan(&with_home).1[..],
        [missions::Warning { caution: Caution::FirstWaypointFar { distance_m, .. }, .. }] if (distance_m - 66_944.0).abs() < 100.0
    ));
}
