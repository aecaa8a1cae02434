//! `quadsitl mission validate|upload|download|clear`: plan files to and from any MAVLink
//! vehicle (mission, fence and rally points), for a user's scripts.
//!
//! Exit codes a script can branch on: 0 done; 1 the vehicle refused (its result and what it
//! said printed); 2 bad file or arguments; 3 no vehicle answered within the timeout.
//! Downloads are written as `QGC WPL 110` when the file's name ends in `.waypoints` or
//! `.txt` (QGC's and Mission Planner's names for it; the mission only, as the format holds
//! no fence), as a `.plan` otherwise.

mod vehicle;

use std::path::Path;
use std::time::Duration;

use mavlink_io::mavlink::dialects::common::MavMissionResult;
use missions::Plan;

use crate::cli::{MissionAction, MissionCommand, VehicleLinkArgs};
use crate::mavlink_client::plan::{self, DownloadError};
use crate::mavlink_client::{ClientError, mission};
use vehicle::Vehicle;

pub const EXIT_DONE: i32 = 0;
pub const EXIT_REFUSED: i32 = 1;
pub const EXIT_BAD_INPUT: i32 = 2;
pub const EXIT_NO_VEHICLE: i32 = 3;

/// Why a command did not get done: its exit code and the line that says why.
struct Failed(i32, String);

impl From<ClientError> for Failed {
    fn from(e: ClientError) -> Self {
        match e {
            ClientError::TimedOut { .. } => Failed(EXIT_NO_VEHICLE, e.to_string()),
            ClientError::Link(_) => Failed(EXIT_BAD_INPUT, e.to_string()),
        }
    }
}

/// Runs `quadsitl mission`; returns the exit code.
pub fn run(cmd: &MissionCommand) -> i32 {
    let done = match &cmd.action {
        MissionAction::Validate { file } => validate(file),
        MissionAction::Upload { file, link } => upload(file, link),
        MissionAction::Download { file, link } => download(file, link),
        MissionAction::Clear { link } => clear(link),
    };
    match done {
        Ok(()) => EXIT_DONE,
        Err(Failed(code, why)) => {
            eprintln!("quadsitl mission: {why}");
            code
        }
    }
}

/// The plan in `file` with its warnings printed, or the located error.
fn read_plan(file: &Path) -> Result<Plan, Failed> {
    let (plan, warnings) =
        missions::read_file(file).map_err(|e| Failed(EXIT_BAD_INPUT, e.to_string()))?;
    for w in warnings {
        eprintln!("{}: warning: {w}", file.display());
    }
    Ok(plan)
}

/// The plan checked whole: its warnings, and every error where it is (the reader's first,
/// then the others `missions::validate_plan` found), one a line.
fn validate(file: &Path) -> Result<(), Failed> {
    let (plan, warnings) = match missions::read_file(file) {
        Ok(read) => read,
        Err(e) if e.further.is_empty() => return Err(Failed(EXIT_BAD_INPUT, e.to_string())),
        Err(e) => {
            for each in std::iter::once(&e).chain(&e.further) {
                eprintln!("quadsitl mission: {each}");
            }
            let count = 1 + e.further.len();
            return Err(Failed(
                EXIT_BAD_INPUT,
                format!("{}: {count} errors", file.display()),
            ));
        }
    };
    for w in warnings {
        eprintln!("{}: warning: {w}", file.display());
    }
    println!(
        "{}: {} mission items, {} fence regions, {} rally points: valid",
        file.display(),
        plan.mission.items.len(),
        plan.fence.regions.len(),
        plan.rally.len(),
    );
    Ok(())
}

fn timeout_of(link: &VehicleLinkArgs) -> Duration {
    Duration::from_secs_f64(link.timeout)
}

fn upload(file: &Path, link: &VehicleLinkArgs) -> Result<(), Failed> {
    let plan = read_plan(file)?;
    let mut v = Vehicle::connect(link)?;
    let mut bar = vehicle::Progress::on_stderr();
    let refused = plan::upload_plan(
        &mut v.conn,
        &plan,
        v.flavour,
        timeout_of(link),
        &mut |part, sent, total| bar.show(part, sent, total),
    );
    bar.finish();
    if let Some(r) = refused? {
        return Err(v.refusal(&r.to_string()));
    }
    eprintln!(
        "quadsitl mission: uploaded {} mission items, {} fence regions, {} rally points to system {}",
        plan.mission.items.len(),
        plan.fence.regions.len(),
        plan.rally.len(),
        v.system
    );
    Ok(())
}

fn download(file: &Path, link: &VehicleLinkArgs) -> Result<(), Failed> {
    let wpl = file
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("waypoints") || e.eq_ignore_ascii_case("txt"));
    let mut v = Vehicle::connect(link)?;
    let plan = match plan::download_plan(&mut v.conn, v.flavour, timeout_of(link))? {
        Ok(plan) => plan,
        Err(DownloadError::Refused(r)) => return Err(v.refusal(&r.to_string())),
        Err(e) => return Err(Failed(EXIT_REFUSED, e.to_string())),
    };
    let text = if wpl {
        if !plan.fence.regions.is_empty() || !plan.rally.is_empty() {
            eprintln!(
                "quadsitl mission: warning: {} holds the mission only: the fence and rally points are not written",
                file.display()
            );
        }
        missions::wpl::write(&plan)
    } else {
        missions::plan_file::write_plan(&plan)
            .map_err(|e| Failed(EXIT_BAD_INPUT, format!("{}: {e}", file.display())))?
    };
    std::fs::write(file, text).map_err(|e| {
        Failed(
            EXIT_BAD_INPUT,
            format!("{}: cannot write: {e}", file.display()),
        )
    })?;
    eprintln!(
        "quadsitl mission: downloaded {} mission items, {} fence regions, {} rally points from system {} into {}",
        plan.mission.items.len(),
        plan.fence.regions.len(),
        plan.rally.len(),
        v.system,
        file.display()
    );
    Ok(())
}

fn clear(link: &VehicleLinkArgs) -> Result<(), Failed> {
    let mut v = Vehicle::connect(link)?;
    for (mission_type, part) in plan::PARTS {
        let result = mission::clear(&mut v.conn, mission_type, timeout_of(link))?;
        if result != MavMissionResult::MAV_MISSION_ACCEPTED {
            return Err(v.refusal(&format!(
                "the vehicle refused to clear the {part}: {result:?}"
            )));
        }
    }
    eprintln!(
        "quadsitl mission: cleared the mission, fence and rally points of system {}",
        v.system
    );
    Ok(())
}
