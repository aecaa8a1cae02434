//! A whole plan to and from a vehicle: fence, rally points and mission, each over the
//! mission protocol ([`super::mission`]), as PX4 and ArduPilot number them. PX4's mission
//! item 0 is the first item; ArduPilot's is home, so its items are one further on (and a
//! DO_JUMP's target with them), as MAVProxy and Mission Planner send them.

use std::time::Duration;

use mavlink_io::Message;
use mavlink_io::mavlink::MessageData;

use mavlink_io::mavlink::dialects::common::{
    HOME_POSITION_DATA, MISSION_ITEM_INT_DATA, MavAutopilot, MavCmd, MavFrame, MavMissionResult,
    MavMissionType,
};
use mavlink_io::units::{deg_e7, deg_from_e7};
use missions::{Altitude, GlobalPosition, Plan};

use super::mission::{self, Downloaded};
use super::{AUTOPILOT_COMPONENT, ClientError, Connection};
use crate::gcs::fence_items::{FenceBuilder, Raw, fence_items, rally_items, rally_point};
use crate::gcs::mission_items::{item_from_int, item_to_int};

/// How long a download waits for PX4's HOME_POSITION (wall clock).
const HOME_WAIT: Duration = Duration::from_secs(1);

/// How a vehicle numbers its mission items.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flavour {
    /// Item 0 is the first item (PX4, and this SITL).
    Px4,
    /// Item 0 is home; the mission starts at 1.
    ArduPilot,
}

impl Flavour {
    /// The flavour of a vehicle whose HEARTBEAT names `autopilot`.
    pub fn of(autopilot: MavAutopilot) -> Flavour {
        match autopilot {
            MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA => Flavour::ArduPilot,
            _ => Flavour::Px4,
        }
    }

    /// Items before the first of the plan's mission.
    fn offset(self) -> u16 {
        match self {
            Flavour::Px4 => 0,
            Flavour::ArduPilot => 1,
        }
    }
}

/// The three parts of a plan, in the order they are uploaded (the mission is judged against
/// the fence), each named as the pilot is told of it.
pub const PARTS: [(MavMissionType, &str); 3] = [
    (MavMissionType::MAV_MISSION_TYPE_FENCE, "fence"),
    (MavMissionType::MAV_MISSION_TYPE_RALLY, "rally points"),
    (MavMissionType::MAV_MISSION_TYPE_MISSION, "mission"),
];

/// The vehicle said no to a part of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused {
    /// The part, as [`PARTS`] names it.
    pub part: &'static str,
    pub result: MavMissionResult,
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the vehicle refused the {}: {:?}",
            self.part, self.result
        )
    }
}

/// The MISSION_ITEM_INTs of one part of `plan` for a vehicle of `flavour`.
pub fn part_items(
    plan: &Plan,
    mission_type: MavMissionType,
    flavour: Flavour,
    to: (u8, u8),
) -> Vec<MISSION_ITEM_INT_DATA> {
    use MavMissionType::*;
    let numbered = |items: Vec<crate::gcs::fence_items::PlanItem>| {
        items
            .iter()
            .enumerate()
            .map(|(seq, i)| i.to_int(seq as u16, mission_type, to))
            .collect()
    };
    match mission_type {
        MAV_MISSION_TYPE_FENCE => numbered(fence_items(&plan.fence)),
        MAV_MISSION_TYPE_RALLY => numbered(rally_items(&plan.rally)),
        _ => {
            let offset = flavour.offset();
            let mut items: Vec<_> = plan
                .mission
                .items
                .iter()
                .enumerate()
                .map(|(seq, item)| {
                    let mut m = item_to_int(item, seq as u16 + offset, to);
                    if m.command == MavCmd::MAV_CMD_DO_JUMP {
                        m.param1 += f32::from(offset);
                    }
                    m
                })
                .collect();
            if flavour == Flavour::ArduPilot {
                items.insert(0, home_item(plan.planned_home.as_ref(), to));
            }
            items
        }
    }
}

/// ArduPilot's item 0: the planned home (AMSL), or MAVProxy's 0,0,0 placeholder (the
/// vehicle sets its own home; what is sent here is not flown).
fn home_item(home: Option<&GlobalPosition>, to: (u8, u8)) -> MISSION_ITEM_INT_DATA {
    let (x, y, z) = match home {
        Some(h) => (
            deg_e7(h.lat_deg),
            deg_e7(h.lon_deg),
            match h.alt {
                Altitude::Amsl(a) => a as f32,
                Altitude::AboveHome(_) => 0.0,
            },
        ),
        None => (0, 0, 0.0),
    };
    MISSION_ITEM_INT_DATA {
        x,
        y,
        z,
        seq: 0,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: to.0,
        target_component: to.1,
        frame: MavFrame::MAV_FRAME_GLOBAL,
        autocontinue: 1,
        ..Default::default()
    }
}

/// Uploads the plan's fence, rally points and mission, in that order (an empty fence or
/// rally part is skipped; an empty mission is sent, clearing the vehicle's), each within
/// `timeout`; `progress(part, sent, total)` is told each item sent. `Some` when the vehicle
/// refused a part: the parts after it are not sent.
pub fn upload_plan(
    conn: &mut Connection,
    plan: &Plan,
    flavour: Flavour,
    timeout: Duration,
    progress: &mut impl FnMut(&str, usize, usize),
) -> Result<Option<Refused>, ClientError> {
    let to = (conn.vehicle_system(), AUTOPILOT_COMPONENT);
    for (mission_type, part) in PARTS {
        let items = part_items(plan, mission_type, flavour, to);
        if items.is_empty() && mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            continue;
        }
        let up = mission::upload(conn, mission_type, &items, timeout, &mut |sent, total| {
            progress(part, sent, total)
        })?;
        if up.result != MavMissionResult::MAV_MISSION_ACCEPTED {
            return Ok(Some(Refused {
                part,
                result: up.result,
            }));
        }
    }
    Ok(None)
}

/// Why a downloaded plan is not one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DownloadError {
    #[error("{0}")]
    Refused(Refused),
    #[error("the vehicle's {part} item {seq}: {why}")]
    Item {
        part: &'static str,
        seq: u16,
        why: String,
    },
}

/// Downloads the vehicle's mission, fence and rally points into a plan (ArduPilot's home,
/// item 0, as its planned home), each part within `timeout`.
pub fn download_plan(
    conn: &mut Connection,
    flavour: Flavour,
    timeout: Duration,
) -> Result<Result<Plan, DownloadError>, ClientError> {
    let mut plan = Plan::default();
    for (mission_type, part) in PARTS {
        let items = match mission::download(conn, mission_type, timeout)? {
            Downloaded::Items(items) => items,
            Downloaded::Refused(result) => {
                return Ok(Err(DownloadError::Refused(Refused { part, result })));
            }
        };
        if let Err(e) = fill(&mut plan, mission_type, part, items, flavour) {
            return Ok(Err(e));
        }
    }
    if flavour == Flavour::Px4 {
        plan.planned_home = home_position(conn)?;
    }
    Ok(Ok(plan))
}

/// PX4 keeps home apart from the mission: its HOME_POSITION (asked for, as a stream may be
/// thinned), or `None` from a vehicle that sends none within [`HOME_WAIT`].
fn home_position(conn: &mut Connection) -> Result<Option<GlobalPosition>, ClientError> {
    conn.request_message(HOME_POSITION_DATA::ID)?;
    match conn.wait_for("HOME_POSITION", HOME_WAIT, |m| match m {
        Message::HOME_POSITION(h) => Some(GlobalPosition {
            lat_deg: deg_from_e7(h.latitude),
            lon_deg: deg_from_e7(h.longitude),
            alt: Altitude::Amsl(f64::from(h.altitude) * 1e-3),
        }),
        _ => None,
    }) {
        Ok(home) => Ok(Some(home)),
        Err(ClientError::TimedOut { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

/// Puts one downloaded part into `plan`.
pub fn fill(
    plan: &mut Plan,
    mission_type: MavMissionType,
    part: &'static str,
    mut items: Vec<MISSION_ITEM_INT_DATA>,
    flavour: Flavour,
) -> Result<(), DownloadError> {
    use MavMissionType::*;
    let bad = |seq: u16, why: String| DownloadError::Item { part, seq, why };
    let total = items.len();
    match mission_type {
        MAV_MISSION_TYPE_FENCE => {
            let mut fence = FenceBuilder::default();
            for m in &items {
                fence
                    .push(m.seq, total, &Raw::from_int(m))
                    .map_err(|e| bad(m.seq, e.to_string()))?;
            }
            plan.fence = fence.finish().fence;
        }
        MAV_MISSION_TYPE_RALLY => {
            for m in &items {
                let p = rally_point(&Raw::from_int(m)).map_err(|e| bad(m.seq, e.to_string()))?;
                plan.rally.push(p);
            }
        }
        _ => {
            let offset = flavour.offset();
            if flavour == Flavour::ArduPilot && !items.is_empty() {
                let home = items.remove(0);
                if home.x != 0 || home.y != 0 {
                    plan.planned_home = Some(GlobalPosition {
                        lat_deg: deg_from_e7(home.x),
                        lon_deg: deg_from_e7(home.y),
                        alt: Altitude::Amsl(f64::from(home.z)),
                    });
                }
            }
            let count = items.len();
            for m in &mut items {
                if m.command == MavCmd::MAV_CMD_DO_JUMP {
                    m.param1 -= f32::from(offset);
                }
                let item = item_from_int(m, count).map_err(|e| bad(m.seq, e.to_string()))?;
                plan.mission.items.push(item);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use missions::{Mission, MissionItem, Waypoint};

    fn wp(lat_deg: f64) -> MissionItem {
        MissionItem::Waypoint(Waypoint {
            position: GlobalPosition {
                lat_deg,
                lon_deg: 8.5,
                alt: Altitude::AboveHome(10.0),
            },
            hold_s: 0.0,
            acceptance_radius_m: None,
            yaw_deg: None,
        })
    }

    /// Two waypoints and a jump back to the first, twice.
    fn looped() -> Plan {
        Plan {
            mission: Mission {
                items: vec![
                    wp(47.0),
                    wp(47.001),
                    MissionItem::Jump {
                        target: 0,
                        repeat: 2,
                    },
                ],
            },
            planned_home: Some(GlobalPosition {
                lat_deg: 46.9,
                lon_deg: 8.4,
                alt: Altitude::Amsl(488.0),
            }),
            ..Plan::default()
        }
    }

    #[test]
    fn px4_numbers_from_the_first_item_and_ardupilot_from_home() {
        let plan = looped();
        let mission = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let px4 = part_items(&plan, mission, Flavour::Px4, (1, 1));
        assert_eq!(px4.iter().map(|m| m.seq).collect::<Vec<_>>(), [0, 1, 2]);
        assert_eq!(px4[2].command, MavCmd::MAV_CMD_DO_JUMP);
        assert_eq!(px4[2].param1, 0.0);

        let ap = part_items(&plan, mission, Flavour::ArduPilot, (1, 1));
        assert_eq!(ap.iter().map(|m| m.seq).collect::<Vec<_>>(), [0, 1, 2, 3]);
        assert_eq!(
            (ap[0].x, ap[0].y, ap[0].z),
            (469_000_000, 84_000_000, 488.0)
        );
        assert_eq!(ap[1].x, px4[0].x);
        assert_eq!(ap[3].command, MavCmd::MAV_CMD_DO_JUMP);
        assert_eq!(ap[3].param1, 1.0, "the jump's target moves with its item");
    }

    #[test]
    fn each_flavour_reads_back_what_it_was_sent() {
        let plan = looped();
        let mission = MavMissionType::MAV_MISSION_TYPE_MISSION;
        for flavour in [Flavour::Px4, Flavour::ArduPilot] {
            let items = part_items(&plan, mission, flavour, (1, 1));
            let mut back = Plan::default();
            fill(&mut back, mission, "mission", items, flavour).expect("valid items");
            assert_eq!(back.mission, plan.mission, "{flavour:?}");
            let want_home = (flavour == Flavour::ArduPilot)
                .then_some(plan.planned_home)
                .flatten();
            assert_eq!(back.planned_home, want_home, "{flavour:?}");
        }
    }

    #[test]
    fn ardupilot_placeholder_home_is_no_planned_home() {
        let mut plan = looped();
        plan.planned_home = None;
        let mission = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let items = part_items(&plan, mission, Flavour::ArduPilot, (1, 1));
        assert_eq!((items[0].x, items[0].y, items[0].z), (0, 0, 0.0));
        let mut back = Plan::default();
        fill(&mut back, mission, "mission", items, Flavour::ArduPilot).expect("valid");
        assert_eq!(back.planned_home, None);
        assert_eq!(back.mission, plan.mission);
    }
}
