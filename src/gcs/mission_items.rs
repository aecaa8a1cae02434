//! MISSION_ITEM_INT (and the legacy MISSION_ITEM) to and from `missions::MissionItem`, with
//! PX4's meanings: seq 0 is the first real item, and refusals are MAV_MISSION_RESULTs.
//!
//! The meaning of an item's numbers is `missions`' ([`RawItem`], [`MissionItem::from_raw`],
//! [`MissionItem::to_raw`]); here are only the wire's forms: 1e7 degrees, MAVLink's enums,
//! MISSION_ACK results and the pilot's text. Upload accepts the forms QGroundControl and
//! MAVSDK send; download emits one canonical form per item, so an item uploaded in that form
//! comes back unchanged.

// common.xml marks MISSION_ITEM deprecated and the *_INT global frames superseded, but the
// protocol must still accept MISSION_ITEM, and MAVSDK refuses a downloaded waypoint in any
// frame but GLOBAL_RELATIVE_ALT_INT.
#![allow(deprecated)]

use mavlink_io::mavlink::dialects::common::{
    MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA, MavCmd, MavFrame, MavMissionResult, MavMissionType,
};
use mavlink_io::units::{deg_e7, deg_from_e7};
use missions::mav::frame;
use missions::{ItemError, MissionItem, RawItem, validate_item};
use num_traits::FromPrimitive;
// What the tests speak of.
#[cfg(test)]
use missions::{Altitude, PayloadCommand};

/// Why an item is refused: what the pilot is told; [`Refusal::result`] is the MISSION_ACK.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("{0:?} is not supported")]
    Command(MavCmd),
    #[error("{command:?} is not supported in frame {frame:?}")]
    Frame { command: MavCmd, frame: MavFrame },
    /// NAV_DELAY's other form: param1 −1, wait until the hour, minute and second in params
    /// 2–4 (PX4 reads it; no clock of the day here to read it against).
    #[error("NAV_DELAY until a time of day is not supported")]
    DelayUntilTimeOfDay,
    #[error(transparent)]
    Item(#[from] ItemError),
}

impl Refusal {
    /// `missions`' refusal of an item that came as `command` in `frame`, named as MAVLink
    /// names them.
    fn of(why: missions::Refusal, command: MavCmd, frame: MavFrame) -> Self {
        match why {
            missions::Refusal::Command(_) => Refusal::Command(command),
            missions::Refusal::Frame { .. } => Refusal::Frame { command, frame },
            missions::Refusal::DelayUntilTimeOfDay => Refusal::DelayUntilTimeOfDay,
            missions::Refusal::Item(e) => Refusal::Item(e),
        }
    }

    /// The MAV_MISSION_RESULT that refuses the item.
    pub fn result(&self) -> MavMissionResult {
        match self {
            Refusal::Command(_) | Refusal::DelayUntilTimeOfDay => {
                MavMissionResult::MAV_MISSION_UNSUPPORTED
            }
            Refusal::Frame { .. } => MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
            Refusal::Item(e) => item_error_result(e),
        }
    }
}

fn checked(
    raw: &RawItem,
    command: MavCmd,
    frame: MavFrame,
    count: usize,
) -> Result<MissionItem, Refusal> {
    let item = MissionItem::from_raw(raw).map_err(|why| Refusal::of(why, command, frame))?;
    validate_item(&item, count)?;
    Ok(item)
}

/// The item a MISSION_ITEM_INT describes, as item of a mission of `count` items, or why it
/// is refused.
pub fn item_from_int(m: &MISSION_ITEM_INT_DATA, count: usize) -> Result<MissionItem, Refusal> {
    // Every frame we accept here is global, and MISSION_ITEM_INT carries 1e7 degrees in
    // the non-INT global frames too (what QGC sends, and what PX4 reads).
    let raw = RawItem {
        command: m.command as u16,
        frame: m.frame as u8,
        params: [m.param1, m.param2, m.param3, m.param4].map(f64::from),
        lat_deg: deg_from_e7(m.x),
        lon_deg: deg_from_e7(m.y),
        x: m.x as f64,
        y: m.y as f64,
        z: m.z as f64,
    };
    checked(&raw, m.command, m.frame, count)
}

/// The item a legacy MISSION_ITEM (float degrees in x/y) describes; as [`item_from_int`].
pub fn item_from_float(m: &MISSION_ITEM_DATA, count: usize) -> Result<MissionItem, Refusal> {
    let raw = RawItem::with_xy_in_degrees(
        m.command as u16,
        m.frame as u8,
        [m.param1, m.param2, m.param3, m.param4].map(f64::from),
        [m.x, m.y, m.z].map(f64::from),
    );
    checked(&raw, m.command, m.frame, count)
}

/// The MAV_MISSION_RESULT naming the field a shared check refused.
pub fn item_error_result(e: &ItemError) -> MavMissionResult {
    use MavMissionResult::*;
    match e {
        ItemError::Latitude(_) => MAV_MISSION_INVALID_PARAM5_X,
        ItemError::Longitude(_) => MAV_MISSION_INVALID_PARAM6_Y,
        ItemError::Altitude(_) => MAV_MISSION_INVALID_PARAM7,
        ItemError::JumpTarget { .. } => MAV_MISSION_INVALID_PARAM1,
        // The names `missions::validate_item` and `MissionItem::from_raw` give, where each
        // item keeps that value.
        ItemError::Param { name, .. } => match *name {
            "hold" | "loiter time" | "delay" | "jump target" => MAV_MISSION_INVALID_PARAM1,
            "acceptance radius" | "speed" | "repeat" => MAV_MISSION_INVALID_PARAM2,
            "yaw" => MAV_MISSION_INVALID_PARAM4,
            _ => MAV_MISSION_INVALID,
        },
    }
}

/// MAVLink's command for a number `missions` writes. Every such number is one of
/// `missions::mav::cmd`'s, each checked against `MavCmd` in this module's tests, so the
/// fallback is never taken.
fn mav_cmd(command: u16) -> MavCmd {
    MavCmd::from_u16(command).unwrap_or(MavCmd::DEFAULT)
}

/// MAVLink's frame for a number `missions` writes; as [`mav_cmd`].
fn mav_frame(frame: u8) -> MavFrame {
    MavFrame::from_u8(frame).unwrap_or(MavFrame::DEFAULT)
}

/// MAVLink's command for each payload command.
#[cfg(test)]
fn payload_cmd(c: PayloadCommand) -> MavCmd {
    mav_cmd(c.command())
}

/// Item `seq` as MISSION_ITEM_INT for a download by `to` (sysid, compid), in
/// [`MissionItem::to_raw`]'s canonical form: positions in 1e7 degrees; in MAV_FRAME_MISSION
/// x and y as they came, rounded to whole numbers (which they are when they came in
/// MISSION_ITEM_INT; `as` saturates, NaN to 0, for what a legacy MISSION_ITEM may carry).
pub fn item_to_int(item: &MissionItem, seq: u16, to: (u8, u8)) -> MISSION_ITEM_INT_DATA {
    let raw = item.to_raw();
    let (x, y) = if raw.frame == frame::MISSION {
        (raw.x.round() as i32, raw.y.round() as i32)
    } else {
        // Validated items are within ±180°, well inside i32 at 1e7.
        (deg_e7(raw.lat_deg), deg_e7(raw.lon_deg))
    };
    let [param1, param2, param3, param4] = raw.params.map(|p| p as f32);
    MISSION_ITEM_INT_DATA {
        param1,
        param2,
        param3,
        param4,
        x,
        y,
        z: raw.z as f32,
        seq,
        command: mav_cmd(raw.command),
        target_system: to.0,
        target_component: to.1,
        frame: mav_frame(raw.frame),
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

#[cfg(test)]
mod tests;
