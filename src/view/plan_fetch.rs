//! The plan the vehicle holds, fetched for the live page over the view link the way a
//! ground station keeps its copy: MISSION_CURRENT's mission_id, fence_id and
//! rally_points_id say which part changed on board, and that part is downloaded by the
//! mission protocol (MISSION_REQUEST_LIST, a MISSION_REQUEST_INT per item, MISSION_ACK).
//! One part at a time; a lost message is asked again. Pure: the caller passes the clock
//! in and sends what lands in `out` to the vehicle.

use std::time::{Duration, Instant};

use mavlink_io::Message;
use mavlink_io::mavlink::dialects::common::{
    MISSION_ACK_DATA, MISSION_CURRENT_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_INT_DATA,
    MISSION_REQUEST_LIST_DATA, MavMissionResult, MavMissionType,
};
use missions::Plan;

use crate::mavlink_client::plan::{Flavour, PARTS, fill};

/// A request not answered within this long is sent again (wall clock; loopback answers in
/// well under a millisecond, a busy vehicle in a few).
const ANSWER_WAIT: Duration = Duration::from_millis(300);
/// Requests sent again before a download is given up…
const MAX_RETRIES: u8 = 5;
/// …and tried afresh after this long.
const RETRY_AFTER: Duration = Duration::from_secs(2);

/// A download under way.
struct Download {
    /// Index in [`PARTS`].
    part: usize,
    /// The id the vehicle listed the part with, and its items, once MISSION_COUNT came.
    listed: Option<(u32, u16)>,
    items: Vec<MISSION_ITEM_INT_DATA>,
    asked_at: Instant,
    retries: u8,
}

/// The plan as last fetched, and what is being fetched.
pub struct PlanFetch {
    /// The vehicle (system, component) the requests are addressed to.
    vehicle: (u8, u8),
    /// The system id this side speaks as (what the vehicle's answers are addressed to).
    own_system: u8,
    /// Each part's id as the vehicle last said it (in [`PARTS`]' order).
    on_board: [Option<u32>; 3],
    /// Each part's id as fetched, and its items.
    fetched: [Option<(u32, Vec<MISSION_ITEM_INT_DATA>)>; 3],
    download: Option<Download>,
    /// A download given up: none is started again before this.
    resting_until: Option<Instant>,
}

fn part_of(mission_type: MavMissionType) -> Option<usize> {
    PARTS.iter().position(|(t, _)| *t == mission_type)
}

impl PlanFetch {
    pub fn new(vehicle: (u8, u8), own_system: u8) -> PlanFetch {
        PlanFetch {
            vehicle,
            own_system,
            on_board: [None; 3],
            fetched: [None, None, None],
            download: None,
            resting_until: None,
        }
    }

    /// A message from the vehicle; true when it completed a part that differs from the one
    /// fetched before (the plan is then [`PlanFetch::plan`]).
    pub fn on_message(&mut self, msg: &Message, now: Instant, out: &mut Vec<Message>) -> bool {
        match msg {
            Message::MISSION_CURRENT(c) => {
                self.on_current(c);
                false
            }
            Message::MISSION_COUNT(c) if self.for_us(c.target_system) => {
                let Some(d) = &mut self.download else {
                    return false;
                };
                if part_of(c.mission_type) != Some(d.part) || d.listed.is_some() {
                    return false;
                }
                d.listed = Some((c.opaque_id, c.count));
                self.next(now, out)
            }
            Message::MISSION_ITEM_INT(m) if self.for_us(m.target_system) => {
                let Some(d) = &mut self.download else {
                    return false;
                };
                if part_of(m.mission_type) != Some(d.part)
                    || d.listed.is_none()
                    || usize::from(m.seq) != d.items.len()
                {
                    return false;
                }
                d.items.push(m.clone());
                self.next(now, out)
            }
            // The vehicle ended the download (a sequence it no longer has: the part changed
            // meanwhile): started again from the list.
            Message::MISSION_ACK(a) if self.for_us(a.target_system) => {
                if self
                    .download
                    .as_ref()
                    .is_some_and(|d| part_of(a.mission_type) == Some(d.part))
                {
                    self.download = None;
                    self.start_if_due(now, out);
                }
                false
            }
            _ => false,
        }
    }

    fn for_us(&self, target_system: u8) -> bool {
        target_system == self.own_system
    }

    fn on_current(&mut self, c: &MISSION_CURRENT_DATA) {
        for (k, (t, _)) in PARTS.iter().enumerate() {
            self.on_board[k] = Some(match t {
                MavMissionType::MAV_MISSION_TYPE_FENCE => c.fence_id,
                MavMissionType::MAV_MISSION_TYPE_RALLY => c.rally_points_id,
                _ => c.mission_id,
            });
        }
    }

    /// Starts a download a changed part needs, asks again what went unanswered, gives up a
    /// download that stays unanswered.
    pub fn tick(&mut self, now: Instant, out: &mut Vec<Message>) {
        let Some(d) = &mut self.download else {
            self.start_if_due(now, out);
            return;
        };
        if now - d.asked_at < ANSWER_WAIT {
            return;
        }
        if d.retries >= MAX_RETRIES {
            self.download = None;
            self.resting_until = Some(now + RETRY_AFTER);
            return;
        }
        d.retries += 1;
        self.ask(now, out);
    }

    /// The part to fetch: one whose id on board is not the one fetched (a vehicle without
    /// ids says 0 throughout: each part is fetched once).
    fn stale_part(&self) -> Option<usize> {
        (0..PARTS.len()).find(|&k| {
            self.on_board[k]
                .is_some_and(|id| self.fetched[k].as_ref().is_none_or(|(f, _)| *f != id))
        })
    }

    fn start_if_due(&mut self, now: Instant, out: &mut Vec<Message>) {
        if self.resting_until.is_some_and(|t| now < t) {
            return;
        }
        let Some(part) = self.stale_part() else {
            return;
        };
        self.download = Some(Download {
            part,
            listed: None,
            items: Vec::new(),
            asked_at: now,
            retries: 0,
        });
        self.ask(now, out);
    }

    /// The request the download waits on: the list, or the next item.
    fn ask(&mut self, now: Instant, out: &mut Vec<Message>) {
        let (target_system, target_component) = self.vehicle;
        let Some(d) = &mut self.download else {
            return;
        };
        d.asked_at = now;
        let mission_type = PARTS[d.part].0;
        out.push(match d.listed {
            None => Message::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                target_system,
                target_component,
                mission_type,
            }),
            Some(_) => Message::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq: d.items.len() as u16,
                target_system,
                target_component,
                mission_type,
            }),
        });
    }

    /// After an answer: the next item asked for, or the part complete (acknowledged, kept;
    /// true when it differs from what was fetched before).
    fn next(&mut self, now: Instant, out: &mut Vec<Message>) -> bool {
        let Some(d) = &mut self.download else {
            return false;
        };
        let Some((id, count)) = d.listed else {
            return false;
        };
        d.retries = 0;
        if d.items.len() < usize::from(count) {
            self.ask(now, out);
            return false;
        }
        let (target_system, target_component) = self.vehicle;
        let mission_type = PARTS[d.part].0;
        out.push(Message::MISSION_ACK(MISSION_ACK_DATA {
            target_system,
            target_component,
            mavtype: MavMissionResult::MAV_MISSION_ACCEPTED,
            mission_type,
            opaque_id: 0,
        }));
        let part = d.part;
        let items = std::mem::take(&mut d.items);
        self.download = None;
        // Kept under the id it was listed with: if the part changed since, MISSION_CURRENT
        // says so and it is fetched again. A vehicle that lists without ids is taken at
        // MISSION_CURRENT's word.
        let id = if id == 0 && count > 0 {
            self.on_board[part].unwrap_or(0)
        } else {
            id
        };
        let changed = self.fetched[part]
            .as_ref()
            .is_none_or(|(_, before)| *before != items);
        self.fetched[part] = Some((id, items));
        self.start_if_due(now, out);
        changed
    }

    /// The plan as fetched (parts not fetched yet are empty; an item the vehicle should
    /// not have served is left out with its part).
    pub fn plan(&self) -> Plan {
        let mut plan = Plan::default();
        for (k, (mission_type, name)) in PARTS.iter().enumerate() {
            if let Some((_, items)) = &self.fetched[k] {
                let mut part = Plan::default();
                if fill(&mut part, *mission_type, name, items.clone(), Flavour::Px4).is_ok() {
                    match mission_type {
                        MavMissionType::MAV_MISSION_TYPE_FENCE => plan.fence = part.fence,
                        MavMissionType::MAV_MISSION_TYPE_RALLY => plan.rally = part.rally,
                        _ => plan.mission = part.mission,
                    }
                }
            }
        }
        plan
    }
}

#[cfg(test)]
mod tests {
    use mavlink_io::units::deg_from_e7;
    use missions::Mission;
    use missions::{Altitude, Fence, FenceRegion, FenceShape, GlobalPosition, LatLon};

    use super::*;
    use crate::gcs::mission_transfer::{MissionTransfer, Onboard, PlanIds, Uploaded};
    use crate::view::plan::tests::waypoint;

    const VIEW: (u8, u8) = (255, 190);
    const VEHICLE: (u8, u8) = (61, 1);
    const STEP: Duration = Duration::from_millis(100);

    /// Positions given in 1e-7 degrees, as they travel, so they come back bit for bit.
    fn at(lat_e7: i32, lon_e7: i32, up_m: f64) -> GlobalPosition {
        GlobalPosition {
            lat_deg: deg_from_e7(lat_e7),
            lon_deg: deg_from_e7(lon_e7),
            alt: Altitude::AboveHome(up_m),
        }
    }

    fn mission(up_m: f64) -> Mission {
        Mission {
            items: vec![
                waypoint(at(473_980_000, 85_456_000, up_m)),
                waypoint(at(473_981_000, 85_457_000, up_m)),
                waypoint(at(473_979_000, 85_458_000, up_m)),
            ],
        }
    }

    /// A vehicle's mission protocol, the real one, and the plan it holds.
    struct Vehicle {
        link: MissionTransfer,
        plan: Plan,
    }

    impl Vehicle {
        fn new() -> Vehicle {
            Vehicle {
                link: MissionTransfer::new(VEHICLE.0, VEHICLE.1),
                plan: Plan {
                    mission: mission(10.0),
                    fence: Fence {
                        regions: vec![FenceRegion {
                            inclusion: true,
                            shape: FenceShape::Circle {
                                center: LatLon {
                                    lat_deg: deg_from_e7(473_977_420),
                                    lon_deg: deg_from_e7(85_455_940),
                                },
                                radius_m: 300.0,
                            },
                        }],
                    },
                    rally: vec![at(473_978_000, 85_455_000, 20.0)],
                    planned_home: None,
                },
            }
        }

        fn answer(&mut self, msg: &Message, wall_us: u64) -> Vec<Message> {
            let mut out = Vec::new();
            let judge = |_: &Uploaded| Ok(());
            let onboard = Onboard {
                mission: &self.plan.mission,
                fence: &self.plan.fence,
                rally: &self.plan.rally,
                judge: &judge,
            };
            let _ = self.link.handle(VIEW, msg, &onboard, wall_us, &mut out);
            out
        }

        fn ids(&self) -> PlanIds {
            Onboard {
                mission: &self.plan.mission,
                fence: &self.plan.fence,
                rally: &self.plan.rally,
                judge: &|_| Ok(()),
            }
            .ids()
        }

        fn current(&self) -> Message {
            let ids = self.ids();
            Message::MISSION_CURRENT(MISSION_CURRENT_DATA {
                mission_id: ids.mission,
                fence_id: ids.fence,
                rally_points_id: ids.rally,
                ..Default::default()
            })
        }
    }

    /// Runs the fetch against `vehicle` for `rounds` steps of [`STEP`], the vehicle's
    /// answers dropped where `lose` says (by their count); returns the requests sent and
    /// how many times a changed plan was reported.
    fn run(
        fetch: &mut PlanFetch,
        vehicle: &mut Vehicle,
        start: Instant,
        rounds: u32,
        lose: &dyn Fn(usize) -> bool,
    ) -> (Vec<Message>, usize) {
        let (mut sent, mut changes, mut answers) = (Vec::new(), 0, 0);
        for k in 0..rounds {
            let now = start + STEP * k;
            let mut out = Vec::new();
            fetch.tick(now, &mut out);
            while !out.is_empty() {
                let mut next = Vec::new();
                for m in out.drain(..) {
                    sent.push(m.clone());
                    for reply in vehicle.answer(&m, now.duration_since(start).as_micros() as u64) {
                        answers += 1;
                        if !lose(answers) && fetch.on_message(&reply, now, &mut next) {
                            changes += 1;
                        }
                    }
                }
                out = next;
            }
        }
        (sent, changes)
    }

    fn lists(sent: &[Message]) -> Vec<MavMissionType> {
        sent.iter()
            .filter_map(|m| match m {
                Message::MISSION_REQUEST_LIST(l) => Some(l.mission_type),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn the_plan_on_board_is_fetched_through_losses_and_again_only_when_it_changes() {
        let mut vehicle = Vehicle::new();
        let mut fetch = PlanFetch::new(VEHICLE, VIEW.0);
        let start = Instant::now();
        let mut out = Vec::new();
        assert!(!fetch.on_message(&vehicle.current(), start, &mut out));
        // Every third answer lost: each is asked again.
        let (sent, changes) = run(&mut fetch, &mut vehicle, start, 60, &|n| n % 3 == 0);
        assert_eq!(changes, 3, "fence, rally points and mission, each once");
        assert_eq!(fetch.plan(), vehicle.plan);
        assert!(
            sent.iter().any(|m| matches!(m, Message::MISSION_ACK(_))),
            "each download is acknowledged"
        );
        // Heard again unchanged: nothing is asked.
        let later = start + STEP * 60;
        fetch.on_message(&vehicle.current(), later, &mut out);
        let (sent, changes) = run(&mut fetch, &mut vehicle, later, 10, &|_| false);
        assert!(sent.is_empty() && changes == 0, "{sent:?}");
        // The mission replaced on board: only it is fetched again.
        vehicle.plan.mission = mission(15.0);
        let later = later + STEP * 10;
        fetch.on_message(&vehicle.current(), later, &mut out);
        let (sent, changes) = run(&mut fetch, &mut vehicle, later, 10, &|_| false);
        assert_eq!(lists(&sent), [MavMissionType::MAV_MISSION_TYPE_MISSION]);
        assert_eq!(changes, 1);
        assert_eq!(fetch.plan(), vehicle.plan);
    }

    #[test]
    fn a_vehicle_that_stops_answering_is_given_up_then_asked_again_later() {
        let mut vehicle = Vehicle::new();
        let mut fetch = PlanFetch::new(VEHICLE, VIEW.0);
        let start = Instant::now();
        fetch.on_message(&vehicle.current(), start, &mut Vec::new());
        // Nothing comes back for 5 s of wall clock: the list is asked 1 + MAX_RETRIES
        // times, then the fetch rests, then asks afresh.
        let (sent, changes) = run(&mut fetch, &mut vehicle, start, 50, &|_| true);
        assert_eq!(changes, 0);
        let asked = lists(&sent).len();
        let per_try = 1 + usize::from(MAX_RETRIES);
        assert!(
            asked > per_try && asked <= 2 * per_try,
            "{asked} lists asked"
        );
        assert_eq!(fetch.plan(), Plan::default());
        // Answered again: the plan comes.
        let later = start + STEP * 50;
        let (_, changes) = run(&mut fetch, &mut vehicle, later, 60, &|_| false);
        assert_eq!(changes, 3);
        assert_eq!(fetch.plan(), vehicle.plan);
    }
}
