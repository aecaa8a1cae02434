//! A small ground-station client of one MAVLink vehicle over UDP, as a script uses MAVSDK or
//! pymavlink: connect, send heartbeats, send COMMAND_LONGs until their COMMAND_ACK says they
//! are done, request messages and wait for them. The bench's flight drives it; so can any
//! command of ours that talks to a vehicle.
//!
//! Waiting comes in two forms: [`Connection::command`] and [`Connection::wait_for`] block
//! (sending heartbeats meanwhile), while [`CommandRetry`] is the same retry policy as a state
//! to poll, for a caller with other work in its loop.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use mavlink_io::mavlink::MavHeader;
use mavlink_io::mavlink::dialects::common::{
    COMMAND_ACK_DATA, HEARTBEAT_DATA, MavAutopilot, MavCmd, MavModeFlag, MavResult, MavState,
    MavType, STATUSTEXT_DATA,
};
use mavlink_io::{Link, LinkError, Message, Sequencer, TcpClientLink, UdpLink};

/// The client's MAVLink identity: a ground station (system 255,
/// MAV_COMP_ID_MISSIONPLANNER), as QGroundControl and pymavlink present themselves.
pub const SYSTEM_ID: u8 = 255;
pub const COMPONENT_ID: u8 = 190;
/// The vehicle's autopilot component (MAV_COMP_ID_AUTOPILOT1).
pub const AUTOPILOT_COMPONENT: u8 = 1;
/// A ground station's HEARTBEAT goes out this often (wall clock), like MAVSDK's.
pub const HEARTBEAT_PERIOD: Duration = Duration::from_secs(1);
/// A command without an answer is sent again after this long.
pub const ACK_WAIT: Duration = Duration::from_millis(500);
/// A TEMPORARILY_REJECTED command is sent again after this long.
pub const RETRY_AFTER: Duration = Duration::from_millis(20);
/// The most messages a blocking wait keeps unread for the next poll.
const MAX_UNREAD: usize = 10_000;
/// Longest single wait on the socket inside the blocking calls, so heartbeats keep going.
const POLL_SLICE: Duration = Duration::from_millis(20);

/// Why the client could not do what it was asked.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error(transparent)]
    Link(#[from] LinkError),
    #[error("no {what} from vehicle {system} within {} s", .after.as_secs_f64())]
    TimedOut {
        what: String,
        system: u8,
        after: Duration,
    },
}

/// One command sent until an answer ends it: again after [`ACK_WAIT`] without one, and
/// [`RETRY_AFTER`] after TEMPORARILY_REJECTED; IN_PROGRESS keeps waiting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandRetry {
    pub command: MavCmd,
    pub params: [f32; 7],
    /// When it is (re)sent next; `None`: not sent yet.
    resend_at: Option<Instant>,
}

impl CommandRetry {
    /// `command` with `params`, not sent yet.
    pub fn new(command: MavCmd, params: [f32; 7]) -> Self {
        Self {
            command,
            params,
            resend_at: None,
        }
    }

    /// An answer to this command arrived at `now`: the final result (ACCEPTED or a
    /// refusal), or `None` while it is to be sent again or is still in progress.
    pub fn on_answer(&mut self, result: MavResult, now: Instant) -> Option<MavResult> {
        match result {
            MavResult::MAV_RESULT_TEMPORARILY_REJECTED => {
                self.resend_at = Some(now + RETRY_AFTER);
                None
            }
            MavResult::MAV_RESULT_IN_PROGRESS => None,
            done => Some(done),
        }
    }

    /// Whether it is to be sent at `now` (first time, or a retry due); if so, the next
    /// retry is counted from now.
    pub fn due(&mut self, now: Instant) -> bool {
        let due = self.resend_at.is_none_or(|t| now >= t);
        if due {
            self.resend_at = Some(now + ACK_WAIT);
        }
        due
    }
}

/// Whether `ack` answers this client (addressed to it or broadcast).
pub fn answers_us(ack: &COMMAND_ACK_DATA) -> bool {
    ack.target_system == SYSTEM_ID || ack.target_system == 0
}

/// A ground station's HEARTBEAT. Every field is set: the generated `Default` of a bitflag
/// field is its first flag, not the empty set.
pub fn gcs_heartbeat() -> Message {
    Message::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// A connection to one vehicle, over UDP or as a TCP client.
pub struct Connection {
    link: Link,
    vehicle_system: u8,
    next_heartbeat: Instant,
    /// What a blocking wait read and did not want, handed out by the next [`Connection::poll`]:
    /// nothing the vehicle said is lost while a command or a transfer waits.
    unread: std::collections::VecDeque<(MavHeader, Message)>,
}

/// A vehicle heard on a link: its system id and the autopilot its HEARTBEAT names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heard {
    pub system: u8,
    pub autopilot: MavAutopilot,
    /// Where its HEARTBEAT came from.
    pub from: SocketAddr,
}

impl Connection {
    /// Binds `local`, speaking first to `remote` if given (else answering whoever writes),
    /// with no vehicle chosen yet: [`Connection::hear_vehicles`] finds them, and
    /// [`Connection::choose`] picks one.
    pub fn listen(
        local: SocketAddr,
        remote: Option<SocketAddr>,
    ) -> Result<Connection, ClientError> {
        let mut link = UdpLink::bind(local, Sequencer::new(SYSTEM_ID, COMPONENT_ID))?;
        if let Some(remote) = remote {
            link = link.with_remote(remote);
        }
        Ok(Self::over(Link::Udp(link)))
    }

    /// A TCP client connected to `server` now (a vehicle or a router serving MAVLink on
    /// TCP, as MAVProxy's and SITLs' `tcp:` ports do), no vehicle chosen yet.
    pub fn connect_tcp(server: SocketAddr) -> Result<Connection, ClientError> {
        let link = TcpClientLink::connect(server, Sequencer::new(SYSTEM_ID, COMPONENT_ID))?;
        Ok(Self::over(Link::TcpClient(link)))
    }

    fn over(link: Link) -> Connection {
        Connection {
            link,
            vehicle_system: 0,
            next_heartbeat: Instant::now(),
            unread: std::collections::VecDeque::new(),
        }
    }

    /// Every vehicle whose HEARTBEAT arrives within `wait` (ground stations' are not
    /// vehicles), in the order first heard; our heartbeats go out meanwhile once there is
    /// someone to send them to.
    pub fn hear_vehicles(&mut self, wait: Duration) -> Result<Vec<Heard>, ClientError> {
        let deadline = Instant::now() + wait;
        let mut heard: Vec<Heard> = Vec::new();
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Ok(heard);
            }
            let can_send = match &self.link {
                Link::Udp(l) => l.destination().is_some(),
                _ => self.link.partner().is_some(),
            };
            if can_send {
                self.heartbeat_if_due(now)?;
            }
            self.link
                .poll(POLL_SLICE.min(deadline - now), &mut |from, header, msg| {
                    if let Message::HEARTBEAT(h) = msg {
                        let system = header.system_id as u8;
                        if h.mavtype != MavType::MAV_TYPE_GCS
                            && h.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
                            && !heard.iter().any(|v| v.system == system)
                        {
                            heard.push(Heard {
                                system,
                                autopilot: h.autopilot,
                                from,
                            });
                        }
                    }
                })?;
        }
    }

    /// Talks to `vehicle` from now on, at the address it was heard from (several vehicles
    /// may write to one port).
    pub fn choose(&mut self, vehicle: &Heard) {
        self.vehicle_system = vehicle.system;
        if let Link::Udp(l) = &mut self.link {
            l.set_partner(Some(vehicle.from));
        }
        self.unread.clear();
    }

    /// Binds `local` and speaks first to `vehicle` (whichever peer then writes back is
    /// answered), talking to the vehicle with system id `vehicle_system`.
    pub fn open(
        local: SocketAddr,
        vehicle: SocketAddr,
        vehicle_system: u8,
    ) -> Result<Connection, ClientError> {
        let link =
            UdpLink::bind(local, Sequencer::new(SYSTEM_ID, COMPONENT_ID))?.with_remote(vehicle);
        Ok(Connection {
            link: Link::Udp(link),
            vehicle_system,
            next_heartbeat: Instant::now(),
            unread: std::collections::VecDeque::new(),
        })
    }

    /// The vehicle's system id.
    pub fn vehicle_system(&self) -> u8 {
        self.vehicle_system
    }

    /// The address the client is bound to (over UDP).
    pub fn local_addr(&self) -> Result<SocketAddr, ClientError> {
        match &self.link {
            Link::Udp(l) => Ok(l.local_addr()?),
            _ => Err(LinkError::NoPeer.into()),
        }
    }

    /// Sends `msg` to the vehicle.
    pub fn send(&mut self, msg: &Message) -> Result<(), ClientError> {
        Ok(self.link.send(msg)?)
    }

    /// Sends the ground station's HEARTBEAT if a [`HEARTBEAT_PERIOD`] has passed since the
    /// last (the first call always sends).
    pub fn heartbeat_if_due(&mut self, now: Instant) -> Result<(), ClientError> {
        if now >= self.next_heartbeat {
            self.send(&gcs_heartbeat())?;
            self.next_heartbeat = now + HEARTBEAT_PERIOD;
        }
        Ok(())
    }

    /// COMMAND_LONG of `command` with `params` for the vehicle's autopilot.
    pub fn command_long(&self, command: MavCmd, params: [f32; 7]) -> Message {
        mavlink_io::command_long((self.vehicle_system, AUTOPILOT_COMPONENT), command, params)
    }

    /// Sends REQUEST_MESSAGE for message `msg_id` (its answer is the message, then a
    /// COMMAND_ACK).
    pub fn request_message(&mut self, msg_id: u32) -> Result<(), ClientError> {
        let mut params = [0.0; 7];
        params[0] = msg_id as f32;
        let msg = self.command_long(MavCmd::MAV_CMD_REQUEST_MESSAGE, params);
        self.send(&msg)
    }

    /// Hands `out` what a blocking wait kept unread, then waits up to `wait` for the first
    /// datagram (not at all when there was something unread) and takes what else waits;
    /// every message from the vehicle's system. Returns how many it handed.
    pub fn poll(
        &mut self,
        wait: Duration,
        out: &mut impl FnMut(&MavHeader, &Message),
    ) -> Result<usize, ClientError> {
        let mut n = self.unread.len();
        let wait = if n > 0 { Duration::ZERO } else { wait };
        for (header, msg) in self.unread.drain(..) {
            out(&header, &msg);
        }
        n += self.poll_link(wait, out)?;
        Ok(n)
    }

    /// The link's messages from the vehicle's system, nothing unread included.
    fn poll_link(
        &mut self,
        wait: Duration,
        out: &mut impl FnMut(&MavHeader, &Message),
    ) -> Result<usize, ClientError> {
        let system = u32::from(self.vehicle_system);
        let mut n = 0;
        self.link.poll(wait, &mut |_from, header, msg| {
            if header.system_id == system {
                n += 1;
                out(&header, &msg);
            }
        })?;
        Ok(n)
    }

    /// Reads the link for up to `wait`, handing `take` each message; what it does not take
    /// (returns `false` for) is kept for the next [`Connection::poll`].
    pub fn poll_keeping(
        &mut self,
        wait: Duration,
        take: &mut impl FnMut(&Message) -> bool,
    ) -> Result<(), ClientError> {
        let mut kept = Vec::new();
        self.poll_link(wait, &mut |h, m| {
            if !take(m) {
                kept.push((*h, m.clone()));
            }
        })?;
        self.unread.extend(kept);
        // A wait that outlasts a dense stream keeps only the newest.
        while self.unread.len() > MAX_UNREAD {
            self.unread.pop_front();
        }
        Ok(())
    }

    /// Reads the vehicle's messages until `pick` returns something, sending heartbeats
    /// meanwhile; `what` names the wait in a time-out's error.
    pub fn wait_for<T>(
        &mut self,
        what: &str,
        timeout: Duration,
        mut pick: impl FnMut(&Message) -> Option<T>,
    ) -> Result<T, ClientError> {
        let deadline = Instant::now() + timeout;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(self.timed_out(what, timeout));
            }
            self.heartbeat_if_due(now)?;
            let mut found = None;
            let wait = POLL_SLICE.min(deadline - now);
            self.poll_keeping(wait, &mut |msg| {
                if found.is_none() {
                    found = pick(msg);
                    found.is_some()
                } else {
                    false
                }
            })?;
            if let Some(t) = found {
                return Ok(t);
            }
        }
    }

    /// Sends `command` until its COMMAND_ACK ends it ([`CommandRetry`]), at most `timeout`;
    /// returns the final result (ACCEPTED or the refusal).
    pub fn command(
        &mut self,
        command: MavCmd,
        params: [f32; 7],
        timeout: Duration,
    ) -> Result<MavResult, ClientError> {
        let mut retry = CommandRetry::new(command, params);
        let deadline = Instant::now() + timeout;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(self.timed_out(&format!("COMMAND_ACK to {command:?}"), timeout));
            }
            self.heartbeat_if_due(now)?;
            if retry.due(now) {
                let msg = self.command_long(command, params);
                self.send(&msg)?;
            }
            let mut answers = Vec::new();
            let wait = POLL_SLICE.min(deadline - now);
            self.poll_keeping(wait, &mut |msg| match msg {
                Message::COMMAND_ACK(a) if a.command == command => {
                    answers.push(a.clone());
                    true
                }
                _ => false,
            })?;
            for a in answers.iter().filter(|a| answers_us(a)) {
                if let Some(result) = retry.on_answer(a.result, Instant::now()) {
                    return Ok(result);
                }
            }
        }
    }

    fn timed_out(&self, what: &str, after: Duration) -> ClientError {
        ClientError::TimedOut {
            what: what.to_string(),
            system: self.vehicle_system,
            after,
        }
    }
}

/// STATUSTEXT chunks joined: MAVLink 2 sends a text over 50 bytes as chunks sharing a
/// non-zero id, the last one holding a NUL.
#[derive(Debug, Default)]
pub struct TextChunks {
    id: u16,
    text: Vec<u8>,
}

impl TextChunks {
    /// The whole text once its last chunk is in.
    pub fn take(&mut self, t: &STATUSTEXT_DATA) -> Option<String> {
        let end = t.text.iter().position(|&b| b == 0);
        let part = &t.text[..end.unwrap_or(t.text.len())];
        if t.id == 0 {
            return Some(String::from_utf8_lossy(part).into_owned());
        }
        if t.id != self.id || t.chunk_seq == 0 {
            self.id = t.id;
            self.text.clear();
        }
        self.text.extend_from_slice(part);
        end.map(|_| String::from_utf8_lossy(&std::mem::take(&mut self.text)).into_owned())
    }
}

pub mod mission;
pub mod plan;

#[cfg(test)]
mod tests;
