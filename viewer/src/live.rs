//! The live view's shared state: publishers (the launcher's telemetry threads) overwrite
//! each vehicle's latest sample; each page's WebSocket task reads it at the page's rate. A
//! publish is a short lock and a copy, whatever the simulation's speed.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};

use crate::scene::{Event, Mission, Sample, VehicleMission, VehicleModel};

/// The events kept for a page that connects late.
const EVENTS_KEPT: usize = 500;

/// What a page is sent.
#[derive(Debug, Default)]
pub(crate) struct LiveState {
    /// Bumped on every change, so a page is sent only what is new.
    pub version: u64,
    pub vehicles: BTreeMap<u8, VehicleModel>,
    pub latest: BTreeMap<u8, Sample>,
    /// The last [`EVENTS_KEPT`], and how many came before them.
    pub events: Vec<Event>,
    pub events_dropped: u64,
    /// Each vehicle's plan, and the [`LiveState::version`] it was set at.
    pub missions: BTreeMap<u8, (u64, Mission)>,
}

/// A handle on the live state; clones share it.
#[derive(Debug, Clone, Default)]
pub struct LiveFeed {
    state: Arc<Mutex<LiveState>>,
}

impl LiveFeed {
    pub fn new() -> LiveFeed {
        LiveFeed::default()
    }

    /// Adds (or replaces) a vehicle the page draws.
    pub fn add_vehicle(&self, model: VehicleModel) {
        let mut s = self.lock();
        s.vehicles.insert(model.system_id, model);
        s.version += 1;
    }

    /// The vehicle's state now (older ones are dropped: the page wants the latest).
    pub fn publish(&self, sample: Sample) {
        let mut s = self.lock();
        s.latest.insert(sample.system_id, sample);
        s.version += 1;
    }

    /// The latest sample of `system_id`, for publishers that update part of it.
    pub fn latest(&self, system_id: u8) -> Option<Sample> {
        self.lock().latest.get(&system_id).cloned()
    }

    /// Something that happened (kept for pages that connect later).
    pub fn event(&self, event: Event) {
        let mut s = self.lock();
        if s.events.len() == EVENTS_KEPT {
            s.events.remove(0);
            s.events_dropped += 1;
        }
        s.events.push(event);
        s.version += 1;
    }

    /// What a joining launcher posted.
    pub fn apply(&self, p: crate::scene::Publish) {
        if let Some(v) = p.vehicle {
            self.add_vehicle(v);
        }
        if let Some(s) = p.sample {
            self.publish(s);
        }
        for e in p.events {
            self.event(e);
        }
        if let Some(m) = p.mission {
            self.set_mission(m.system_id, m.mission);
        }
    }

    /// The plan drawn for vehicle `system_id` (an empty one clears it); the other
    /// vehicles' stay.
    pub fn set_mission(&self, system_id: u8, mission: Mission) {
        let mut s = self.lock();
        s.version += 1;
        let version = s.version;
        s.missions.insert(system_id, (version, mission));
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, LiveState> {
        // A publisher that panicked mid-update leaves whole values behind: keep serving.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// What one page has been sent so far.
#[derive(Debug, Default)]
pub(crate) struct Cursor {
    version: u64,
    vehicles: usize,
    /// The version of each vehicle's plan as sent.
    missions: BTreeMap<u8, u64>,
    /// Events sent, counting the dropped ones.
    events: u64,
}

impl Cursor {
    /// The update to send this page (JSON), or None when nothing changed: the latest sample
    /// of each vehicle, the vehicles and each vehicle's plan when new, the events not sent
    /// yet.
    pub(crate) fn update(&mut self, feed: &LiveFeed) -> Option<String> {
        let s = feed.lock();
        if s.version == self.version {
            return None;
        }
        self.version = s.version;
        let mut update = serde_json::json!({
            "type": "state",
            "samples": s.latest.values().collect::<Vec<_>>(),
        });
        if s.vehicles.len() != self.vehicles {
            self.vehicles = s.vehicles.len();
            update["vehicles"] = serde_json::json!(s.vehicles.values().collect::<Vec<_>>());
        }
        let mut missions = Vec::new();
        for (&system_id, (version, mission)) in &s.missions {
            if self.missions.insert(system_id, *version) != Some(*version) {
                missions.push(VehicleMission {
                    system_id,
                    mission: mission.clone(),
                });
            }
        }
        if !missions.is_empty() {
            update["missions"] = serde_json::json!(missions);
        }
        let total = s.events_dropped + s.events.len() as u64;
        if total > self.events {
            let new = (total - self.events).min(s.events.len() as u64) as usize;
            update["events"] = serde_json::json!(s.events[s.events.len() - new..]);
            self.events = total;
        }
        Some(update.to_string())
    }
}
