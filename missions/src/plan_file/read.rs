//! Reading a `.plan`: the JSON walked key by key, so that each refusal names its path.

use serde_json::{Map, Value};

use crate::check::{Place, PlanError, Problem, Warning};
use crate::fence::{Fence, FenceRegion, FenceShape, LatLon};
use crate::file::{FileError, FormatError, judged};
use crate::item::{Altitude, GlobalPosition, Mission, MissionItem};
use crate::mav::cmd;
use crate::plan::Plan;
use crate::raw::RawItem;

type Fmt<T> = Result<T, FormatError>;

fn missing(path: &str) -> FormatError {
    FormatError::Missing {
        path: path.to_string(),
    }
}

fn wrong(path: &str, expected: &'static str) -> FormatError {
    FormatError::Type {
        path: path.to_string(),
        expected,
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn object<'a>(v: &'a Value, path: &str) -> Fmt<&'a Map<String, Value>> {
    v.as_object().ok_or_else(|| wrong(path, "an object"))
}

fn field<'a>(obj: &'a Map<String, Value>, path: &str, key: &str) -> Fmt<&'a Value> {
    obj.get(key).ok_or_else(|| missing(&join(path, key)))
}

fn array<'a>(v: &'a Value, path: &str) -> Fmt<&'a Vec<Value>> {
    v.as_array().ok_or_else(|| wrong(path, "an array"))
}

fn number(v: &Value, path: &str) -> Fmt<f64> {
    v.as_f64().ok_or_else(|| wrong(path, "a number"))
}

/// A number, or null for NaN (as Qt writes a NaN double).
fn number_or_null(v: &Value, path: &str) -> Fmt<f64> {
    if v.is_null() {
        Ok(f64::NAN)
    } else {
        number(v, path)
    }
}

/// A whole number (written with or without a fraction, as Qt's `toInt` reads either).
fn whole<T: TryFrom<u64>>(v: &Value, path: &str, expected: &'static str) -> Fmt<T> {
    v.as_u64()
        .or_else(|| {
            v.as_f64()
                .filter(|f| f.fract() == 0.0 && (0.0..1.8e19).contains(f))
                .map(|f| f as u64)
        })
        .and_then(|n| T::try_from(n).ok())
        .ok_or_else(|| wrong(path, expected))
}

fn boolean(v: &Value, path: &str) -> Fmt<bool> {
    v.as_bool().ok_or_else(|| wrong(path, "true or false"))
}

/// `[lat, lon]` or `[lat, lon, alt]` (QGC's geo-coordinate arrays).
fn coordinate(v: &Value, path: &str, with_alt: bool) -> Fmt<[f64; 3]> {
    let a = array(v, path)?;
    let n = if with_alt { 3 } else { 2 };
    // Without an altitude QGC takes [lat, lon] and ignores a third number.
    if a.len() != n && (with_alt || a.len() != 3) {
        return Err(wrong(
            path,
            if with_alt {
                "[latitude, longitude, altitude]"
            } else {
                "[latitude, longitude]"
            },
        ));
    }
    let mut out = [0.0; 3];
    for (i, value) in a.iter().take(n).enumerate() {
        out[i] = number(value, &format!("{path}[{i}]"))?;
    }
    Ok(out)
}

/// Checks a `version` key: `supported` only.
fn version(obj: &Map<String, Value>, path: &str, supported: u8) -> Fmt<()> {
    let key = join(path, "version");
    let v = field(obj, path, "version")?;
    if v.as_f64() == Some(supported as f64) {
        Ok(())
    } else {
        Err(FormatError::Version {
            path: key,
            found: v.to_string(),
            supported,
        })
    }
}

/// One MAVLink item as read, with its doJumpId and where it is in the file.
struct Loaded {
    raw: RawItem,
    do_jump_id: Option<f64>,
    path: String,
}

fn simple_item(v: &Value, path: String) -> Fmt<Loaded> {
    let obj = object(v, &path)?;
    let kind = field(obj, &path, "type")?;
    if kind.as_str() != Some("SimpleItem") {
        return Err(wrong(&join(&path, "type"), "\"SimpleItem\""));
    }
    let command = whole(
        field(obj, &path, "command")?,
        &join(&path, "command"),
        "a MAV_CMD number",
    )?;
    let frame = whole(
        field(obj, &path, "frame")?,
        &join(&path, "frame"),
        "a MAV_FRAME number",
    )?;
    let params_path = join(&path, "params");
    let params = array(field(obj, &path, "params")?, &params_path)?;
    if params.len() != 7 {
        return Err(wrong(&params_path, "7 parameters"));
    }
    let mut p = [0.0; 7];
    for (i, value) in params.iter().enumerate() {
        p[i] = number_or_null(value, &format!("{params_path}[{i}]"))?;
    }
    let do_jump_id = match obj.get("doJumpId") {
        Some(id) => Some(number(id, &join(&path, "doJumpId"))?),
        None => None,
    };
    Ok(Loaded {
        raw: RawItem::with_xy_in_degrees(
            command,
            frame,
            [p[0], p[1], p[2], p[3]],
            [p[4], p[5], p[6]],
        ),
        do_jump_id,
        path,
    })
}

/// The mission's items flattened: each complex item replaced by the items generated for it.
fn flattened(items: &[Value]) -> Fmt<Vec<Loaded>> {
    let mut out = Vec::new();
    for (k, v) in items.iter().enumerate() {
        let path = format!("mission.items[{k}]");
        let obj = object(v, &path)?;
        match field(obj, &path, "type")?.as_str() {
            Some("SimpleItem") => out.push(simple_item(v, path)?),
            Some("ComplexItem") => {
                let kind = field(obj, &path, "complexItemType")?.to_string();
                let transect = join(&path, "TransectStyleComplexItem");
                let generated = obj
                    .get("TransectStyleComplexItem")
                    .and_then(Value::as_object)
                    .and_then(|t| t.get("Items"));
                let Some(generated) = generated else {
                    return Err(FormatError::Complex { path, kind });
                };
                let items_path = join(&transect, "Items");
                for (j, g) in array(generated, &items_path)?.iter().enumerate() {
                    out.push(simple_item(g, format!("{items_path}[{j}]"))?);
                }
            }
            _ => {
                return Err(wrong(
                    &join(&path, "type"),
                    "\"SimpleItem\" or \"ComplexItem\"",
                ));
            }
        }
    }
    Ok(out)
}

fn polygon(o: &Map<String, Value>, at: &str) -> Fmt<FenceShape> {
    let path = join(at, "polygon");
    let mut vertices = Vec::new();
    for (j, c) in array(field(o, at, "polygon")?, &path)?.iter().enumerate() {
        let [lat_deg, lon_deg, _] = coordinate(c, &format!("{path}[{j}]"), false)?;
        vertices.push(LatLon { lat_deg, lon_deg });
    }
    Ok(FenceShape::Polygon(vertices))
}

fn circle(o: &Map<String, Value>, at: &str) -> Fmt<FenceShape> {
    let path = join(at, "circle");
    let circle = object(field(o, at, "circle")?, &path)?;
    let center = field(circle, &path, "center")?;
    let [lat_deg, lon_deg, _] = coordinate(center, &join(&path, "center"), false)?;
    let radius_m = number(field(circle, &path, "radius")?, &join(&path, "radius"))?;
    Ok(FenceShape::Circle {
        center: LatLon { lat_deg, lon_deg },
        radius_m,
    })
}

/// Reads a fence region's shape from its object at a path.
type ShapeReader = fn(&Map<String, Value>, &str) -> Fmt<FenceShape>;

fn fence(v: &Value, paths: &mut Vec<String>) -> Fmt<Fence> {
    let obj = object(v, "geoFence")?;
    version(obj, "geoFence", 2)?;
    let mut regions = Vec::new();
    // Polygons first, then circles: the order the regions are numbered in.
    let kinds: [(&str, ShapeReader); 2] = [("polygons", polygon), ("circles", circle)];
    for (key, shape) in kinds {
        let Some(list) = obj.get(key) else {
            continue;
        };
        let list_path = format!("geoFence.{key}");
        for (i, r) in array(list, &list_path)?.iter().enumerate() {
            let at = format!("{list_path}[{i}]");
            let o = object(r, &at)?;
            let inclusion = boolean(field(o, &at, "inclusion")?, &join(&at, "inclusion"))?;
            regions.push(FenceRegion {
                inclusion,
                shape: shape(o, &at)?,
            });
            paths.push(at);
        }
    }
    Ok(Fence { regions })
}

fn rally(v: &Value) -> Fmt<Vec<GlobalPosition>> {
    let path = "rallyPoints";
    let obj = object(v, path)?;
    version(obj, path, 2)?;
    let mut points = Vec::new();
    if let Some(list) = obj.get("points") {
        for (i, p) in array(list, "rallyPoints.points")?.iter().enumerate() {
            let [lat_deg, lon_deg, h] = coordinate(p, &format!("rallyPoints.points[{i}]"), true)?;
            points.push(GlobalPosition {
                lat_deg,
                lon_deg,
                alt: Altitude::AboveHome(h),
            });
        }
    }
    Ok(points)
}

/// A planned home of [0, 0, …] means none (QGC's reading of a vehicle's home item).
fn planned_home([lat_deg, lon_deg, alt]: [f64; 3]) -> Option<GlobalPosition> {
    (lat_deg != 0.0 || lon_deg != 0.0).then_some(GlobalPosition {
        lat_deg,
        lon_deg,
        alt: Altitude::Amsl(alt),
    })
}

/// Each DO_JUMP's doJumpId replaced by the index of the item that has it.
fn resolve_jumps(items: &mut [Loaded]) -> Result<(), PlanError> {
    let ids: Vec<Option<f64>> = items.iter().map(|l| l.do_jump_id).collect();
    for (index, l) in items.iter_mut().enumerate() {
        if l.raw.command != cmd::DO_JUMP {
            continue;
        }
        let id = l.raw.params[0];
        match ids.iter().position(|&d| d == Some(id)) {
            Some(target) => l.raw.params[0] = target as f64,
            None => {
                return Err(PlanError {
                    at: Place::Item {
                        index,
                        command: cmd::DO_JUMP,
                    },
                    problem: Problem::UnknownJumpId(id),
                });
            }
        }
    }
    Ok(())
}

/// Where `place` is in the file, when its name alone does not say.
fn within(place: &Place, items: &[String], regions: &[String]) -> Option<String> {
    match *place {
        Place::Item { index, .. } => items
            .get(index)
            .filter(|p| **p != format!("mission.items[{index}]"))
            .cloned(),
        Place::FenceRegion(i) => regions.get(i).cloned(),
        Place::Rally(i) => Some(format!("rallyPoints.points[{i}]")),
        Place::PlannedHome => Some("mission.plannedHomePosition".to_string()),
        Place::Mission => None,
    }
}

/// Reads a `.plan` file's text (`name` names it in errors): the plan, whole and valid, and
/// its warnings.
pub fn read_plan(text: &str, name: &str) -> Result<(Plan, Vec<Warning>), FileError> {
    let fail = |e| FileError::format(name, None, e);
    let root: Value = serde_json::from_str(text).map_err(|e| {
        let mut msg = e.to_string();
        // serde_json ends its message with the position, which the location already says.
        if let Some(cut) = msg.find(" at line ") {
            msg.truncate(cut);
        }
        FileError {
            line: Some(e.line()),
            column: Some(e.column()),
            ..fail(FormatError::Json(msg))
        }
    })?;
    let top = object(&root, "the file").map_err(fail)?;
    let file_type = field(top, "", "fileType").map_err(fail)?;
    if file_type.as_str() != Some("Plan") {
        return Err(fail(FormatError::FileType(file_type.to_string())));
    }
    version(top, "", 1).map_err(|e| match e {
        FormatError::Version { found, .. } => fail(FormatError::Version {
            path: "file version".to_string(),
            found,
            supported: 1,
        }),
        e => fail(e),
    })?;
    let mission = object(field(top, "", "mission").map_err(fail)?, "mission").map_err(fail)?;
    version(mission, "mission", 2).map_err(fail)?;
    let home = match mission.get("plannedHomePosition") {
        Some(v) => planned_home(coordinate(v, "mission.plannedHomePosition", true).map_err(fail)?),
        None => None,
    };
    let items = array(
        field(mission, "mission", "items").map_err(fail)?,
        "mission.items",
    )
    .map_err(fail)?;
    let mut loaded = flattened(items).map_err(fail)?;
    let item_paths: Vec<String> = loaded.iter().map(|l| l.path.clone()).collect();
    let mut region_paths = Vec::new();
    let located = |e: PlanError| {
        let w = within(&e.at, &item_paths, &[]);
        FileError::plan(name, None, e, w)
    };
    resolve_jumps(&mut loaded).map_err(located)?;
    let mut mission_items = Vec::with_capacity(loaded.len());
    for (index, l) in loaded.iter().enumerate() {
        let item = MissionItem::from_raw(&l.raw).map_err(|r| {
            located(PlanError {
                at: Place::Item {
                    index,
                    command: l.raw.command,
                },
                problem: r.into(),
            })
        })?;
        mission_items.push(item);
    }
    let fence = match top.get("geoFence") {
        Some(v) => fence(v, &mut region_paths).map_err(fail)?,
        None => Fence::default(),
    };
    let rally = match top.get("rallyPoints") {
        Some(v) => rally(v).map_err(fail)?,
        None => Vec::new(),
    };
    let plan = Plan {
        mission: Mission {
            items: mission_items,
        },
        fence,
        rally,
        planned_home: home,
    };
    judged(name, plan, |e| {
        (None, within(&e.at, &item_paths, &region_paths))
    })
}
