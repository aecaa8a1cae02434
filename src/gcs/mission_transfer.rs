//! The MAVLink mission protocol on one GCS/API link (SPEC §4): upload, download and clear
//! for each mission_type — MISSION, FENCE and RALLY, each stored apart (an upload of one never
//! touches another) — and set-current for the mission. Pure: the caller passes the wall
//! clock in (transfer time-outs wait on a client, so they count wall time) and sends what
//! lands in `out` to the peer that spoke.
//!
//! A complete upload is judged before it is acknowledged ([`Onboard::judge`]: the vehicle's
//! geofence and feasibility checks), so a refused one gets its MISSION_ACK and the vehicle
//! keeps what it had.
//!
//! Time-outs and retries are the protocol's recommended ones (mavlink.io, "Mission Protocol —
//! Timeouts and Retries"): an item not arriving within 250 ms is requested again, up to 5
//! times; then the upload is cancelled with MAV_MISSION_OPERATION_CANCELLED and the vehicle
//! keeps its old mission.

// MISSION_ITEM and MISSION_REQUEST are deprecated in common.xml; the protocol still asks that
// they be served.
#![allow(deprecated)]

use autopilot::status::{MissionState as VehicleMissionState, MissionStatus};
use mavlink_io::Message;
use mavlink_io::mavlink::Message as _;
use mavlink_io::mavlink::dialects::common::{
    MISSION_ACK_DATA, MISSION_COUNT_DATA, MISSION_CURRENT_DATA, MISSION_ITEM_DATA,
    MISSION_ITEM_INT_DATA, MISSION_ITEM_REACHED_DATA, MISSION_REQUEST_DATA,
    MISSION_REQUEST_INT_DATA, MavMissionResult, MavMissionType, MavSeverity, MissionState,
};
use missions::{Fence, GlobalPosition, MAX_ITEMS, Mission, MissionItem};

use super::fence_items::{
    FenceBuilder, MAX_FENCE_ITEMS, MAX_RALLY_POINTS, PlanRefusal, Raw, ReceivedFence, fence_items,
    rally_items, rally_point,
};
use super::mission_items::{item_from_float, item_from_int, item_to_int};
use super::service::statustext;

/// An expected item not in within this long is requested again, µs of wall time.
pub const ITEM_TIMEOUT_US: u64 = 250_000;
/// Re-requests of one item before the upload is given up.
pub const MAX_RETRIES: u8 = 5;
/// A download with no request for this long is forgotten: the GCS's own give-up time
/// (the protocol's default 1500 ms time-out, tried 1 + 5 times).
pub const DOWNLOAD_IDLE_US: u64 = 9_000_000;
/// MAV_COMP_ID_MISSIONPLANNER: PX4 takes mission messages addressed to it as its own.
const COMP_ID_MISSIONPLANNER: u8 = 190;

/// The three things the protocol carries, each stored apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Mission,
    Fence,
    Rally,
}

impl Part {
    fn of(t: MavMissionType) -> Option<Part> {
        match t {
            MavMissionType::MAV_MISSION_TYPE_MISSION => Some(Part::Mission),
            MavMissionType::MAV_MISSION_TYPE_FENCE => Some(Part::Fence),
            MavMissionType::MAV_MISSION_TYPE_RALLY => Some(Part::Rally),
            MavMissionType::MAV_MISSION_TYPE_ALL => None,
        }
    }

    /// Its mission_type on the wire.
    pub fn wire(self) -> MavMissionType {
        match self {
            Part::Mission => MavMissionType::MAV_MISSION_TYPE_MISSION,
            Part::Fence => MavMissionType::MAV_MISSION_TYPE_FENCE,
            Part::Rally => MavMissionType::MAV_MISSION_TYPE_RALLY,
        }
    }

    /// What a pilot calls one of its items.
    pub fn item_name(self) -> &'static str {
        match self {
            Part::Mission => "Mission item",
            Part::Fence => "Fence item",
            Part::Rally => "Rally point",
        }
    }

    /// The most items it holds (NO_SPACE beyond).
    fn max_items(self) -> usize {
        match self {
            Part::Mission => MAX_ITEMS,
            Part::Fence => MAX_FENCE_ITEMS,
            Part::Rally => MAX_RALLY_POINTS,
        }
    }
}

/// A complete upload, its items checked one by one.
#[derive(Debug, Clone, PartialEq)]
pub enum Uploaded {
    Mission(Mission),
    Fence(ReceivedFence),
    Rally(Vec<GlobalPosition>),
}

/// Why an upload is refused at item `seq`: its MISSION_ACK result and what a pilot reads.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused {
    pub seq: u16,
    pub result: MavMissionResult,
    pub why: String,
}

/// What is on board, for downloads, and the vehicle's judgement of a complete upload.
pub struct Onboard<'a> {
    pub mission: &'a Mission,
    pub fence: &'a Fence,
    pub rally: &'a [GlobalPosition],
    /// `Err` refuses a complete upload (the vehicle keeps what it had).
    pub judge: &'a dyn Fn(&Uploaded) -> Result<(), Refused>,
}

impl Onboard<'_> {
    /// Item `seq` of `part`, addressed to `to`.
    fn item(&self, part: Part, seq: u16, to: (u8, u8)) -> Option<MISSION_ITEM_INT_DATA> {
        match part {
            Part::Mission => self
                .mission
                .items
                .get(seq as usize)
                .map(|item| item_to_int(item, seq, to)),
            _ => self.items(part, to).into_iter().nth(seq as usize),
        }
    }

    /// `part` as the items a download serves, addressed to `to`.
    fn items(&self, part: Part, to: (u8, u8)) -> Vec<MISSION_ITEM_INT_DATA> {
        match part {
            Part::Mission => self
                .mission
                .items
                .iter()
                .enumerate()
                .map(|(seq, item)| item_to_int(item, seq as u16, to))
                .collect(),
            Part::Fence | Part::Rally => {
                let items = match part {
                    Part::Fence => fence_items(self.fence),
                    _ => rally_items(self.rally),
                };
                items
                    .iter()
                    .enumerate()
                    .map(|(seq, it)| it.to_int(seq as u16, part.wire(), to))
                    .collect()
            }
        }
    }
}

/// Each part's plan id: MISSION_CURRENT's mission_id, fence_id and rally_points_id, and the
/// opaque_id of a download's MISSION_COUNT. A ground station that keeps a copy compares it to
/// know whether the copy is still what is on board, without downloading.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlanIds {
    pub mission: u32,
    pub fence: u32,
    pub rally: u32,
}

impl Onboard<'_> {
    /// What is on board, by id.
    pub fn ids(&self) -> PlanIds {
        let id = |part| plan_id(&self.items(part, (0, 0)));
        PlanIds {
            mission: id(Part::Mission),
            fence: id(Part::Fence),
            rally: id(Part::Rally),
        }
    }
}

/// The id of a part that a download serves as `items`: a hash of every field but the
/// addressee, so the same plan has the same id whoever uploaded it (and, from one build,
/// whenever); 0 (the protocol's "no plan") for none.
pub fn plan_id(items: &[MISSION_ITEM_INT_DATA]) -> u32 {
    use std::hash::{Hash, Hasher};
    if items.is_empty() {
        return 0;
    }
    let mut h = std::hash::DefaultHasher::new();
    for i in items {
        (
            i.seq,
            i.frame as u32,
            i.command as u32,
            i.current,
            i.autocontinue,
        )
            .hash(&mut h);
        (i.x, i.y, i.mission_type as u32).hash(&mut h);
        for p in [i.param1, i.param2, i.param3, i.param4, i.z] {
            p.to_bits().hash(&mut h);
        }
    }
    // Folded to 32 bits, never 0.
    let wide = h.finish();
    ((wide ^ (wide >> 32)) as u32).max(1)
}

/// What the vehicle must do after a message.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionEvent {
    /// A complete upload, checked and judged, replaces what was on board of its part.
    Uploaded(Uploaded),
    /// A part is now empty (`None`: every part, MAV_MISSION_TYPE_ALL).
    Cleared(Option<Part>),
    /// Continue the mission at this item (in range of the current mission).
    SetCurrent(u16),
    /// An upload was refused (the peer has its MISSION_ACK): tell the pilot why. The
    /// vehicle keeps what it had.
    Refused { part: Part, refused: Refused },
}

/// The items of an upload so far.
enum Building {
    Mission(Vec<MissionItem>),
    Fence(FenceBuilder),
    Rally(Vec<GlobalPosition>),
}

/// An upload in progress: who sends it, of what, how many items, what has arrived.
struct Upload {
    peer: (u8, u8),
    part: Part,
    count: u16,
    received: u16,
    items: Building,
    /// When the expected item was last requested, wall µs.
    requested_us: u64,
    retries: u8,
}

/// A download in progress: the part as it was when the peer asked for the list, so one
/// replaced meanwhile (from another link) does not reach it half old, half new.
struct Download {
    peer: (u8, u8),
    part: Part,
    items: Vec<MISSION_ITEM_INT_DATA>,
    last_us: u64,
}

/// The last accepted upload, to acknowledge again if the peer missed the ACK and resends
/// its last item.
struct Accepted {
    peer: (u8, u8),
    part: Part,
    last_seq: u16,
    at_us: u64,
}

/// One item as it came, in either message.
enum Incoming<'a> {
    Int(&'a MISSION_ITEM_INT_DATA),
    Float(&'a MISSION_ITEM_DATA),
}

/// The mission protocol's state on one link.
pub struct MissionTransfer {
    system_id: u8,
    component_id: u8,
    upload: Option<Upload>,
    download: Option<Download>,
    accepted: Option<Accepted>,
}

fn ack(to: (u8, u8), result: MavMissionResult, mission_type: MavMissionType) -> Message {
    Message::MISSION_ACK(MISSION_ACK_DATA {
        target_system: to.0,
        target_component: to.1,
        mavtype: result,
        mission_type,
        opaque_id: 0,
    })
}

fn request(to: (u8, u8), seq: u16, mission_type: MavMissionType) -> Message {
    Message::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: to.0,
        target_component: to.1,
        mission_type,
    })
}

fn count(to: (u8, u8), items: &[MISSION_ITEM_INT_DATA], mission_type: MavMissionType) -> Message {
    Message::MISSION_COUNT(MISSION_COUNT_DATA {
        count: u16::try_from(items.len()).unwrap_or(u16::MAX),
        target_system: to.0,
        target_component: to.1,
        mission_type,
        opaque_id: plan_id(items),
    })
}

impl MissionTransfer {
    /// The protocol for the vehicle `system_id`/`component_id`, idle.
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Self {
            system_id,
            component_id,
            upload: None,
            download: None,
            accepted: None,
        }
    }

    fn is_for(&self, target_system: u8, target_component: u8) -> bool {
        (target_system == 0 || target_system == self.system_id)
            && (target_component == 0
                || target_component == self.component_id
                || target_component == COMP_ID_MISSIONPLANNER)
    }

    /// A message from `from` (sysid, compid of the sender from the MAVLink header);
    /// `onboard` is what the vehicle holds (for downloads) and its judge of uploads,
    /// `wall_us` the wall clock. Appends to `out` the messages to send to that peer; returns
    /// what the vehicle must do.
    pub fn handle(
        &mut self,
        from: (u8, u8),
        msg: &Message,
        onboard: &Onboard,
        wall_us: u64,
        out: &mut Vec<Message>,
    ) -> Option<MissionEvent> {
        // Every mission message names its target; only ours (or broadcast) are handled.
        let target = msg.target_system_id().zip(msg.target_component_id());
        if !target.is_some_and(|(system, component)| self.is_for(system, component)) {
            return None;
        }
        match msg {
            Message::MISSION_COUNT(m) => self.on_count(from, m.count, m.mission_type, wall_us, out),
            Message::MISSION_ITEM_INT(m) => {
                self.on_item(from, Incoming::Int(m), onboard, wall_us, out)
            }
            Message::MISSION_ITEM(m) => {
                self.on_item(from, Incoming::Float(m), onboard, wall_us, out)
            }
            Message::MISSION_REQUEST_LIST(m) => {
                self.on_request_list(from, m.mission_type, onboard, wall_us, out);
                None
            }
            // Legacy MISSION_REQUEST is answered with MISSION_ITEM_INT, as the protocol asks.
            Message::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq, mission_type, ..
            })
            | Message::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq, mission_type, ..
            }) => {
                self.on_request(from, *seq, *mission_type, onboard, wall_us, out);
                None
            }
            Message::MISSION_ACK(m) => {
                self.on_ack(from, m.mission_type);
                None
            }
            Message::MISSION_CLEAR_ALL(m) => self.on_clear(from, m.mission_type, out),
            Message::MISSION_SET_CURRENT(m) => {
                let current = onboard.mission;
                if (m.seq as usize) < current.items.len() {
                    return Some(MissionEvent::SetCurrent(m.seq));
                }
                // Out of range: said, as PX4 does; MISSION_CURRENT stays as it was.
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!(
                        "Mission item {} not in the list ({} items)",
                        m.seq,
                        current.items.len()
                    ),
                ));
                None
            }
            _ => None,
        }
    }

    /// Retries and time-outs; call often with the wall clock.
    pub fn tick(&mut self, wall_us: u64, out: &mut Vec<Message>) {
        if let Some(up) = &self.upload
            && wall_us.saturating_sub(up.requested_us) >= ITEM_TIMEOUT_US
        {
            self.request_again(wall_us, out);
        }
        if let Some(d) = &self.download
            && wall_us.saturating_sub(d.last_us) >= DOWNLOAD_IDLE_US
        {
            self.download = None;
        }
        if let Some(a) = &self.accepted
            && wall_us.saturating_sub(a.at_us) >= DOWNLOAD_IDLE_US
        {
            self.accepted = None;
        }
    }

    /// Whether an upload is in progress.
    pub fn uploading(&self) -> bool {
        self.upload.is_some()
    }

    /// Requests the expected item again, or cancels the upload once the retries are spent.
    fn request_again(&mut self, wall_us: u64, out: &mut Vec<Message>) {
        let Some(up) = &mut self.upload else {
            return;
        };
        if up.retries >= MAX_RETRIES {
            out.push(ack(
                up.peer,
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                up.part.wire(),
            ));
            self.upload = None;
            return;
        }
        up.retries += 1;
        up.requested_us = wall_us;
        out.push(request(up.peer, up.received, up.part.wire()));
    }

    fn on_count(
        &mut self,
        from: (u8, u8),
        n: u16,
        mission_type: MavMissionType,
        wall_us: u64,
        out: &mut Vec<Message>,
    ) -> Option<MissionEvent> {
        use MavMissionResult::*;
        let Some(part) = Part::of(mission_type) else {
            out.push(ack(from, MAV_MISSION_UNSUPPORTED, mission_type));
            return None;
        };
        if self.upload.as_ref().is_some_and(|up| up.peer != from) {
            // Another peer's upload is under way on this link: busy, as PX4 answers.
            out.push(ack(from, MAV_MISSION_ERROR, mission_type));
            return None;
        }
        // A new MISSION_COUNT from the uploading peer starts its upload over.
        self.upload = None;
        self.accepted = None;
        if n == 0 {
            out.push(ack(from, MAV_MISSION_ACCEPTED, mission_type));
            return Some(MissionEvent::Cleared(Some(part)));
        }
        if n as usize > part.max_items() {
            out.push(ack(from, MAV_MISSION_NO_SPACE, mission_type));
            return None;
        }
        let items = match part {
            Part::Mission => Building::Mission(Vec::with_capacity(n as usize)),
            Part::Fence => Building::Fence(FenceBuilder::default()),
            Part::Rally => Building::Rally(Vec::with_capacity(n as usize)),
        };
        self.upload = Some(Upload {
            peer: from,
            part,
            count: n,
            received: 0,
            items,
            requested_us: wall_us,
            retries: 0,
        });
        out.push(request(from, 0, mission_type));
        None
    }

    fn on_item(
        &mut self,
        from: (u8, u8),
        item: Incoming,
        onboard: &Onboard,
        wall_us: u64,
        out: &mut Vec<Message>,
    ) -> Option<MissionEvent> {
        use MavMissionResult::*;
        let (seq, mission_type) = match item {
            Incoming::Int(m) => (m.seq, m.mission_type),
            Incoming::Float(m) => (m.seq, m.mission_type),
        };
        let Some(part) = Part::of(mission_type) else {
            out.push(ack(from, MAV_MISSION_UNSUPPORTED, mission_type));
            return None;
        };
        let Some(up) = self
            .upload
            .as_mut()
            .filter(|up| up.peer == from && up.part == part)
        else {
            // The peer missed our final ACK and sends its last item again: ACK again.
            if self
                .accepted
                .as_ref()
                .is_some_and(|a| a.peer == from && a.part == part && a.last_seq == seq)
            {
                out.push(ack(from, MAV_MISSION_ACCEPTED, mission_type));
            } else if self.upload.as_ref().is_some_and(|up| up.peer == from) {
                // An item of another mission_type than the upload's: PX4 answers an error.
                out.push(ack(from, MAV_MISSION_ERROR, mission_type));
            }
            return None;
        };
        let expected = up.received;
        if seq < expected {
            // A duplicate of an item we already have.
            return None;
        }
        if seq > expected {
            self.request_again(wall_us, out);
            return None;
        }
        if let Err(refused) = take_item(up, seq, &item) {
            out.push(ack(from, refused.result, mission_type));
            self.upload = None;
            return Some(MissionEvent::Refused { part, refused });
        }
        up.received += 1;
        if up.received < up.count {
            up.requested_us = wall_us;
            up.retries = 0;
            out.push(request(from, seq + 1, mission_type));
            return None;
        }
        let done = self.upload.take()?;
        let uploaded = match done.items {
            Building::Mission(items) => Uploaded::Mission(Mission { items }),
            Building::Fence(b) => Uploaded::Fence(b.finish()),
            Building::Rally(points) => Uploaded::Rally(points),
        };
        if let Err(refused) = (onboard.judge)(&uploaded) {
            out.push(ack(from, refused.result, mission_type));
            return Some(MissionEvent::Refused { part, refused });
        }
        // A download snapshot from before is of something that no longer exists.
        if self.download.as_ref().is_some_and(|d| d.part == part) {
            self.download = None;
        }
        self.accepted = Some(Accepted {
            peer: from,
            part,
            last_seq: seq,
            at_us: wall_us,
        });
        out.push(ack(from, MAV_MISSION_ACCEPTED, mission_type));
        Some(MissionEvent::Uploaded(uploaded))
    }

    fn on_request_list(
        &mut self,
        from: (u8, u8),
        mission_type: MavMissionType,
        onboard: &Onboard,
        wall_us: u64,
        out: &mut Vec<Message>,
    ) {
        let Some(part) = Part::of(mission_type) else {
            out.push(ack(
                from,
                MavMissionResult::MAV_MISSION_UNSUPPORTED,
                mission_type,
            ));
            return;
        };
        let items = onboard.items(part, from);
        out.push(count(from, &items, mission_type));
        self.download = Some(Download {
            peer: from,
            part,
            items,
            last_us: wall_us,
        });
    }

    fn on_request(
        &mut self,
        from: (u8, u8),
        seq: u16,
        mission_type: MavMissionType,
        onboard: &Onboard,
        wall_us: u64,
        out: &mut Vec<Message>,
    ) {
        use MavMissionResult::*;
        let Some(part) = Part::of(mission_type) else {
            out.push(ack(from, MAV_MISSION_UNSUPPORTED, mission_type));
            return;
        };
        // A request with no list asked for first is served from what is on board, as PX4.
        let listed = match &mut self.download {
            Some(d) if d.peer == from && d.part == part => {
                d.last_us = wall_us;
                d.items.get(seq as usize).cloned()
            }
            _ => onboard.item(part, seq, from),
        };
        match listed {
            Some(item) => out.push(Message::MISSION_ITEM_INT(item)),
            None => {
                out.push(ack(from, MAV_MISSION_INVALID_SEQUENCE, mission_type));
                if self
                    .download
                    .as_ref()
                    .is_some_and(|d| d.peer == from && d.part == part)
                {
                    self.download = None;
                }
            }
        }
    }

    fn on_ack(&mut self, from: (u8, u8), mission_type: MavMissionType) {
        let Some(part) = Part::of(mission_type) else {
            return;
        };
        // The GCS's ACK ends its download; during its upload it cancels (old part kept).
        if self
            .download
            .as_ref()
            .is_some_and(|d| d.peer == from && d.part == part)
        {
            self.download = None;
        }
        if self
            .upload
            .as_ref()
            .is_some_and(|up| up.peer == from && up.part == part)
        {
            self.upload = None;
        }
    }

    fn on_clear(
        &mut self,
        from: (u8, u8),
        mission_type: MavMissionType,
        out: &mut Vec<Message>,
    ) -> Option<MissionEvent> {
        out.push(ack(
            from,
            MavMissionResult::MAV_MISSION_ACCEPTED,
            mission_type,
        ));
        let part = Part::of(mission_type);
        let touched = |p: Part| part.is_none_or(|q| q == p);
        if self
            .upload
            .as_ref()
            .is_some_and(|up| up.peer == from && touched(up.part))
        {
            self.upload = None;
        }
        if self.accepted.as_ref().is_some_and(|a| touched(a.part)) {
            self.accepted = None;
        }
        Some(MissionEvent::Cleared(part))
    }
}

/// Checks item `seq` of `up` and adds it, or says why it is refused.
fn take_item(up: &mut Upload, seq: u16, item: &Incoming) -> Result<(), Refused> {
    let total = up.count as usize;
    let refused = |result, why: String| Refused { seq, result, why };
    let plan = |e: PlanRefusal| refused(e.result(), e.to_string());
    let raw = || match item {
        Incoming::Int(m) => Raw::from_int(m),
        Incoming::Float(m) => Raw::from_float(m),
    };
    match &mut up.items {
        Building::Mission(items) => {
            let converted = match item {
                Incoming::Int(m) => item_from_int(m, total),
                Incoming::Float(m) => item_from_float(m, total),
            };
            let it = converted.map_err(|why| refused(why.result(), why.to_string()))?;
            items.push(it);
        }
        Building::Fence(b) => b.push(seq, total, &raw()).map_err(plan)?,
        Building::Rally(points) => points.push(rally_point(&raw()).map_err(plan)?),
    }
    Ok(())
}

/// MISSION_CURRENT for the vehicle's mission status and plan (streamed, and sent on
/// change).
pub fn mission_current(status: &MissionStatus, ids: PlanIds) -> Message {
    let (mission_state, mission_mode) = match status.state {
        VehicleMissionState::NoMission => (MissionState::MISSION_STATE_NO_MISSION, 0),
        VehicleMissionState::NotStarted => (MissionState::MISSION_STATE_NOT_STARTED, 0),
        // mission_mode: 1 = in a mode that executes mission items, 2 = suspended from it;
        // 0 = unknown, which is what the other states leave it.
        VehicleMissionState::Active => (MissionState::MISSION_STATE_ACTIVE, 1),
        VehicleMissionState::Paused => (MissionState::MISSION_STATE_PAUSED, 2),
        VehicleMissionState::Complete => (MissionState::MISSION_STATE_COMPLETE, 0),
    };
    // total: UINT16_MAX when there is no mission (0 would mean "not supported").
    let total = if status.count == 0 {
        u16::MAX
    } else {
        status.count
    };
    Message::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: status.current,
        total,
        mission_state,
        mission_mode,
        mission_id: ids.mission,
        fence_id: ids.fence,
        rally_points_id: ids.rally,
    })
}

/// MISSION_ITEM_REACHED for item `seq`.
pub fn mission_item_reached(seq: u16) -> Message {
    Message::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq })
}

#[cfg(test)]
mod tests;
