//! The mission protocol from the ground station's side (MAVLink's mission microservice):
//! upload a list of items of one mission type, answering the vehicle's MISSION_REQUEST_INT
//! (or legacy MISSION_REQUEST) until its MISSION_ACK ends the transfer; download one the same
//! way from the other side; clear one.

// common.xml marks MISSION_REQUEST deprecated, but vehicles still send it, and an uploader
// must answer it as it answers MISSION_REQUEST_INT.
#![allow(deprecated)]

use std::time::{Duration, Instant};

use mavlink_io::Message;
use mavlink_io::mavlink::dialects::common::{
    MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA, MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA,
    MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA, MavMissionResult, MavMissionType,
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
        for reply in replies(conn, mission_type, POLL_SLICE.min(deadline - now))? {
            match reply {
                Reply::Request(seq) => wanted.push(seq),
                Reply::Ack(result) => ack = Some(result),
                Reply::Count(_) | Reply::Item(_) => {}
            }
        }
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

/// A request of a download no answer came to is sent again after this long.
const REQUEST_RESEND: Duration = Duration::from_millis(500);

/// How a download went: the items in order, or the vehicle's refusal.
#[derive(Debug, Clone, PartialEq)]
pub enum Downloaded {
    Items(Vec<MISSION_ITEM_INT_DATA>),
    Refused(MavMissionResult),
}

/// Downloads the vehicle's items of `mission_type` (MISSION_REQUEST_LIST, MISSION_COUNT,
/// a MISSION_REQUEST_INT for each item, MISSION_ACK at the end), each request sent again
/// after [`REQUEST_RESEND`] without an answer, at most `timeout` of wall clock.
pub fn download(
    conn: &mut Connection,
    mission_type: MavMissionType,
    timeout: Duration,
) -> Result<Downloaded, ClientError> {
    let to = (conn.vehicle_system(), AUTOPILOT_COMPONENT);
    let deadline = Instant::now() + timeout;
    let mut resend_at = Instant::now();
    let mut count: Option<u16> = None;
    let mut items: Vec<MISSION_ITEM_INT_DATA> = Vec::new();
    loop {
        let now = Instant::now();
        if now >= deadline {
            let what = match count {
                None => "MISSION_COUNT".to_string(),
                Some(n) => format!("item {} of {n} of a download", items.len()),
            };
            return Err(ClientError::TimedOut {
                what,
                system: to.0,
                after: timeout,
            });
        }
        conn.heartbeat_if_due(now)?;
        if now >= resend_at {
            let request = match count {
                None => Message::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                    target_system: to.0,
                    target_component: to.1,
                    mission_type,
                }),
                Some(_) => Message::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq: items.len() as u16,
                    target_system: to.0,
                    target_component: to.1,
                    mission_type,
                }),
            };
            conn.send(&request)?;
            resend_at = now + REQUEST_RESEND;
        }
        let mut heard_count = None;
        let mut heard_items = Vec::new();
        let mut refused = None;
        for reply in replies(conn, mission_type, POLL_SLICE.min(deadline - now))? {
            match reply {
                Reply::Count(n) => heard_count = Some(n),
                Reply::Item(item) => heard_items.push(item),
                Reply::Ack(result) => refused = Some(result),
                Reply::Request(_) => {}
            }
        }
        if let Some(result) = refused.filter(|r| *r != MavMissionResult::MAV_MISSION_ACCEPTED) {
            return Ok(Downloaded::Refused(result));
        }
        if count.is_none()
            && let Some(n) = heard_count
        {
            count = Some(n);
            resend_at = Instant::now();
        }
        for item in heard_items {
            if count.is_some() && usize::from(item.seq) == items.len() {
                items.push(item);
                resend_at = Instant::now();
            }
        }
        if let Some(n) = count
            && items.len() == usize::from(n)
        {
            conn.send(&Message::MISSION_ACK(MISSION_ACK_DATA {
                target_system: to.0,
                target_component: to.1,
                mavtype: MavMissionResult::MAV_MISSION_ACCEPTED,
                mission_type,
                opaque_id: 0,
            }))?;
            return Ok(Downloaded::Items(items));
        }
    }
}

/// Clears the vehicle's items of `mission_type` (MISSION_CLEAR_ALL, sent again after
/// [`REQUEST_RESEND`] until a MISSION_ACK answers): its result.
pub fn clear(
    conn: &mut Connection,
    mission_type: MavMissionType,
    timeout: Duration,
) -> Result<MavMissionResult, ClientError> {
    let to = (conn.vehicle_system(), AUTOPILOT_COMPONENT);
    let deadline = Instant::now() + timeout;
    let mut resend_at = Instant::now();
    loop {
        let now = Instant::now();
        if now >= deadline {
            return Err(ClientError::TimedOut {
                what: format!("MISSION_ACK to MISSION_CLEAR_ALL of {mission_type:?}"),
                system: to.0,
                after: timeout,
            });
        }
        conn.heartbeat_if_due(now)?;
        if now >= resend_at {
            conn.send(&Message::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
                target_system: to.0,
                target_component: to.1,
                mission_type,
            }))?;
            resend_at = now + REQUEST_RESEND;
        }
        let ack = replies(conn, mission_type, POLL_SLICE.min(deadline - now))?
            .into_iter()
            .find_map(|r| match r {
                Reply::Ack(result) => Some(result),
                _ => None,
            });
        if let Some(result) = ack {
            return Ok(result);
        }
    }
}

/// A message of the mission protocol addressed to us, about one mission type.
#[derive(Debug, Clone, PartialEq)]
enum Reply {
    /// MISSION_REQUEST_INT or the legacy MISSION_REQUEST: the vehicle wants item `seq`.
    Request(u16),
    Count(u16),
    Item(MISSION_ITEM_INT_DATA),
    Ack(MavMissionResult),
}

/// The vehicle's mission-protocol messages for us about `mission_type` that arrive within
/// `wait`; what else it says is kept for the next poll.
fn replies(
    conn: &mut Connection,
    mission_type: MavMissionType,
    wait: Duration,
) -> Result<Vec<Reply>, ClientError> {
    let mut out = Vec::new();
    conn.poll_keeping(wait, &mut |msg| {
        let (to, of, reply) = match msg {
            Message::MISSION_REQUEST_INT(r) => {
                (r.target_system, r.mission_type, Reply::Request(r.seq))
            }
            Message::MISSION_REQUEST(r) => (r.target_system, r.mission_type, Reply::Request(r.seq)),
            Message::MISSION_COUNT(c) => (c.target_system, c.mission_type, Reply::Count(c.count)),
            Message::MISSION_ITEM_INT(i) => {
                (i.target_system, i.mission_type, Reply::Item(i.clone()))
            }
            Message::MISSION_ACK(a) => (a.target_system, a.mission_type, Reply::Ack(a.mavtype)),
            _ => return false,
        };
        let ours = to == SYSTEM_ID && of == mission_type;
        if ours {
            out.push(reply);
        }
        ours
    })?;
    Ok(out)
}
