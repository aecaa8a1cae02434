//! The autopilot's ground-station side: its GCS and API links, the parameter protocol, the
//! INJECT_FAILURE forwards waiting for the plant's answer, and the system id. It answers
//! what arrives on the links ([`Gcs::on_message`], in `dispatch.rs`) and streams telemetry
//! after each frame. What it must not do itself — persist the parameters, write to the
//! plant on the HIL link — it hands back as [`Effects`] for the server to carry out. Both
//! clocks come in from the server ([`WallTime`]); nothing here reads one.

use std::net::SocketAddr;

use autopilot::commander::Notice;
use autopilot::navigator::NavEvent;
use autopilot::params::ParamStore;
use autopilot::status::VehicleStatus;
use autopilot::vehicle::Vehicle;
use mavlink_io::Message;
use mavlink_io::mavlink::dialects::common::{COMMAND_ACK_DATA, MavCmd};

use crate::gcs::link::GcsLink;
use crate::gcs::params::ParamProtocol;

/// MAVLink component id of the autopilot (MAV_COMP_ID_AUTOPILOT1).
pub const AUTOPILOT_COMPONENT_ID: u8 = 1;

/// The wall clocks at one instant, read by the server: the client clock (wall time since
/// start, what SPEC §4's client timers count) and the Unix time (SYSTEM_TIME).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WallTime {
    pub client_us: u64,
    pub unix_us: u64,
}

/// What the server must do after a message: the GCS side does no file or HIL I/O.
#[derive(Debug, Default, Clone, PartialEq)]
#[must_use]
pub struct Effects {
    /// Messages for the plant, on the HIL link (INJECT_FAILURE forwarded as it came).
    pub to_plant: Vec<Message>,
    /// The parameters changed: persist them.
    pub params_changed: bool,
}

impl Effects {
    /// Adds `other`'s effects after these.
    pub fn merge(&mut self, other: Effects) {
        self.to_plant.extend(other.to_plant);
        self.params_changed |= other.params_changed;
    }
}

/// An INJECT_FAILURE forwarded to the plant: who asked, so the plant's COMMAND_ACK goes
/// back to them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct FailureForward {
    pub link: usize,
    pub to: SocketAddr,
    /// The sender's system and component id.
    pub sender: (u8, u8),
}

/// The GCS side of one autopilot.
pub struct Gcs {
    pub(super) system_id: u8,
    pub(super) links: Vec<GcsLink>,
    pub(super) params: ParamProtocol,
    /// Forwarded INJECT_FAILUREs waiting for the plant's COMMAND_ACK, oldest first.
    pub(super) failure_forwards: Vec<FailureForward>,
}

impl Gcs {
    /// The GCS side of system `system_id` on `links` (link `i` is the one `on_message`'s
    /// `link` names).
    pub fn new(system_id: u8, links: Vec<GcsLink>) -> Gcs {
        Gcs {
            system_id,
            links,
            params: ParamProtocol::new(system_id, AUTOPILOT_COMPONENT_ID),
            failure_forwards: Vec::new(),
        }
    }

    /// The vehicle's MAVLink system id.
    pub fn system_id(&self) -> u8 {
        self.system_id
    }

    /// Reads every link and answers what arrived, then runs the links' retries, time-outs
    /// and pending telemetry; returns what the server must do.
    pub fn poll(
        &mut self,
        vehicle: &mut Vehicle,
        store: &mut ParamStore,
        now: WallTime,
    ) -> Effects {
        let mut effects = Effects::default();
        for i in 0..self.links.len() {
            let received = self.links[i].receive();
            for r in received.iter().cloned() {
                effects.merge(self.on_message(i, r, vehicle, store, now));
            }
            self.links[i].recycle(received);
            self.links[i].tick(now.client_us);
        }
        effects
    }

    /// Every link's socket, for a wait on all of them at once.
    pub fn sockets(&self) -> impl Iterator<Item = &mavlink_io::UdpLink> {
        self.links.iter().map(|l| l.socket())
    }

    /// After every stepped frame: the telemetry due and the navigator's events on every
    /// link.
    pub fn after_frame(&mut self, status: &VehicleStatus, events: &[NavEvent], now: WallTime) {
        for l in &mut self.links {
            l.stream(status, now);
        }
        for event in events {
            for l in &mut self.links {
                l.on_nav_event(event, status);
            }
        }
    }

    /// Ends every link's recording (its `.tlog`), written out whole.
    pub fn stop_recording(&mut self) {
        for l in &mut self.links {
            l.set_tap(None);
        }
    }

    /// `msg` on every link now (HEARTBEAT).
    pub fn broadcast(&mut self, msg: &Message) {
        for l in &mut self.links {
            l.send(msg);
        }
    }

    /// A STATUSTEXT for `notice` on every link.
    pub fn notice(&mut self, notice: &Notice) {
        for l in &mut self.links {
            l.notice(notice);
        }
    }

    /// The plant's COMMAND_ACK on the HIL link: relayed to whoever asked. The plant answers
    /// INJECT_FAILURE in the order it was forwarded; anything else it acknowledges was not
    /// asked for by a ground station, and is dropped.
    pub fn on_plant_ack(&mut self, mut ack: COMMAND_ACK_DATA) {
        if ack.command != MavCmd::MAV_CMD_INJECT_FAILURE || self.failure_forwards.is_empty() {
            return;
        }
        let f = self.failure_forwards.remove(0);
        (ack.target_system, ack.target_component) = f.sender;
        if let Some(l) = self.links.get_mut(f.link) {
            l.send_to(f.to, &Message::COMMAND_ACK(ack));
        }
    }
}
