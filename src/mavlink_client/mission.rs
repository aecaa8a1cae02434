//! The mission protocol from the ground station's side (MAVLink's mission microservice):
//! upload a list of items of one mission type, answering the vehicle's MISSION_REQUEST_INT
//! (or legacy MISSION_REQUEST) until its MISSION_ACK ends the transfer.

// common.xml marks MISSION_REQUEST deprecated, but vehicles still send it, and an uploader
// must answer it as it answers MISSION_REQUEST_INT.
#![allow(deprecated)]

use std::time::{Duration, Instant};

use mavlink_io::Message;
use mavlink_io::mavlink::dialects::common::{
    MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA, MavMissionResult, MavMissionType,
};

use super::{AUTOPILOT_COMPONENT, ClientError, Connection, SYSTEM_ID};

/// A MISSION_COUNT no request answered is sent again after this long (wall clock), as
/// QGroundControl and MAVSDK do.
const COUNT_RESEND: Duration = Duration::from_millis(500);
const POLL_SLICE: Duration = Duration::from_millis(20);

/// How an upload went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uploaded {
    /// The vehicle's MISSION_ACK result.
    pub result: MavMissionResult,
    /// The items it asked for, in the order it asked.
    pub requests: usize,
}

/// Uploads `items` (their `seq`, target and `mission_type` are set here) as a mission of
/// `mission_type`, at most `timeout` of wall clock; `progress` is told each item sent.
pub fn upload(
    conn: &mut Connection,
    mission_type: MavMissionType,
    items: &[MISSION_ITEM_INT_DATA],
    timeout: Duration,
    progress: &mut impl FnMut(usize, usize),
) -> Result<Uploaded, ClientError> {
    let to = (conn.vehicle_system(), AUTOPILOT_COMPONENT);
    let count = Message::MISSION_COUNT(MISSION_COUNT_DATA {
        count: items.len() as u16,
        target_system: to.0,
        target_component: to.1,
        mission_type,
        opaque_id: 0,
    });
    let deadline = Instant::now() + timeout;
    let mut resend_count_at = Instant::now();
    let mut requests = 0;
    let mut asked = false;
    loop {
        let now = Instant::now();
        if now >= deadline {
            return Err(ClientError::TimedOut {
                what: format!("MISSION_ACK to an upload of {} items", items.len()),
                system: to.0,
                after: timeout,
            });
        }
        conn.heartbeat_if_due(now)?;
        if !asked && now >= resend_count_at {
            conn.send(&count)?;
            resend_count_at = now + COUNT_RESEND;
        }
        let mut wanted = Vec::new();
        let mut ack = None;
        conn.poll_keeping(POLL_SLICE.min(deadline - now), &mut |msg| match msg {
            Message::MISSION_REQUEST_INT(r)
                if r.target_system == SYSTEM_ID && r.mission_type == mission_type =>
            {
                wanted.push(r.seq);
                true
            }
            Message::MISSION_REQUEST(r)
                if r.target_system == SYSTEM_ID && r.mission_type == mission_type =>
            {
                wanted.push(r.seq);
                true
            }
            Message::MISSION_ACK(a)
                if a.target_system == SYSTEM_ID && a.mission_type == mission_type =>
            {
                ack = Some(a.mavtype);
                true
            }
            _ => false,
        })?;
        for seq in wanted {
            asked = true;
            let Some(item) = items.get(seq as usize) else {
                continue;
            };
            let mut item = item.clone();
            item.seq = seq;
            item.target_system = to.0;
            item.target_component = to.1;
            item.mission_type = mission_type;
            conn.send(&Message::MISSION_ITEM_INT(item))?;
            requests += 1;
            progress(seq as usize + 1, items.len());
        }
        if let Some(result) = ack {
            return Ok(Uploaded { result, requests });
        }
    }
}
