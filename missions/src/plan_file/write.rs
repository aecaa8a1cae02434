//! Writing a `.plan` as QGC 4.x writes one.

use serde_json::{Value, json};

use crate::fence::{FenceShape, LatLon};
use crate::item::{Altitude, MissionItem};
use crate::mav::frame;
use crate::plan::Plan;

/// MAV_AUTOPILOT_PX4 and MAV_TYPE_QUADROTOR: the `firmwareType` and `vehicleType` written.
const FIRMWARE_PX4: u8 = 12;
const VEHICLE_QUADROTOR: u8 = 2;
/// QGC's default speeds for the plan's time estimates, m/s (its hover speed is PX4's
/// MPC_XY_CRUISE default).
const CRUISE_SPEED_MPS: f64 = 15.0;
const HOVER_SPEED_MPS: f64 = 5.0;
/// QGC's AltMode: mixed (each item its own), above home, above sea level.
const ALT_MODE_MIXED: u8 = 0;
const ALT_MODE_RELATIVE: u8 = 1;
const ALT_MODE_ABSOLUTE: u8 = 2;

/// Why a plan cannot be written as a `.plan`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum WriteError {
    /// A `.plan` keeps rally altitudes above home; this one is above sea level and there is
    /// no planned home to count from.
    #[error("rally point {0}: an altitude above sea level needs a planned home to be written")]
    RallyWithoutHome(usize),
}

/// A number as QGC writes it: a whole number without a fraction (−0 keeps its sign), null
/// for NaN or infinity.
fn num(v: f64) -> Value {
    let negative_zero = v == 0.0 && v.is_sign_negative();
    if v.is_finite() && v.fract() == 0.0 && v.abs() < 9.0e15 && !negative_zero {
        Value::from(v as i64)
    } else {
        Value::from(v)
    }
}

fn simple_item_json(item: &MissionItem, index: usize) -> Value {
    let raw = item.file_form(1);
    let [p1, p2, p3, p4] = raw.params;
    let params: Vec<Value> = [p1, p2, p3, p4, raw.x, raw.y, raw.z]
        .into_iter()
        .map(num)
        .collect();
    let mut obj = json!({
        "type": "SimpleItem",
        "autoContinue": true,
        "command": raw.command,
        "doJumpId": index + 1,
        "frame": raw.frame,
        "params": params,
    });
    let mode = match raw.frame {
        frame::GLOBAL_RELATIVE_ALT => Some(ALT_MODE_RELATIVE),
        frame::GLOBAL => Some(ALT_MODE_ABSOLUTE),
        _ => None,
    };
    if let (Some(mode), Some(o)) = (mode, obj.as_object_mut()) {
        o.insert("AltitudeMode".into(), json!(mode));
        o.insert("Altitude".into(), num(raw.z));
        o.insert("AMSLAltAboveTerrain".into(), Value::Null);
    }
    obj
}

fn lat_lon_json(p: &LatLon) -> Value {
    json!([num(p.lat_deg), num(p.lon_deg)])
}

/// The plan as a `.plan` file, as QGC 4.x writes one (keys sorted, four-space indent).
pub fn write_plan(plan: &Plan) -> Result<String, WriteError> {
    let home = plan.planned_home;
    let home_json = match home {
        Some(h) => json!([num(h.lat_deg), num(h.lon_deg), num(h.alt.amsl_m(0.0))]),
        None => json!([0, 0, 0]),
    };
    let items: Vec<Value> = plan
        .mission
        .items
        .iter()
        .enumerate()
        .map(|(i, item)| simple_item_json(item, i))
        .collect();
    let mut polygons = Vec::new();
    let mut circles = Vec::new();
    for r in &plan.fence.regions {
        match &r.shape {
            FenceShape::Polygon(v) => polygons.push(json!({
                "inclusion": r.inclusion,
                "polygon": v.iter().map(lat_lon_json).collect::<Vec<_>>(),
                "version": 1,
            })),
            FenceShape::Circle { center, radius_m } => circles.push(json!({
                "inclusion": r.inclusion,
                "circle": { "center": lat_lon_json(center), "radius": num(*radius_m) },
                "version": 1,
            })),
        }
    }
    let mut points = Vec::new();
    for (i, p) in plan.rally.iter().enumerate() {
        let h = match (p.alt, home) {
            (Altitude::AboveHome(h), _) => h,
            (Altitude::Amsl(a), Some(home)) => a - home.alt.amsl_m(0.0),
            (Altitude::Amsl(_), None) => return Err(WriteError::RallyWithoutHome(i)),
        };
        points.push(json!([num(p.lat_deg), num(p.lon_deg), num(h)]));
    }
    let doc = json!({
        "fileType": "Plan",
        "groundStation": "quadsitl",
        "version": 1,
        "mission": {
            "version": 2,
            "firmwareType": FIRMWARE_PX4,
            "vehicleType": VEHICLE_QUADROTOR,
            "cruiseSpeed": CRUISE_SPEED_MPS,
            "hoverSpeed": HOVER_SPEED_MPS,
            "globalPlanAltitudeMode": ALT_MODE_MIXED,
            "plannedHomePosition": home_json,
            "items": items,
        },
        "geoFence": { "version": 2, "polygons": polygons, "circles": circles },
        "rallyPoints": { "version": 2, "points": points },
    });
    // A Value with string keys always serializes. JSON strings hold no raw line breaks, so
    // each line's leading spaces are indentation: doubled, two become QGC's four.
    let pretty = serde_json::to_string_pretty(&doc).unwrap_or_default();
    let mut text = String::with_capacity(pretty.len() * 3 / 2);
    for line in pretty.lines() {
        let body = line.trim_start_matches(' ');
        let indent = line.len() - body.len();
        text.extend(std::iter::repeat_n(' ', 2 * indent));
        text.push_str(body);
        text.push('\n');
    }
    Ok(text)
}
