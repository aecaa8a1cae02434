//! One GCS or API link: its socket, its telemetry streams and its mission transfer. Each
//! ground station talks to its own link, so QGC on 14550 and MAVSDK on 14540 never share
//! transfer state or stream rates.

use std::net::SocketAddr;
use std::time::Duration;

use autopilot::commander::Notice;
use autopilot::navigator::NavEvent;
use autopilot::status::VehicleStatus;
use mavlink_io::{Message, Received, Sequencer, Signing, UdpLink};

use crate::gcs::budget::StreamBudget;
use crate::gcs::mission_transfer::{self, MissionTransfer};
use crate::gcs::service::StatusTexts;
use crate::gcs::telemetry::{self, Streams};

/// MISSION_CURRENT's message id (built here, not by the telemetry builders).
const MISSION_CURRENT_ID: u32 = 42;
/// HOME_POSITION's message id.
const HOME_POSITION_ID: u32 = 242;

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
    /// The telemetry messages of one frame, sent as one datagram.
    batch: Vec<Message>,
    received: Vec<Received>,
    last_home: Option<autopilot::status::Home>,
    last_mission: Option<autopilot::status::MissionStatus>,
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
            batch: Vec::with_capacity(32),
            received: Vec::with_capacity(64),
            last_home: None,
            last_mission: None,
        })
    }

    /// Sends to the partner (or the configured remote); a full socket drops, never blocks.
    pub fn send(&mut self, msg: &Message) {
        let _ = self.link.send(msg);
    }

    /// Sends to one peer (the sender of a request).
    pub fn send_to(&mut self, to: SocketAddr, msg: &Message) {
        let _ = self.link.send_to(to, msg);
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
    /// budget (`wall_us`: the client clock).
    pub fn stream(&mut self, status: &VehicleStatus, unix_us: u64, wall_us: u64) {
        // A change is news: it goes out at once, outside the budget.
        let mut changed = [None; 2];
        if self.last_home != status.home {
            self.last_home = status.home;
            self.streams.mark_changed(HOME_POSITION_ID);
            changed[0] = Some(HOME_POSITION_ID);
        }
        if self.last_mission != Some(status.mission) {
            self.last_mission = Some(status.mission);
            self.streams.mark_changed(MISSION_CURRENT_ID);
            changed[1] = Some(MISSION_CURRENT_ID);
        }
        let mut due = std::mem::take(&mut self.due);
        self.streams.due(status.time_us, &mut |id| due.push(id));
        let mut batch = std::mem::take(&mut self.batch);
        for &id in &due {
            let exempt = changed.contains(&Some(id)) || self.requested.contains(&id);
            if !exempt && !self.budget.take(id, wall_us) {
                continue;
            }
            if let Some(msg) = self.build(id, status, unix_us) {
                batch.push(msg);
            }
        }
        // One datagram for the frame's telemetry, not one per message.
        if !batch.is_empty() {
            let _ = self.link.send_batch(&batch);
        }
        batch.clear();
        self.batch = batch;
        due.clear();
        self.due = due;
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

    /// A message by id, as streams and REQUEST_MESSAGE send it.
    pub fn build(&self, id: u32, status: &VehicleStatus, unix_us: u64) -> Option<Message> {
        if id == MISSION_CURRENT_ID {
            Some(mission_transfer::mission_current(&status.mission))
        } else {
            telemetry::build(id, status, unix_us)
        }
    }

    /// MISSION_ITEM_REACHED and MISSION_CURRENT as the navigator reports them.
    pub fn on_nav_event(&mut self, event: &NavEvent, status: &VehicleStatus) {
        match *event {
            NavEvent::ItemReached(seq) => self.send(&mission_transfer::mission_item_reached(seq)),
            NavEvent::CurrentChanged(_) => {
                let msg = mission_transfer::mission_current(&status.mission);
                self.send(&msg);
            }
            _ => {}
        }
    }

    /// A STATUSTEXT for a notice.
    pub fn notice(&mut self, notice: &Notice) {
        let link = &mut self.link;
        self.texts.messages(notice, &mut |msg| {
            let _ = link.send(&msg);
        });
    }

    /// Mission-transfer retries and time-outs (wall clock).
    pub fn tick(&mut self, wall_us: u64) {
        let mut out = Vec::new();
        self.missions.tick(wall_us, &mut out);
        for m in &out {
            self.send(m);
        }
    }
}
