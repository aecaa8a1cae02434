//! One GCS or API link: its socket, its telemetry streams and its mission transfer. Each
//! ground station talks to its own link, so QGC on 14550 and MAVSDK on 14540 never share
//! transfer state or stream rates.

use std::net::SocketAddr;
use std::time::Duration;

use autopilot::commander::Notice;
use autopilot::navigator::NavEvent;
use autopilot::status::VehicleStatus;
use mavlink_io::mavlink::MessageData;
use mavlink_io::mavlink::dialects::common::{HOME_POSITION_DATA, MISSION_CURRENT_DATA};
use mavlink_io::{Message, Received, Sequencer, Signing, UdpLink};

use crate::gcs::budget::StreamBudget;
use crate::gcs::mission_transfer::{self, MissionTransfer, PlanIds};
use crate::gcs::service::StatusTexts;
use crate::gcs::side::WallTime;
use crate::gcs::telemetry::{self, Streams};

/// Telemetry waits up to this long (wall clock, µs) for later frames' telemetry to share its
/// datagram, as PX4 sends what its MAVLink loop gathered about once a millisecond. Faster than
/// real time that packs many frames into one datagram; at real time, where frames come 4 ms
/// apart, every frame's telemetry goes out at once.
const COALESCE_US: u64 = 1_000;
/// Messages held at most before they go out regardless (a few full datagrams).
const MAX_PENDING: usize = 64;

/// A ground-station link.
pub struct GcsLink {
    pub name: &'static str,
    link: UdpLink,
    pub streams: Streams,
    pub missions: MissionTransfer,
    texts: StatusTexts,
    budget: StreamBudget,
    /// Streams a client set by SET_MESSAGE_INTERVAL: they keep the rate asked for.
    requested: Vec<u32>,
    due: Vec<u32>,
    /// Messages waiting to go out together (see [`COALESCE_US`]), oldest first.
    pending: Vec<Message>,
    /// Wall time the oldest pending message was queued, µs.
    pending_since_us: u64,
    /// Wall time of the previous frame's telemetry, µs.
    last_frame_us: Option<u64>,
    received: Vec<Received>,
    last_home: Option<autopilot::status::Home>,
    last_mission: Option<autopilot::status::MissionStatus>,
    /// What MISSION_CURRENT says is on board.
    plan_ids: PlanIds,
}

impl GcsLink {
    /// Binds `local`, speaking first to `remote` until a peer writes back.
    pub fn open(
        name: &'static str,
        local: SocketAddr,
        remote: SocketAddr,
        seq: Sequencer,
        key: Option<[u8; 32]>,
        link_id: u8,
        stream_budget: f64,
    ) -> Result<GcsLink, String> {
        let (sys, comp) = (seq.system_id(), seq.component_id());
        let mut link = UdpLink::bind(local, seq)
            .map_err(|e| format!("{name} link {local}: {e}"))?
            .with_remote(remote);
        link.set_signing(key.map(|k| Signing::new(k, link_id)));
        Ok(GcsLink {
            name,
            link,
            streams: Streams::new(),
            missions: MissionTransfer::new(sys, comp),
            texts: StatusTexts::new(),
            budget: StreamBudget::new(stream_budget),
            requested: Vec::new(),
            due: Vec::with_capacity(32),
            pending: Vec::with_capacity(MAX_PENDING),
            pending_since_us: 0,
            last_frame_us: None,
            received: Vec::with_capacity(64),
            last_home: None,
            last_mission: None,
            plan_ids: PlanIds::default(),
        })
    }

    /// Sends to the partner (or the configured remote) now, after whatever telemetry is
    /// pending and in the same datagram; a full socket drops, never blocks.
    pub fn send(&mut self, msg: &Message) {
        self.pending.push(msg.clone());
        self.flush();
    }

    /// Sends to one peer (the sender of a request) now.
    pub fn send_to(&mut self, to: SocketAddr, msg: &Message) {
        if self.link.destination() == Some(to) {
            return self.send(msg);
        }
        self.flush();
        let _ = self.link.send_to(to, msg);
    }

    /// Sends every pending message, packed into as few datagrams as fit.
    fn flush(&mut self) {
        if !self.pending.is_empty() {
            let _ = self.link.send_batch(&self.pending);
            self.pending.clear();
        }
    }

    /// Sends the pending telemetry once it has waited [`COALESCE_US`] (`wall_us`: the
    /// client clock), for when frames stop coming.
    pub fn flush_if_due(&mut self, wall_us: u64) {
        if wall_us.saturating_sub(self.pending_since_us) >= COALESCE_US {
            self.flush();
        }
    }

    /// The link's socket (to wait on it with others).
    pub fn socket(&self) -> &UdpLink {
        &self.link
    }

    /// Hands every datagram of this link to `tap` too (a `.tlog` recorder).
    pub fn set_tap(&mut self, tap: Option<Box<dyn mavlink_io::Tap>>) {
        self.link.set_tap(tap);
    }

    /// Installs (or removes) a signing key.
    pub fn set_signing(&mut self, key: Option<[u8; 32]>, link_id: u8) {
        self.link.set_signing(key.map(|k| Signing::new(k, link_id)));
    }

    /// Whether a signing key is set.
    pub fn signing_key(&self) -> Option<[u8; 32]> {
        self.link.signing().map(|s| *s.key())
    }

    /// Everything that arrived since the last call.
    pub fn receive(&mut self) -> Vec<Received> {
        let mut got = std::mem::take(&mut self.received);
        let _ = self.link.poll(Duration::ZERO, &mut |from, header, msg| {
            got.push((from, header, msg))
        });
        got
    }

    /// Hands back the buffer `receive` returned, for reuse.
    pub fn recycle(&mut self, mut buf: Vec<Received>) {
        buf.clear();
        self.received = buf;
    }

    /// The telemetry due at the latest frame's simulated time, within the link's wall-clock
    /// budget (`now`: the wall clocks the server read).
    pub fn stream(&mut self, status: &VehicleStatus, now: WallTime) {
        let wall_us = now.client_us;
        // A change is news: it goes out at once, outside the budget.
        let mut changed = [None; 2];
        if self.last_home != status.home {
            self.last_home = status.home;
            self.streams.mark_changed(HOME_POSITION_DATA::ID);
            changed[0] = Some(HOME_POSITION_DATA::ID);
        }
        if self.last_mission != Some(status.mission) {
            self.last_mission = Some(status.mission);
            self.streams.mark_changed(MISSION_CURRENT_DATA::ID);
            changed[1] = Some(MISSION_CURRENT_DATA::ID);
        }
        let mut due = std::mem::take(&mut self.due);
        self.streams.due(status.time_us, &mut |id| due.push(id));
        if self.pending.is_empty() {
            self.pending_since_us = wall_us;
        }
        let mut pending = std::mem::take(&mut self.pending);
        for &id in &due {
            let exempt = changed.contains(&Some(id)) || self.requested.contains(&id);
            if !exempt && !self.budget.take(id, wall_us) {
                continue;
            }
            if let Some(msg) = self.build(id, status, now.unix_us) {
                pending.push(msg);
            }
        }
        self.pending = pending;
        due.clear();
        self.due = due;
        // Frames far apart (real time) share nothing: then each frame's telemetry goes now.
        let gap_us = self
            .last_frame_us
            .map_or(u64::MAX, |t| wall_us.saturating_sub(t));
        self.last_frame_us = Some(wall_us);
        if gap_us >= COALESCE_US || self.pending.len() >= MAX_PENDING {
            self.flush();
        } else {
            self.flush_if_due(wall_us);
        }
    }

    /// SET_MESSAGE_INTERVAL on this link: −1 off, 0 back to the default, else the interval
    /// in µs. A rate a client asks for is kept whatever the speed; the default streams share
    /// the link's budget.
    pub fn set_interval(
        &mut self,
        msg_id: u32,
        interval_us: i32,
    ) -> Result<(), telemetry::StreamError> {
        self.streams.set_interval(msg_id, interval_us)?;
        self.requested.retain(|&id| id != msg_id);
        if interval_us > 0 {
            self.requested.push(msg_id);
        }
        Ok(())
    }

    /// A message by id, as streams and REQUEST_MESSAGE send it (`unix_us`: the Unix time
    /// the server read, for SYSTEM_TIME).
    pub fn build(&self, id: u32, status: &VehicleStatus, unix_us: u64) -> Option<Message> {
        // MISSION_CURRENT is built here, from the mission state, not by the telemetry
        // builders.
        if id == MISSION_CURRENT_DATA::ID {
            return Some(mission_transfer::mission_current(
                &status.mission,
                self.plan_ids,
            ));
        }
        telemetry::build(id, status, unix_us)
    }

    /// The plan on board changed: MISSION_CURRENT says so after the next frame, outside the
    /// budget, as for any change of the mission's state.
    pub fn set_plan_ids(&mut self, ids: PlanIds) {
        if ids != self.plan_ids {
            self.plan_ids = ids;
            self.last_mission = None;
        }
    }

    /// MISSION_ITEM_REACHED and MISSION_CURRENT as the navigator reports them.
    pub fn on_nav_event(&mut self, event: &NavEvent, status: &VehicleStatus) {
        match *event {
            NavEvent::ItemReached(seq) => self.send(&mission_transfer::mission_item_reached(seq)),
            NavEvent::CurrentChanged(_) => {
                let msg = mission_transfer::mission_current(&status.mission, self.plan_ids);
                self.send(&msg);
            }
            _ => {}
        }
    }

    /// A STATUSTEXT for a notice.
    pub fn notice(&mut self, notice: &Notice) {
        let pending = &mut self.pending;
        self.texts.messages(notice, &mut |msg| pending.push(msg));
        self.flush();
    }

    /// Mission-transfer retries and time-outs, and telemetry left pending (wall clock).
    pub fn tick(&mut self, wall_us: u64) {
        let before = self.pending.len();
        self.missions.tick(wall_us, &mut self.pending);
        if self.pending.len() > before {
            self.flush();
        } else {
            self.flush_if_due(wall_us);
        }
    }
}
