use super::*;
use MavMissionResult::*;
use mavlink_io::mavlink::dialects::common::{
    MISSION_CLEAR_ALL_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_DATA, MISSION_REQUEST_LIST_DATA,
    MISSION_SET_CURRENT_DATA, MavCmd, MavFrame,
};
use missions::{Fence, GlobalPosition};

/// MAVSDK's default ids; the vehicle is system 1, component 1.
const GCS: (u8, u8) = (245, 190);
const QGC: (u8, u8) = (255, 190);
const MS: u64 = 1000;
const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

fn item(seq: u16, command: MavCmd, frame: MavFrame, p: [f32; 4], xyz: (i32, i32, f32)) -> Message {
    Message::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x: xyz.0,
        y: xyz.1,
        z: xyz.2,
        seq,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        current: (seq == 0) as u8,
        autocontinue: 1,
        mission_type: MISSION,
    })
}

fn waypoint(seq: u16, x: i32, y: i32, z: f32) -> Message {
    item(
        seq,
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        [0.0, 2.0, 0.0, f32::NAN],
        (x, y, z),
    )
}

/// Takeoff to 10 m, two waypoints near PX4's Zürich home, a speed change, land.
fn five_items() -> Vec<Message> {
    let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
    vec![
        item(
            0,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            rel,
            [0.0, 0.0, 0.0, f32::NAN],
            (0, 0, 10.0),
        ),
        waypoint(1, 473_980_000, 85_460_000, 10.0),
        item(
            2,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            MavFrame::MAV_FRAME_MISSION,
            [1.0, 3.0, -1.0, 0.0],
            (0, 0, 0.0),
        ),
        waypoint(3, 473_985_000, 85_455_000, 15.0),
        item(
            4,
            MavCmd::MAV_CMD_NAV_LAND,
            rel,
            [0.0, 0.0, 0.0, 90.0],
            (0, 0, 0.0),
        ),
    ]
}

fn count_msg(to_system: u8, n: u16, mission_type: MavMissionType) -> Message {
    Message::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: to_system,
        target_component: 1,
        mission_type,
        opaque_id: 0,
    })
}

/// One link's protocol and what the vehicle would hold: mission, fence, rally points.
struct Link {
    mt: MissionTransfer,
    mission: Mission,
    fence: Fence,
    rally: Vec<GlobalPosition>,
    /// What the vehicle's judge answers every complete upload with.
    verdict: Result<(), Refused>,
    out: Vec<Message>,
    events: Vec<MissionEvent>,
}

impl Link {
    fn new() -> Self {
        Self {
            mt: MissionTransfer::new(1, 1),
            mission: Mission::default(),
            fence: Fence::default(),
            rally: Vec::new(),
            verdict: Ok(()),
            out: Vec::new(),
            events: Vec::new(),
        }
    }

    /// Delivers `msg` from `from`; returns what went back.
    fn send(&mut self, from: (u8, u8), msg: Message, wall_us: u64) -> Vec<Message> {
        let verdict = self.verdict.clone();
        let judge = move |_: &Uploaded| verdict.clone();
        let onboard = Onboard {
            mission: &self.mission,
            fence: &self.fence,
            rally: &self.rally,
            judge: &judge,
        };
        let ev = self.mt.handle(from, &msg, &onboard, wall_us, &mut self.out);
        let cleared = |part: &Option<Part>, p: Part| part.is_none_or(|q| q == p);
        match &ev {
            Some(MissionEvent::Uploaded(Uploaded::Mission(m))) => self.mission = m.clone(),
            Some(MissionEvent::Uploaded(Uploaded::Fence(f))) => self.fence = f.fence.clone(),
            Some(MissionEvent::Uploaded(Uploaded::Rally(r))) => self.rally = r.clone(),
            Some(MissionEvent::Cleared(part)) => {
                if cleared(part, Part::Mission) {
                    self.mission = Mission::default();
                }
                if cleared(part, Part::Fence) {
                    self.fence = Fence::default();
                }
                if cleared(part, Part::Rally) {
                    self.rally.clear();
                }
            }
            _ => {}
        }
        self.events.extend(ev);
        std::mem::take(&mut self.out)
    }

    /// A link on which GCS has announced five items (at 0) and sent the first (at 1 ms);
    /// and the five items.
    fn five_item_upload_under_way() -> (Self, Vec<Message>) {
        let mut link = Self::new();
        let items = five_items();
        link.send(GCS, count_msg(1, 5, MISSION), 0);
        link.send(GCS, items[0].clone(), MS);
        (link, items)
    }

    fn tick(&mut self, wall_us: u64) -> Vec<Message> {
        self.mt.tick(wall_us, &mut self.out);
        std::mem::take(&mut self.out)
    }

    /// Uploads `items` from GCS without loss; returns the final answer.
    fn upload(&mut self, items: &[Message]) -> Vec<Message> {
        self.upload_as(MISSION, items)
    }

    /// Uploads `items` of `mission_type` from GCS without loss; returns the final answer.
    fn upload_as(&mut self, mission_type: MavMissionType, items: &[Message]) -> Vec<Message> {
        let mut reply = self.send(GCS, count_msg(1, items.len() as u16, mission_type), 0);
        for (i, it) in items.iter().enumerate() {
            reply = self.send(GCS, it.clone(), (i as u64 + 1) * 10 * MS);
        }
        reply
    }
}

fn ack_of(to: (u8, u8), result: MavMissionResult, t: MavMissionType) -> Message {
    ack(to, result, t)
}

fn req(seq: u16) -> Message {
    request(GCS, seq, MISSION)
}

/// Item fields compared bit for bit (NaN yaw equals NaN yaw).
fn wire(m: &Message) -> (u16, MavFrame, MavCmd, [u32; 4], i32, i32, u32) {
    let Message::MISSION_ITEM_INT(m) = m else {
        panic!("not an item: {m:?}")
    };
    let p = [m.param1, m.param2, m.param3, m.param4].map(f32::to_bits);
    (m.seq, m.frame, m.command, p, m.x, m.y, m.z.to_bits())
}

fn clear_all(t: MavMissionType) -> Message {
    Message::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: t,
    })
}

fn list_request(t: MavMissionType) -> Message {
    Message::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: t,
    })
}

fn item_request(seq: u16) -> Message {
    Message::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: 1,
        target_component: 1,
        mission_type: MISSION,
    })
}

#[test]
fn five_item_upload_then_download_gives_the_same_items() {
    let mut link = Link::new();
    let items = five_items();
    assert_eq!(link.send(GCS, count_msg(1, 5, MISSION), 0), vec![req(0)]);
    for (i, it) in items.iter().enumerate().take(4) {
        assert_eq!(
            link.send(GCS, it.clone(), i as u64 * MS),
            vec![req(i as u16 + 1)]
        );
    }
    assert_eq!(
        link.send(GCS, items[4].clone(), 5 * MS),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, MISSION)]
    );
    assert_eq!(link.events.len(), 1);
    assert_eq!(link.mission.items.len(), 5);
    assert_eq!(
        link.mission.items[2],
        MissionItem::ChangeSpeed {
            speed_mps: Some(3.0)
        }
    );

    // Download from another peer on the same link.
    let id = link.ids().mission;
    assert_eq!(
        link.send(QGC, list_request(MISSION), 10 * MS),
        vec![Message::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 5,
            target_system: QGC.0,
            target_component: QGC.1,
            mission_type: MISSION,
            opaque_id: id,
        })]
    );
    for (seq, sent) in items.iter().enumerate() {
        let back = link.send(QGC, item_request(seq as u16), 11 * MS);
        assert_eq!(back.len(), 1);
        assert_eq!(wire(&back[0]), wire(sent), "item {seq}");
        let Message::MISSION_ITEM_INT(m) = &back[0] else {
            unreachable!()
        };
        assert_eq!((m.target_system, m.target_component), QGC);
        assert_eq!(m.mission_type, MISSION);
    }
    assert_eq!(
        link.send(QGC, item_request(5), 12 * MS),
        vec![ack_of(QGC, MAV_MISSION_INVALID_SEQUENCE, MISSION)]
    );
    // The GCS's final ACK ends the download, quietly.
    assert!(
        link.send(QGC, ack_of((1, 1), MAV_MISSION_ACCEPTED, MISSION), 13 * MS)
            .is_empty()
    );
    assert_eq!(link.events.len(), 1);
}

#[test]
fn a_lost_item_is_requested_again_after_250_ms() {
    let mut link = Link::new();
    let items = five_items();
    link.send(GCS, count_msg(1, 3, MISSION), 0);
    assert_eq!(link.send(GCS, items[0].clone(), 20 * MS), vec![req(1)]);
    // Item 1 is lost on the way.
    assert!(link.tick(269 * MS).is_empty());
    assert_eq!(link.tick(270 * MS), vec![req(1)]);
    assert!(link.tick(370 * MS).is_empty());
    assert_eq!(link.send(GCS, items[1].clone(), 400 * MS), vec![req(2)]);
    assert_eq!(
        link.send(GCS, items[3].clone().with_seq(2), 410 * MS),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, MISSION)]
    );
    assert_eq!(link.mission.items.len(), 3);
}

trait WithSeq {
    fn with_seq(self, seq: u16) -> Self;
}

impl WithSeq for Message {
    fn with_seq(mut self, seq: u16) -> Self {
        if let Message::MISSION_ITEM_INT(m) = &mut self {
            m.seq = seq;
        }
        self
    }
}

#[test]
fn five_lost_requests_cancel_the_upload_and_keep_the_old_mission() {
    let mut link = Link::new();
    link.upload(&five_items()[..2]);
    let old = link.mission.clone();
    assert_eq!(old.items.len(), 2);

    let t0 = 1_000 * MS;
    link.send(GCS, count_msg(1, 4, MISSION), t0);
    let mut sent = Vec::new();
    for t in (t0..t0 + 3_000 * MS).step_by(10 * MS as usize) {
        sent.extend(link.tick(t));
    }
    let mut want = vec![req(0); 5];
    want.push(ack_of(GCS, MAV_MISSION_OPERATION_CANCELLED, MISSION));
    assert_eq!(sent, want);
    assert!(!link.mt.uploading());
    // A late item finds no upload.
    assert!(
        link.send(GCS, five_items()[0].clone(), t0 + 3_100 * MS)
            .is_empty()
    );
    assert_eq!(link.mission, old);
    assert_eq!(link.events.len(), 1);
}

#[test]
fn cancel_time_is_six_item_timeouts() {
    let mut link = Link::new();
    link.send(GCS, count_msg(1, 4, MISSION), 0);
    for k in 1..=5 {
        assert_eq!(link.tick(k * 250 * MS), vec![req(0)], "retry {k}");
    }
    assert!(link.tick(1_500 * MS - 1).is_empty());
    assert_eq!(
        link.tick(1_500 * MS),
        vec![ack_of(GCS, MAV_MISSION_OPERATION_CANCELLED, MISSION)]
    );
}

#[test]
fn bad_items_are_refused_with_the_matching_result_and_the_old_mission_kept() {
    let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
    let wp = MavCmd::MAV_CMD_NAV_WAYPOINT;
    let cases = [
        (
            "terrain frame",
            item(
                1,
                wp,
                MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
                [0.0; 4],
                (473_980_000, 85_460_000, 10.0),
            ),
            MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (
            "latitude 95°",
            waypoint(1, 950_000_000, 85_460_000, 10.0),
            MAV_MISSION_INVALID_PARAM5_X,
        ),
        (
            "longitude 200°",
            waypoint(1, 473_980_000, 2_000_000_000, 10.0),
            MAV_MISSION_INVALID_PARAM6_Y,
        ),
        (
            "altitude NaN",
            waypoint(1, 473_980_000, 85_460_000, f32::NAN),
            MAV_MISSION_INVALID_PARAM7,
        ),
        (
            "NAV_LOITER_UNLIM",
            item(
                1,
                MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
                rel,
                [0.0; 4],
                (473_980_000, 85_460_000, 10.0),
            ),
            MAV_MISSION_UNSUPPORTED,
        ),
        (
            "hold NaN",
            item(
                1,
                wp,
                rel,
                [f32::NAN, 0.0, 0.0, 0.0],
                (473_980_000, 85_460_000, 10.0),
            ),
            MAV_MISSION_INVALID_PARAM1,
        ),
        (
            "DO_JUMP to item 3 of 3",
            item(
                1,
                MavCmd::MAV_CMD_DO_JUMP,
                MavFrame::MAV_FRAME_MISSION,
                [3.0, 1.0, 0.0, 0.0],
                (0, 0, 0.0),
            ),
            MAV_MISSION_INVALID_PARAM1,
        ),
    ];
    for (what, bad, result) in cases {
        let mut link = Link::new();
        link.upload(&five_items()[..1]);
        let old = link.mission.clone();
        link.send(GCS, count_msg(1, 3, MISSION), 100 * MS);
        assert_eq!(
            link.send(GCS, waypoint(0, 473_980_000, 85_460_000, 5.0), 110 * MS),
            vec![req(1)]
        );
        assert_eq!(
            link.send(GCS, bad, 120 * MS),
            vec![ack_of(GCS, result, MISSION)],
            "{what}"
        );
        assert!(!link.mt.uploading(), "{what}");
        // Nothing more is asked for, and the rest is ignored.
        assert!(link.tick(2_000 * MS).is_empty(), "{what}");
        assert!(
            link.send(GCS, waypoint(2, 473_980_000, 85_460_000, 5.0), 2_010 * MS)
                .is_empty()
        );
        assert_eq!(link.mission, old, "{what}");
        // The first upload's, then the refusal to tell the pilot about.
        assert_eq!(link.events.len(), 2, "{what}");
        let Some(MissionEvent::Refused {
            part: Part::Mission,
            refused: Refused {
                seq: 1, result: r, ..
            },
        }) = link.events.last()
        else {
            panic!("{what}: {:?}", link.events)
        };
        assert_eq!(*r, result, "{what}");
    }
}

#[test]
fn absurd_counts_get_no_space() {
    let mut link = Link::new();
    link.upload(&five_items());
    // MISSION_COUNT.count is a u16: 100000 arrives as 100000 mod 65536.
    for n in [(100_000u32 % 65_536) as u16, u16::MAX, MAX_ITEMS as u16 + 1] {
        assert_eq!(
            link.send(GCS, count_msg(1, n, MISSION), 0),
            vec![ack_of(GCS, MAV_MISSION_NO_SPACE, MISSION)],
            "count {n}"
        );
    }
    assert_eq!(
        link.send(GCS, count_msg(1, MAX_ITEMS as u16, MISSION), 0),
        vec![req(0)]
    );
    assert_eq!(link.mission.items.len(), 5);
}

#[test]
fn clear_all_and_count_zero_clear() {
    let mut link = Link::new();
    link.upload(&five_items());
    assert_eq!(
        link.send(GCS, clear_all(MISSION), 0),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, MISSION)]
    );
    assert_eq!(
        link.events.last(),
        Some(&MissionEvent::Cleared(Some(Part::Mission)))
    );
    assert!(link.mission.items.is_empty());

    link.upload(&five_items());
    assert_eq!(
        link.send(GCS, count_msg(1, 0, MISSION), 0),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, MISSION)]
    );
    assert_eq!(
        link.events.last(),
        Some(&MissionEvent::Cleared(Some(Part::Mission)))
    );
    assert_eq!(
        link.send(GCS, list_request(MISSION), 0),
        vec![count(GCS, &[], MISSION)]
    );
}

#[test]
fn set_current_in_range_only() {
    let mut link = Link::new();
    link.upload(&five_items());
    let set = |seq| {
        Message::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
        })
    };
    assert!(link.send(GCS, set(4), 0).is_empty());
    assert_eq!(link.events.last(), Some(&MissionEvent::SetCurrent(4)));
    let before = link.events.len();
    let said = link.send(GCS, set(5), 0);
    assert_eq!(link.events.len(), before, "nothing for the vehicle to do");
    match &said[..] {
        [Message::STATUSTEXT(t)] => {
            let text = String::from_utf8_lossy(t.text.as_slice());
            assert!(text.contains("5 not in the list (5 items)"), "{text}");
        }
        other => panic!("one STATUSTEXT, not {other:?}"),
    }
}

const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;

/// A fence or rally item: command, param1, position (1e7 degrees), z, frame GLOBAL_INT.
fn plan_item(
    mission_type: MavMissionType,
    seq: u16,
    command: MavCmd,
    param1: f32,
    xyz: (i32, i32, f32),
) -> Message {
    let Message::MISSION_ITEM_INT(mut m) = item(
        seq,
        command,
        MavFrame::MAV_FRAME_GLOBAL_INT,
        [param1, 0.0, 0.0, 0.0],
        xyz,
    ) else {
        unreachable!()
    };
    m.mission_type = mission_type;
    m.current = 0;
    m.autocontinue = 0;
    Message::MISSION_ITEM_INT(m)
}

/// A square inclusion of four vertices and an exclusion circle, near PX4's Zürich home.
fn fence_upload() -> Vec<Message> {
    let v = MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
    let corners = [
        (-5_000, -5_000),
        (5_000, -5_000),
        (5_000, 5_000),
        (-5_000, 5_000),
    ];
    let mut items: Vec<Message> = corners
        .iter()
        .enumerate()
        .map(|(i, (dn, de))| {
            plan_item(
                FENCE,
                i as u16,
                v,
                4.0,
                (473_977_420 + dn, 85_455_940 + de, 0.0),
            )
        })
        .collect();
    items.push(plan_item(
        FENCE,
        4,
        MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
        12.5,
        (473_979_000, 85_457_000, 0.0),
    ));
    items
}

fn rally_upload() -> Vec<Message> {
    let p = |seq, dn| {
        plan_item(
            RALLY,
            seq,
            MavCmd::MAV_CMD_NAV_RALLY_POINT,
            0.0,
            (473_977_420 + dn, 85_455_940, 20.0),
        )
    };
    vec![p(0, 3_000), p(1, -3_000)]
}

/// Downloads `mission_type` as QGC; the items, compared on the wire.
fn download_as(link: &mut Link, mission_type: MavMissionType) -> Vec<Message> {
    let listed = link.send(QGC, list_request(mission_type), 0);
    let [Message::MISSION_COUNT(c)] = &listed[..] else {
        panic!("{listed:?}")
    };
    assert_eq!(c.mission_type, mission_type);
    (0..c.count)
        .map(|seq| {
            let req = Message::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: 1,
                target_component: 1,
                mission_type,
            });
            let mut back = link.send(QGC, req, 0);
            assert_eq!(back.len(), 1, "{back:?}");
            back.remove(0)
        })
        .collect()
}

fn items_of(msgs: &[Message]) -> Vec<MISSION_ITEM_INT_DATA> {
    msgs.iter()
        .map(|m| match m {
            Message::MISSION_ITEM_INT(m) => m.clone(),
            other => panic!("not an item: {other:?}"),
        })
        .collect()
}

impl Link {
    fn ids(&self) -> PlanIds {
        Onboard {
            mission: &self.mission,
            fence: &self.fence,
            rally: &self.rally,
            judge: &|_| Ok(()),
        }
        .ids()
    }

    /// The opaque_id of the MISSION_COUNT a download of `mission_type` starts with.
    fn listed_id(&mut self, mission_type: MavMissionType) -> u32 {
        match &self.send(QGC, list_request(mission_type), 0)[..] {
            [Message::MISSION_COUNT(c)] => c.opaque_id,
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn plan_ids_change_with_what_is_on_board_and_only_then() {
    let mut link = Link::new();
    assert_eq!(
        link.ids(),
        PlanIds::default(),
        "no plan: 0, the protocol's none"
    );
    link.upload(&five_items());
    let first = link.ids();
    assert_ne!(first.mission, 0);
    assert_eq!((first.fence, first.rally), (0, 0));
    // A download is listed with the id MISSION_CURRENT gives, whoever asks.
    assert_eq!(link.listed_id(MISSION), first.mission);
    assert_eq!(
        plan_id(&items_of(&download_as(&mut link, MISSION))),
        first.mission
    );
    // The same plan again keeps its id; one altitude changed changes it.
    link.upload(&five_items());
    assert_eq!(link.ids(), first);
    let mut higher = five_items();
    higher[3] = waypoint(3, 473_985_000, 85_455_000, 16.0);
    link.upload(&higher);
    assert_ne!(link.ids().mission, first.mission);
    assert_ne!(link.ids().mission, 0);
    // Each part has its own.
    link.upload_as(FENCE, &fence_upload());
    link.upload_as(RALLY, &rally_upload());
    let all = link.ids();
    assert!(all.fence != 0 && all.rally != 0 && all.fence != all.rally);
    assert_eq!(link.listed_id(FENCE), all.fence);
    assert_eq!(link.listed_id(RALLY), all.rally);
    link.send(GCS, clear_all(MavMissionType::MAV_MISSION_TYPE_ALL), 0);
    assert_eq!(link.ids(), PlanIds::default());
}

/// Retargeted to QGC, as a download addresses them.
fn to_qgc(items: &[Message]) -> Vec<Message> {
    items
        .iter()
        .map(|m| {
            let Message::MISSION_ITEM_INT(mut m) = m.clone() else {
                unreachable!()
            };
            (m.target_system, m.target_component) = QGC;
            Message::MISSION_ITEM_INT(m)
        })
        .collect()
}

#[test]
fn fence_and_rally_round_trip_each_stored_apart() {
    let mut link = Link::new();
    link.upload(&five_items());
    let fence = fence_upload();
    assert_eq!(
        link.upload_as(FENCE, &fence),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, FENCE)]
    );
    assert_eq!(link.fence.regions.len(), 2);
    assert_eq!(
        link.upload_as(RALLY, &rally_upload()),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, RALLY)]
    );
    assert_eq!(link.rally.len(), 2);
    // Each downloads as it went up (canonical GLOBAL_INT, z 0 for the fence), and the
    // mission is untouched.
    assert_eq!(download_as(&mut link, FENCE), to_qgc(&fence));
    assert_eq!(download_as(&mut link, RALLY), to_qgc(&rally_upload()));
    assert_eq!(link.mission.items.len(), 5);
    let back = download_as(&mut link, MISSION);
    assert_eq!(back.len(), 5);
    // A fence item past the end: INVALID_SEQUENCE for that type.
    let req = Message::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 5,
        target_system: 1,
        target_component: 1,
        mission_type: FENCE,
    });
    assert_eq!(
        link.send(QGC, req, 0),
        vec![ack_of(QGC, MAV_MISSION_INVALID_SEQUENCE, FENCE)]
    );
    // Clearing the fence leaves the mission and the rally points; ALL clears everything.
    let clear = clear_all;
    assert_eq!(
        link.send(GCS, clear(FENCE), 0),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, FENCE)]
    );
    assert!(link.fence.is_empty() && link.rally.len() == 2 && link.mission.items.len() == 5);
    assert_eq!(
        link.send(GCS, list_request(FENCE), 0),
        vec![count(GCS, &[], FENCE)]
    );
    let all = MavMissionType::MAV_MISSION_TYPE_ALL;
    assert_eq!(
        link.send(GCS, clear(all), 0),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, all)]
    );
    assert_eq!(link.events.last(), Some(&MissionEvent::Cleared(None)));
    assert!(link.rally.is_empty() && link.mission.items.is_empty());
    // Count 0 clears one type.
    link.upload_as(RALLY, &rally_upload());
    assert_eq!(
        link.send(GCS, count_msg(1, 0, RALLY), 0),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, RALLY)]
    );
    assert!(link.rally.is_empty());
}

#[test]
fn a_refused_fence_or_rally_upload_keeps_the_old_one() {
    let mut link = Link::new();
    link.upload_as(FENCE, &fence_upload());
    let old = link.fence.clone();
    // Vertex 2 says the polygon has five vertices: refused there, nothing more asked.
    let mut bad = fence_upload();
    if let Message::MISSION_ITEM_INT(m) = &mut bad[2] {
        m.param1 = 5.0;
    }
    link.send(GCS, count_msg(1, 5, FENCE), 0);
    link.send(GCS, bad[0].clone(), MS);
    link.send(GCS, bad[1].clone(), 2 * MS);
    let refused = link.send(GCS, bad[2].clone(), 3 * MS);
    assert_eq!(
        refused,
        vec![ack_of(GCS, MAV_MISSION_INVALID_PARAM1, FENCE)]
    );
    assert!(!link.mt.uploading());
    assert_eq!(link.fence, old);
    let Some(MissionEvent::Refused {
        part: Part::Fence,
        refused: Refused { seq: 2, why, .. },
    }) = link.events.last()
    else {
        panic!("{:?}", link.events)
    };
    assert!(
        why.contains("polygon begun at item 0 has 2 of its 4"),
        "{why}"
    );
    // A count larger than a fence holds.
    assert_eq!(
        link.send(GCS, count_msg(1, MAX_FENCE_ITEMS as u16 + 1, FENCE), 0),
        vec![ack_of(GCS, MAV_MISSION_NO_SPACE, FENCE)]
    );
    assert_eq!(
        link.send(GCS, count_msg(1, MAX_RALLY_POINTS as u16 + 1, RALLY), 0),
        vec![ack_of(GCS, MAV_MISSION_NO_SPACE, RALLY)]
    );
    // A mission item in a fence upload is unsupported there.
    link.send(GCS, count_msg(1, 1, FENCE), 0);
    let wp = plan_item(
        FENCE,
        0,
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        0.0,
        (473_977_420, 85_455_940, 5.0),
    );
    assert_eq!(
        link.send(GCS, wp, 0),
        vec![ack_of(GCS, MAV_MISSION_UNSUPPORTED, FENCE)]
    );
    // An item of another type during the upload: an error, the upload goes on.
    link.send(GCS, count_msg(1, 2, RALLY), 0);
    assert_eq!(
        link.send(GCS, waypoint(0, 473_977_420, 85_455_940, 5.0), 0),
        vec![ack_of(GCS, MAV_MISSION_ERROR, MISSION)]
    );
    assert!(link.mt.uploading());
    // The vehicle's judge refuses a complete upload: its ACK and reason, the old kept.
    link.verdict = Err(Refused {
        seq: 4,
        result: MAV_MISSION_DENIED,
        why: "fence region 1 leaves home outside the geofence".into(),
    });
    assert_eq!(
        link.upload_as(FENCE, &fence_upload()),
        vec![ack_of(GCS, MAV_MISSION_DENIED, FENCE)]
    );
    assert_eq!(link.fence, old);
    assert!(matches!(
        link.events.last(),
        Some(MissionEvent::Refused {
            part: Part::Fence,
            refused: Refused { seq: 4, .. }
        })
    ));
    link.upload(&five_items());
    assert!(
        link.mission.items.is_empty(),
        "a judged mission is refused too"
    );
}

#[test]
fn messages_for_others_are_ignored() {
    let mut link = Link::new();
    assert!(link.send(GCS, count_msg(2, 3, MISSION), 0).is_empty());
    let mut to_camera = count_msg(1, 3, MISSION);
    if let Message::MISSION_COUNT(m) = &mut to_camera {
        m.target_component = 100;
    }
    assert!(link.send(GCS, to_camera, 0).is_empty());
    assert!(!link.mt.uploading());
    // Broadcast, and PX4's mission-planner component id, are ours.
    assert_eq!(link.send(GCS, count_msg(0, 3, MISSION), 0), vec![req(0)]);
    let mut to_planner = count_msg(1, 3, MISSION);
    if let Message::MISSION_COUNT(m) = &mut to_planner {
        m.target_component = 190;
    }
    assert_eq!(link.send(GCS, to_planner, 0), vec![req(0)]);
}

#[test]
fn out_of_order_items_are_requested_again_and_duplicates_ignored() {
    let (mut link, items) = Link::five_item_upload_under_way();
    assert_eq!(link.send(GCS, items[2].clone(), 2 * MS), vec![req(1)]);
    assert!(link.send(GCS, items[0].clone(), 3 * MS).is_empty());
    assert_eq!(link.send(GCS, items[1].clone(), 4 * MS), vec![req(2)]);
}

#[test]
fn a_new_count_restarts_and_another_peer_is_told_busy() {
    let (mut link, items) = Link::five_item_upload_under_way();
    assert_eq!(
        link.send(QGC, count_msg(1, 2, MISSION), 2 * MS),
        vec![ack_of(QGC, MAV_MISSION_ERROR, MISSION)]
    );
    assert_eq!(
        link.send(GCS, count_msg(1, 2, MISSION), 3 * MS),
        vec![req(0)]
    );
    link.send(GCS, items[0].clone(), 4 * MS);
    assert_eq!(
        link.send(GCS, items[1].clone(), 5 * MS),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, MISSION)]
    );
    assert_eq!(link.mission.items.len(), 2);
}

#[test]
fn a_repeated_last_item_after_a_lost_ack_is_acknowledged_again() {
    let mut link = Link::new();
    let items = five_items();
    link.upload(&items[..2]);
    assert_eq!(
        link.send(GCS, items[1].clone(), 1_500 * MS),
        vec![ack_of(GCS, MAV_MISSION_ACCEPTED, MISSION)]
    );
    assert_eq!(link.events.len(), 1);
}

#[test]
fn the_gcs_can_cancel_an_upload() {
    let mut link = Link::new();
    link.send(GCS, count_msg(1, 5, MISSION), 0);
    let cancel = ack_of((1, 1), MAV_MISSION_OPERATION_CANCELLED, MISSION);
    assert!(link.send(GCS, cancel, MS).is_empty());
    assert!(!link.mt.uploading());
    assert!(link.tick(10_000 * MS).is_empty());
    assert!(link.events.is_empty());
}

#[test]
fn legacy_request_is_answered_with_an_int_item() {
    let mut link = Link::new();
    let items = five_items();
    link.upload(&items);
    let legacy = |seq| {
        Message::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        })
    };
    let back = link.send(GCS, legacy(1), 0);
    assert_eq!(wire(&back[0]), wire(&items[1]));
    assert_eq!(
        link.send(GCS, legacy(9), 0),
        vec![ack_of(GCS, MAV_MISSION_INVALID_SEQUENCE, MISSION)]
    );
}

#[test]
fn download_serves_the_mission_as_it_was_listed() {
    let mut link = Link::new();
    let items = five_items();
    link.upload(&items);
    link.send(QGC, list_request(MISSION), 0);
    // Another link replaces the mission meanwhile.
    link.mission = Mission::default();
    let back = link.send(QGC, item_request(4), MS);
    assert_eq!(wire(&back[0]), wire(&items[4]));
    // Once the download is idle past its time-out, requests see the current mission.
    link.tick(MS + DOWNLOAD_IDLE_US);
    assert_eq!(
        link.send(QGC, item_request(4), 2 * MS + DOWNLOAD_IDLE_US),
        vec![ack_of(QGC, MAV_MISSION_INVALID_SEQUENCE, MISSION)]
    );
}

#[test]
fn mission_current_reports_state_and_total() {
    let status = |count, current, state| MissionStatus {
        count,
        current,
        state,
    };
    let cases = [
        (
            status(0, 0, VehicleMissionState::NoMission),
            MissionState::MISSION_STATE_NO_MISSION,
            0,
            u16::MAX,
        ),
        (
            status(5, 0, VehicleMissionState::NotStarted),
            MissionState::MISSION_STATE_NOT_STARTED,
            0,
            5,
        ),
        (
            status(5, 2, VehicleMissionState::Active),
            MissionState::MISSION_STATE_ACTIVE,
            1,
            5,
        ),
        (
            status(5, 2, VehicleMissionState::Paused),
            MissionState::MISSION_STATE_PAUSED,
            2,
            5,
        ),
        (
            status(5, 5, VehicleMissionState::Complete),
            MissionState::MISSION_STATE_COMPLETE,
            0,
            5,
        ),
    ];
    for (s, state, mode, total) in cases {
        let ids = PlanIds {
            mission: 7,
            fence: 8,
            rally: 9,
        };
        let Message::MISSION_CURRENT(m) = mission_current(&s, ids) else {
            panic!()
        };
        assert_eq!(
            (m.seq, m.total, m.mission_state, m.mission_mode),
            (s.current, total, state, mode)
        );
        assert_eq!((m.mission_id, m.fence_id, m.rally_points_id), (7, 8, 9));
    }
    assert_eq!(
        mission_item_reached(3),
        Message::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq: 3 })
    );
}
