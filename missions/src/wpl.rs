//! `QGC WPL 110` text files, as MAVProxy (pymavlink's mavwp) and Mission Planner write them:
//! the header line, then one item a line, twelve fields separated by tabs (any white space is
//! read, as mavwp reads it) — INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 X(lat) Y(lon) Z
//! AUTOCONTINUE. Blank lines and lines starting with `#` are skipped (mavwp's comments).
//!
//! Index 0 is the home position (ArduPilot keeps home as its mission's item 0), read as the
//! plan's planned home above sea level; 0°, 0° means none. Mission items start at index 1.
//! A DO_JUMP's param1 counts WPL indices, home included: mavwp follows a jump to
//! `wpoints[int(param1)]` of the list that starts with home, and QGroundControl keeps
//! param1 as is for a 110 file (it adds one only for the old home-less 120 files). So the
//! mission's 0-based target is param1 − 1, and param1 0 (jump to home) is refused.
//!
//! A WPL file holds only the mission: a plan's fence and rally points are not written.

use crate::check::{Place, PlanError, Problem, Warning};
use crate::file::{FileError, FormatError, judged};
use crate::item::{Altitude, GlobalPosition, Mission, MissionItem};
use crate::mav::{cmd, frame};
use crate::plan::Plan;
use crate::raw::RawItem;

const HEADER: &str = "QGC WPL 110";
const FIELDS: usize = 12;

fn parse<T: std::str::FromStr>(
    text: &str,
    field: &'static str,
    expected: &'static str,
) -> Result<T, FormatError> {
    text.parse().map_err(|_| FormatError::Field {
        field,
        text: text.to_string(),
        expected,
    })
}

/// One line's fields: its index and the item it carries.
fn line_item(fields: &[&str]) -> Result<(usize, RawItem), FormatError> {
    let index = parse(fields[0], "index", "a whole number")?;
    parse::<u8>(fields[1], "current", "0 or 1")?;
    let frame = parse(fields[2], "frame", "a MAV_FRAME number")?;
    let command = parse(fields[3], "command", "a MAV_CMD number")?;
    const NAMES: [&str; 7] = [
        "param1",
        "param2",
        "param3",
        "param4",
        "x (latitude)",
        "y (longitude)",
        "z (altitude)",
    ];
    let mut p = [0.0; 7];
    for (i, name) in NAMES.into_iter().enumerate() {
        p[i] = parse(fields[4 + i], name, "a number")?;
    }
    parse::<u8>(fields[11], "autocontinue", "0 or 1")?;
    let raw =
        RawItem::with_xy_in_degrees(command, frame, [p[0], p[1], p[2], p[3]], [p[4], p[5], p[6]]);
    Ok((index, raw))
}

/// Reads a `QGC WPL 110` file's text (`name` names it in errors): the plan, whole and valid,
/// and its warnings.
pub fn read(text: &str, name: &str) -> Result<(Plan, Vec<Warning>), FileError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (n, header) = lines
        .find(|(_, l)| !l.trim().is_empty())
        .map_or((1, ""), |(n, l)| (n, l.trim()));
    if header != HEADER {
        return Err(FileError::format(
            name,
            Some(n),
            FormatError::Header(header.to_string()),
        ));
    }
    let mut home = None;
    let mut home_line = None;
    let mut items = Vec::new();
    let mut item_lines = Vec::new();
    for (n, line) in lines {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = |e| FileError::format(name, Some(n), e);
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() < FIELDS {
            return Err(at(FormatError::Truncated(fields.len())));
        }
        if fields.len() > FIELDS {
            return Err(at(FormatError::TooManyFields(fields.len())));
        }
        let expected = items.len() + usize::from(home_line.is_some());
        let (index, mut raw) = line_item(&fields).map_err(at)?;
        if index != expected {
            return Err(at(FormatError::Index {
                found: fields[0].to_string(),
                expected,
            }));
        }
        if home_line.is_none() {
            // Home: its frame and command aside, as QGroundControl takes it.
            home_line = Some(n);
            home = (raw.lat_deg != 0.0 || raw.lon_deg != 0.0).then_some(GlobalPosition {
                lat_deg: raw.lat_deg,
                lon_deg: raw.lon_deg,
                alt: Altitude::Amsl(raw.z),
            });
            continue;
        }
        let place = Place::Item {
            index: items.len(),
            command: raw.command,
        };
        let refuse =
            |problem| FileError::plan(name, Some(n), PlanError { at: place, problem }, None);
        if raw.command == cmd::DO_JUMP {
            if raw.params[0] == 0.0 {
                return Err(refuse(Problem::JumpToHome));
            }
            raw.params[0] -= 1.0;
        }
        let item = MissionItem::from_raw(&raw).map_err(|r| refuse(r.into()))?;
        items.push(item);
        item_lines.push(n);
    }
    if home_line.is_none() {
        return Err(FileError::format(name, None, FormatError::NoHome));
    }
    let plan = Plan {
        mission: Mission { items },
        planned_home: home,
        ..Plan::default()
    };
    judged(name, plan, |e| {
        let line = match e.at {
            Place::Item { index, .. } => item_lines.get(index).copied(),
            Place::PlannedHome => home_line,
            _ => None,
        };
        (line, None)
    })
}

/// The plan's mission and planned home as a `QGC WPL 110` file (its fence and rally points
/// are not written). Numbers are written in full, so a file read back is the same plan.
pub fn write(plan: &Plan) -> String {
    let mut out = format!("{HEADER}\n");
    let (lat, lon, alt) = plan.planned_home.map_or((0.0, 0.0, 0.0), |h| {
        (h.lat_deg, h.lon_deg, h.alt.amsl_m(0.0))
    });
    let (g, wp) = (frame::GLOBAL, cmd::NAV_WAYPOINT);
    out.push_str(&format!(
        "0\t1\t{g}\t{wp}\t0\t0\t0\t0\t{lat}\t{lon}\t{alt}\t1\n"
    ));
    for (i, item) in plan.mission.items.iter().enumerate() {
        let r = item.file_form(1);
        let [p1, p2, p3, p4] = r.params;
        out.push_str(&format!(
            "{}\t0\t{}\t{}\t{p1}\t{p2}\t{p3}\t{p4}\t{}\t{}\t{}\t1\n",
            i + 1,
            r.frame,
            r.command,
            r.x,
            r.y,
            r.z
        ));
    }
    out
}
