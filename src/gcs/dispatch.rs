//! What arrives on a GCS or API link, handed to whatever answers it: commands, parameters,
//! missions, modes, sticks, offboard setpoints, time sync, signing. Replies go back on the
//! link they came by; what only the server may do comes back as [`Effects`].

// SPEC §4 asks for messages and frames common.xml now marks superseded (SET_MODE, the
// *_INT global frames, BODY_NED, MISSION_ITEM): ground stations still send them.
#![allow(deprecated)]

use std::net::SocketAddr;

use autopilot::commander::{Command, CommandResult, Notice, Severity};
use autopilot::flight::Setpoint;
use autopilot::params::ParamStore;
use autopilot::vehicle::{FenceRefusal, Vehicle};
use mavlink_io::mavlink::MessageData;
use mavlink_io::mavlink::dialects::common::{
    AUTOPILOT_VERSION_DATA, AVAILABLE_MODES_DATA, CURRENT_MODE_DATA, HOME_POSITION_DATA,
    MESSAGE_INTERVAL_DATA, MavMissionResult, MavResult, MavType,
};
use mavlink_io::{Message, Received};

use crate::gcs::commands::{self, CommandRequest, Refusal, Request};
use crate::gcs::mission_transfer::{MissionEvent, Onboard, Part, Refused, Uploaded};
use crate::gcs::offboard::{self, FrameContext};
use crate::gcs::side::{AUTOPILOT_COMPONENT_ID, Effects, FailureForward, Gcs, WallTime};
use crate::gcs::{params, px4_mode, service};

/// Where a message came from: the link, the peer's address and its (system, component).
#[derive(Debug, Clone, Copy)]
struct Origin {
    link: usize,
    from: SocketAddr,
    sender: (u8, u8),
}

impl Gcs {
    /// Whether a message addressed to (`system`, `component`) is for this autopilot (0 is
    /// broadcast).
    fn for_us(&self, system: u8, component: u8) -> bool {
        (system == 0 || system == self.system_id)
            && (component == 0 || component == AUTOPILOT_COMPONENT_ID)
    }

    /// Handles one message that arrived on link `link`, changing `vehicle` and `store` as it
    /// asks (`now`: the wall clocks); returns what the server must do.
    pub fn on_message(
        &mut self,
        link: usize,
        (from, header, msg): Received,
        vehicle: &mut Vehicle,
        store: &mut ParamStore,
        now: WallTime,
    ) -> Effects {
        let at = Origin {
            link,
            from,
            sender: (header.system_id as u8, header.component_id),
        };
        let wall = now.client_us;
        let mut effects = Effects::default();
        match &msg {
            Message::HEARTBEAT(hb) if hb.mavtype == MavType::MAV_TYPE_GCS => {
                vehicle.on_gcs_heartbeat(wall);
            }
            Message::COMMAND_LONG(m) if self.for_us(m.target_system, m.target_component) => {
                effects = self.on_command(at, CommandRequest::from_long(m), vehicle, now);
            }
            Message::COMMAND_INT(m) if self.for_us(m.target_system, m.target_component) => {
                effects = self.on_command(at, CommandRequest::from_int(m), vehicle, now);
            }
            Message::PARAM_REQUEST_LIST(_)
            | Message::PARAM_REQUEST_READ(_)
            | Message::PARAM_SET(_) => {
                effects.params_changed = self.on_param(at, &msg, vehicle, store);
            }
            Message::MISSION_COUNT(_)
            | Message::MISSION_ITEM_INT(_)
            | Message::MISSION_ITEM(_)
            | Message::MISSION_REQUEST_LIST(_)
            | Message::MISSION_REQUEST_INT(_)
            | Message::MISSION_REQUEST(_)
            | Message::MISSION_CLEAR_ALL(_)
            | Message::MISSION_SET_CURRENT(_)
            | Message::MISSION_ACK(_) => self.on_mission(at, &msg, vehicle, wall),
            Message::SET_MODE(m) if m.target_system == self.system_id => {
                match px4_mode::mode_from_set_mode(m.base_mode.bits(), m.custom_mode) {
                    Ok(mode) => {
                        vehicle.command(Command::SetMode(mode), wall);
                    }
                    Err(e) => self.say(Severity::Warning, format!("set mode: {e}")),
                }
            }
            Message::MANUAL_CONTROL(m) if m.target == self.system_id => {
                vehicle.on_sticks(offboard::sticks(m), wall);
            }
            Message::SET_POSITION_TARGET_LOCAL_NED(m)
                if self.for_us(m.target_system, m.target_component) =>
            {
                let sp = offboard::local_target(m, &frame_context(vehicle));
                take_offboard(vehicle, sp, wall);
            }
            Message::SET_POSITION_TARGET_GLOBAL_INT(m)
                if self.for_us(m.target_system, m.target_component) =>
            {
                let sp = offboard::global_target(m, &frame_context(vehicle));
                take_offboard(vehicle, sp, wall);
            }
            Message::SET_ATTITUDE_TARGET(m) if self.for_us(m.target_system, m.target_component) => {
                take_offboard(vehicle, offboard::attitude_target(m), wall);
            }
            Message::TIMESYNC(t) => {
                let now_ns = vehicle.status().time_us as i64 * 1000;
                if let Some(reply) = service::timesync_reply(t, &header, now_ns) {
                    self.links[link].send_to(from, &reply);
                }
            }
            Message::SETUP_SIGNING(s) if self.for_us(s.target_system, s.target_component) => {
                // A link with a key drops unsigned frames before they get here, so this
                // request was signed with the current key, or no key is set yet.
                let key = if s.secret_key.iter().all(|&b| b == 0) {
                    None
                } else {
                    Some(s.secret_key)
                };
                for (i, l) in self.links.iter_mut().enumerate() {
                    l.set_signing(key, i as u8);
                }
                let text = if key.is_some() {
                    "Signing key set"
                } else {
                    "Signing disabled"
                };
                self.say(Severity::Notice, text.to_string());
            }
            _ => {}
        }
        effects
    }

    /// The parameter protocol; `true` when a PARAM_SET changed a value (the vehicle has it
    /// already; the server persists it).
    fn on_param(
        &mut self,
        at: Origin,
        msg: &Message,
        vehicle: &mut Vehicle,
        store: &mut ParamStore,
    ) -> bool {
        let mut out = Vec::new();
        let changed = self.params.handle(at.sender, msg, store, &mut out);
        for m in &out {
            self.links[at.link].send_to(at.from, m);
        }
        let Some(change) = changed else {
            return false;
        };
        vehicle.set_params(store.params().clone());
        // Every link hears a parameter change (QGC keeps its table in sync).
        if let Some(value) = params::param_value(store, change.index) {
            for (i, l) in self.links.iter_mut().enumerate() {
                if i != at.link {
                    l.send(&value);
                }
            }
        }
        true
    }

    /// The mission protocol on the link the message came by; what it completes reaches the
    /// vehicle, judged by it first.
    fn on_mission(&mut self, at: Origin, msg: &Message, vehicle: &mut Vehicle, wall: u64) {
        let mut out = Vec::new();
        let judge = |u: &Uploaded| judge_upload(vehicle, u);
        let onboard = Onboard {
            mission: vehicle.mission(),
            fence: vehicle.fence(),
            rally: vehicle.rally(),
            judge: &judge,
        };
        let event = self.links[at.link]
            .missions
            .handle(at.sender, msg, &onboard, wall, &mut out);
        for m in &out {
            self.links[at.link].send_to(at.from, m);
        }
        let cleared = |part: Option<Part>, p: Part| part.is_none_or(|q| q == p);
        match event {
            Some(MissionEvent::Uploaded(Uploaded::Mission(mission))) => {
                vehicle.set_mission(mission)
            }
            Some(MissionEvent::Uploaded(Uploaded::Fence(f))) => vehicle.set_fence(f.fence),
            Some(MissionEvent::Uploaded(Uploaded::Rally(rally))) => vehicle.set_rally(rally),
            Some(MissionEvent::Cleared(part)) => {
                if cleared(part, Part::Mission) {
                    vehicle.set_mission(Default::default());
                }
                if cleared(part, Part::Fence) {
                    vehicle.set_fence(Default::default());
                }
                if cleared(part, Part::Rally) {
                    vehicle.set_rally(Vec::new());
                }
            }
            Some(MissionEvent::SetCurrent(seq)) => {
                vehicle.set_mission_current(seq);
            }
            Some(MissionEvent::Refused { part, refused }) => {
                let Refused { seq, why, .. } = refused;
                self.say(
                    Severity::Warning,
                    format!("{} {seq}: {why}", part.item_name()),
                );
                return;
            }
            None => return,
        }
        let ids = Onboard {
            mission: vehicle.mission(),
            fence: vehicle.fence(),
            rally: vehicle.rally(),
            judge: &|_| Ok(()),
        }
        .ids();
        for l in &mut self.links {
            l.set_plan_ids(ids);
        }
    }

    /// A STATUSTEXT on every link.
    fn say(&mut self, severity: Severity, text: String) {
        self.notice(&Notice { severity, text });
    }

    /// A command, answered with a COMMAND_ACK to its sender; INJECT_FAILURE is forwarded to
    /// the plant instead, and answered when the plant's answer comes
    /// ([`Gcs::on_plant_ack`]).
    fn on_command(
        &mut self,
        at: Origin,
        req: CommandRequest,
        vehicle: &mut Vehicle,
        now: WallTime,
    ) -> Effects {
        let wall = now.client_us;
        let result = match commands::decode(&req) {
            Ok(Request::Vehicle(cmd)) => result_of(&vehicle.command(cmd, wall)),
            Ok(Request::RepositionRelative {
                lat_deg,
                lon_deg,
                height_m,
                yaw_rad,
            }) => match vehicle.home() {
                Some(home) => {
                    let cmd = Command::Reposition {
                        lat_deg,
                        lon_deg,
                        alt_amsl_m: height_m.map(|h| home.position.alt_amsl_m + h),
                        yaw_rad,
                    };
                    result_of(&vehicle.command(cmd, wall))
                }
                None => MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
            },
            Ok(Request::SetMessageInterval {
                msg_id,
                interval_us,
            }) => match self.links[at.link].set_interval(msg_id, interval_us) {
                Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
                Err(_) => MavResult::MAV_RESULT_DENIED,
            },
            Ok(Request::GetMessageInterval { msg_id }) => {
                let interval_us = self.links[at.link]
                    .streams
                    .interval_us(msg_id)
                    .map_or(0, |i| i.clamp(-1, i32::MAX as i64) as i32);
                let reply = Message::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                    interval_us,
                    message_id: msg_id as u16,
                });
                self.links[at.link].send_to(at.from, &reply);
                MavResult::MAV_RESULT_ACCEPTED
            }
            Ok(Request::RequestMessage { msg_id }) => {
                self.request_message(at, msg_id, &req, vehicle, now.unix_us)
            }
            Ok(Request::InjectFailure) => {
                if vehicle.params().commander.sys_failure_en != 1 {
                    self.say(
                        Severity::Warning,
                        "Failure injection denied: SYS_FAILURE_EN is 0".into(),
                    );
                    MavResult::MAV_RESULT_DENIED
                } else {
                    // The plant applies it and answers; its COMMAND_ACK is relayed to the
                    // sender.
                    self.failure_forwards.push(FailureForward {
                        link: at.link,
                        to: at.from,
                        sender: at.sender,
                    });
                    // The same command and parameters, for whoever is there.
                    let forward = mavlink_io::command_long((0, 0), req.command, req.params_f32());
                    return Effects {
                        to_plant: vec![forward],
                        ..Effects::default()
                    };
                }
            }
            Err(Refusal { result, why }) => {
                if result == MavResult::MAV_RESULT_DENIED {
                    self.say(Severity::Warning, why);
                }
                result
            }
        };
        let ack = commands::ack(&req, result, at.sender);
        self.links[at.link].send_to(at.from, &ack);
        Effects::default()
    }

    /// REQUEST_MESSAGE: the message (or messages) sent to the sender, and the ACK's result.
    fn request_message(
        &mut self,
        at: Origin,
        msg_id: u32,
        req: &CommandRequest,
        vehicle: &Vehicle,
        unix_us: u64,
    ) -> MavResult {
        let status = vehicle.status();
        let msgs: Vec<Message> = match msg_id {
            AUTOPILOT_VERSION_DATA::ID => vec![service::autopilot_version(self.system_id)],
            AVAILABLE_MODES_DATA::ID => {
                // param2: 0 all modes, else the 1-based index of one.
                let which = req.params[1];
                if which.is_finite() && which >= 1.0 && which <= f64::from(px4_mode::MODE_COUNT) {
                    px4_mode::available_modes(which as u8).into_iter().collect()
                } else {
                    (1..=px4_mode::MODE_COUNT)
                        .filter_map(px4_mode::available_modes)
                        .collect()
                }
            }
            CURRENT_MODE_DATA::ID => vec![px4_mode::current_mode(status.mode, None)],
            HOME_POSITION_DATA::ID if status.home.is_none() => {
                return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
            }
            id => match self.links[at.link].build(id, &status, unix_us) {
                Some(m) => vec![m],
                None => return MavResult::MAV_RESULT_UNSUPPORTED,
            },
        };
        for m in &msgs {
            self.links[at.link].send_to(at.from, m);
        }
        MavResult::MAV_RESULT_ACCEPTED
    }
}

/// The vehicle's judgement of a complete upload, as PX4 checks what it loads: a mission
/// against the fence on board (its feasibility check), a fence against home and the
/// vehicle's position. Both are refused with MAV_MISSION_DENIED: the items are valid, the
/// vehicle will not take them.
fn judge_upload(vehicle: &Vehicle, uploaded: &Uploaded) -> Result<(), Refused> {
    let denied = |seq: u16, why: String| Refused {
        seq,
        result: MavMissionResult::MAV_MISSION_DENIED,
        why,
    };
    match uploaded {
        Uploaded::Mission(m) => vehicle
            .check_mission(m)
            .map_err(|e| denied(e.seq, e.to_string())),
        Uploaded::Fence(f) => vehicle.check_fence(&f.fence).map_err(|e| {
            let result = match e {
                // The region's own shape: as invalid as a bad parameter.
                FenceRefusal::Region(_) => MavMissionResult::MAV_MISSION_INVALID,
                _ => MavMissionResult::MAV_MISSION_DENIED,
            };
            Refused {
                result,
                ..denied(f.item_of(e.region()), e.to_string())
            }
        }),
        Uploaded::Rally(_) => Ok(()),
    }
}

/// The frames an offboard setpoint may refer to, as the vehicle knows them now.
fn frame_context(vehicle: &Vehicle) -> FrameContext {
    let est = vehicle.estimate();
    FrameContext {
        origin: est.origin,
        home_alt_amsl_m: vehicle.home().map(|h| h.position.alt_amsl_m),
        yaw_rad: airframe::frames::Euler::from_quaternion(&est.attitude).yaw_rad,
        pos_ned_m: est.pos_ned_m,
    }
}

fn take_offboard(vehicle: &mut Vehicle, sp: Result<Setpoint, offboard::SetpointError>, wall: u64) {
    // A bad setpoint is dropped (the last good one keeps streaming's time-out honest);
    // streams arrive at 20+ Hz, so no STATUSTEXT per message.
    if let Ok(sp) = sp {
        vehicle.on_offboard(sp, wall);
    }
}

fn result_of(r: &CommandResult) -> MavResult {
    match r {
        CommandResult::Accepted => MavResult::MAV_RESULT_ACCEPTED,
        CommandResult::TemporarilyRejected(_) => MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
        CommandResult::Denied(_) => MavResult::MAV_RESULT_DENIED,
        CommandResult::Failed(_) => MavResult::MAV_RESULT_FAILED,
    }
}

#[cfg(test)]
mod tests;
