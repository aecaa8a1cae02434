use super::*;
use MavMissionResult::*;

/// A waypoint as MAVSDK sends it: 47.3980 N 8.5460 E, 10 m above home.
fn waypoint() -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: 0.5,
        param2: 1.0,
        param3: 0.0,
        param4: f32::NAN,
        x: 473_980_000,
        y: 85_460_000,
        z: 10.0,
        seq: 0,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        current: 1,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

/// The item, or the MISSION_ACK result that refuses it.
fn result(m: &MISSION_ITEM_INT_DATA, count: usize) -> Result<MissionItem, MavMissionResult> {
    item_from_int(m, count).map_err(|e| e.result())
}

fn result_float(m: &MISSION_ITEM_DATA, count: usize) -> Result<MissionItem, MavMissionResult> {
    item_from_float(m, count).map_err(|e| e.result())
}

fn with(f: impl FnOnce(&mut MISSION_ITEM_INT_DATA)) -> MISSION_ITEM_INT_DATA {
    let mut m = waypoint();
    f(&mut m);
    m
}

#[test]
fn mavsdk_waypoint() {
    let item = item_from_int(&waypoint(), 1).unwrap();
    let MissionItem::Waypoint(w) = item else {
        panic!("{item:?}")
    };
    assert!((w.position.lat_deg - 47.398).abs() < 1e-9);
    assert!((w.position.lon_deg - 8.546).abs() < 1e-9);
    assert_eq!(w.position.alt, Altitude::AboveHome(10.0));
    assert_eq!(w.hold_s, 0.5);
    assert_eq!(w.acceptance_radius_m, Some(1.0));
    assert_eq!(w.yaw_deg, None);
}

#[test]
fn qgc_non_int_global_frames_carry_1e7_degrees() {
    let m = with(|m| m.frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT);
    let Ok(MissionItem::Waypoint(w)) = item_from_int(&m, 1) else {
        panic!()
    };
    assert!((w.position.lat_deg - 47.398).abs() < 1e-9);
    let m = with(|m| {
        m.frame = MavFrame::MAV_FRAME_GLOBAL;
        m.z = 498.0;
    });
    let Ok(MissionItem::Waypoint(w)) = item_from_int(&m, 1) else {
        panic!()
    };
    assert_eq!(w.position.alt, Altitude::Amsl(498.0));
}

#[test]
fn zero_acceptance_radius_is_the_default() {
    let m = with(|m| m.param2 = 0.0);
    let Ok(MissionItem::Waypoint(w)) = item_from_int(&m, 1) else {
        panic!()
    };
    assert_eq!(w.acceptance_radius_m, None);
}

#[test]
fn refusals_name_the_field() {
    let cases: [(&str, MISSION_ITEM_INT_DATA, MavMissionResult); 17] = [
        (
            "terrain frame",
            with(|m| m.frame = MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT),
            MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (
            "local frame",
            with(|m| m.frame = MavFrame::MAV_FRAME_LOCAL_NED),
            MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (
            "waypoint in the mission frame",
            with(|m| m.frame = MavFrame::MAV_FRAME_MISSION),
            MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (
            "latitude 95°",
            with(|m| m.x = 950_000_000),
            MAV_MISSION_INVALID_PARAM5_X,
        ),
        (
            "longitude −181°",
            with(|m| m.y = -1_810_000_000),
            MAV_MISSION_INVALID_PARAM6_Y,
        ),
        (
            "altitude NaN",
            with(|m| m.z = f32::NAN),
            MAV_MISSION_INVALID_PARAM7,
        ),
        (
            "hold NaN",
            with(|m| m.param1 = f32::NAN),
            MAV_MISSION_INVALID_PARAM1,
        ),
        (
            "hold −1 s",
            with(|m| m.param1 = -1.0),
            MAV_MISSION_INVALID_PARAM1,
        ),
        (
            "radius NaN",
            with(|m| m.param2 = f32::NAN),
            MAV_MISSION_INVALID_PARAM2,
        ),
        (
            "yaw 400°",
            with(|m| m.param4 = 400.0),
            MAV_MISSION_INVALID_PARAM4,
        ),
        (
            "NAV_DELAY until 14:30:00",
            do_item(MavCmd::MAV_CMD_NAV_DELAY, [-1.0, 14.0, 30.0, 0.0]),
            MAV_MISSION_UNSUPPORTED,
        ),
        (
            "NAV_DELAY −2 s",
            do_item(MavCmd::MAV_CMD_NAV_DELAY, [-2.0, -1.0, -1.0, -1.0]),
            MAV_MISSION_INVALID_PARAM1,
        ),
        (
            "NAV_DELAY NaN",
            do_item(MavCmd::MAV_CMD_NAV_DELAY, [f32::NAN, -1.0, -1.0, -1.0]),
            MAV_MISSION_INVALID_PARAM1,
        ),
        (
            "gimbal pitch in a local frame",
            with(|m| {
                m.command = MavCmd::MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW;
                m.frame = MavFrame::MAV_FRAME_LOCAL_NED;
            }),
            MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (
            "VTOL transition (MAVSDK's TRANSITION_TO_FW)",
            do_item(
                MavCmd::MAV_CMD_DO_VTOL_TRANSITION,
                [4.0, 0.0, f32::NAN, f32::NAN],
            ),
            MAV_MISSION_UNSUPPORTED,
        ),
        (
            "camera trigger interval: a payload command not in the list",
            do_item(
                MavCmd::MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL,
                [2.0, 0.0, 0.0, 0.0],
            ),
            MAV_MISSION_UNSUPPORTED,
        ),
        (
            "loiter forever",
            with(|m| m.command = MavCmd::MAV_CMD_NAV_LOITER_UNLIM),
            MAV_MISSION_UNSUPPORTED,
        ),
    ];
    for (what, m, want) in cases {
        assert_eq!(result(&m, 1), Err(want), "{what}");
    }
    // The pilot is told what was refused, and for a delay which form it was.
    let unlimited = with(|m| m.command = MavCmd::MAV_CMD_NAV_LOITER_UNLIM);
    let why = item_from_int(&unlimited, 1).unwrap_err();
    assert_eq!(why.to_string(), "MAV_CMD_NAV_LOITER_UNLIM is not supported");
    let until = do_item(MavCmd::MAV_CMD_NAV_DELAY, [-1.0, 14.0, 30.0, 0.0]);
    let why = item_from_int(&until, 1).unwrap_err();
    assert_eq!(why, Refusal::DelayUntilTimeOfDay);
    assert!(why.to_string().contains("time of day"), "{why}");
}

/// An item in MAV_FRAME_MISSION with these parameters, x, y and z.
fn in_mission_frame(
    command: MavCmd,
    params: [f32; 4],
    (x, y, z): (i32, i32, f32),
) -> MISSION_ITEM_INT_DATA {
    with(|m| {
        m.command = command;
        m.frame = MavFrame::MAV_FRAME_MISSION;
        [m.param1, m.param2, m.param3, m.param4] = params;
        (m.x, m.y, m.z) = (x, y, z);
    })
}

fn do_item(command: MavCmd, params: [f32; 4]) -> MISSION_ITEM_INT_DATA {
    in_mission_frame(command, params, (0, 0, f32::NAN))
}

#[test]
fn change_speed_as_mavsdk_sends_it() {
    let m = do_item(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, 7.5, -1.0, 0.0]);
    assert_eq!(
        result(&m, 1),
        Ok(MissionItem::ChangeSpeed {
            speed_mps: Some(7.5)
        })
    );
    let m = do_item(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, -1.0, -1.0, 0.0]);
    assert_eq!(
        result(&m, 1),
        Ok(MissionItem::ChangeSpeed { speed_mps: None })
    );
    let m = do_item(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, f32::NAN, -1.0, 0.0]);
    assert_eq!(result(&m, 1), Err(MAV_MISSION_INVALID_PARAM2));
    let m = do_item(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, 80.0, -1.0, 0.0]);
    assert_eq!(result(&m, 1), Err(MAV_MISSION_INVALID_PARAM2));
}

#[test]
fn jump_targets_and_repeats() {
    let jump =
        |target: f32, repeat: f32| do_item(MavCmd::MAV_CMD_DO_JUMP, [target, repeat, 0.0, 0.0]);
    assert_eq!(
        result(&jump(1.0, 3.0), 4),
        Ok(MissionItem::Jump {
            target: 1,
            repeat: 3
        })
    );
    assert_eq!(result(&jump(4.0, 3.0), 4), Err(MAV_MISSION_INVALID_PARAM1));
    assert_eq!(result(&jump(1.5, 3.0), 4), Err(MAV_MISSION_INVALID_PARAM1));
    assert_eq!(
        result(&jump(f32::NAN, 3.0), 4),
        Err(MAV_MISSION_INVALID_PARAM1)
    );
    assert_eq!(result(&jump(-1.0, 3.0), 4), Err(MAV_MISSION_INVALID_PARAM1));
    assert_eq!(
        result(&jump(1.0, f32::NAN), 4),
        Err(MAV_MISSION_INVALID_PARAM2)
    );
    assert_eq!(result(&jump(1.0, -2.0), 4), Err(MAV_MISSION_INVALID_PARAM2));
}

#[test]
fn takeoff_and_land_without_a_position_stay_where_they_are() {
    let takeoff = with(|m| {
        m.command = MavCmd::MAV_CMD_NAV_TAKEOFF;
        (m.x, m.y, m.z) = (0, 0, 15.0);
    });
    assert_eq!(
        result(&takeoff, 1),
        Ok(MissionItem::Takeoff {
            alt: Altitude::AboveHome(15.0),
            lat_lon_deg: None,
            yaw_deg: None
        })
    );
    let land = with(|m| {
        m.command = MavCmd::MAV_CMD_NAV_LAND;
        (m.x, m.y, m.z, m.param4) = (0, 0, 0.0, 90.0);
    });
    assert_eq!(
        result(&land, 1),
        Ok(MissionItem::Land {
            lat_lon_deg: None,
            yaw_deg: Some(90.0)
        })
    );
}

#[test]
fn legacy_float_item_in_degrees() {
    let m = MISSION_ITEM_DATA {
        param1: 30.0,
        param2: 0.0,
        param3: 0.0,
        param4: 45.0,
        x: 47.398,
        y: 8.546,
        z: 20.0,
        seq: 0,
        command: MavCmd::MAV_CMD_NAV_LOITER_TIME,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    };
    let Ok(MissionItem::LoiterTime {
        position,
        time_s,
        yaw_deg,
    }) = item_from_float(&m, 1)
    else {
        panic!()
    };
    assert!((position.lat_deg - 47.398).abs() < 1e-5);
    assert_eq!((time_s, yaw_deg), (30.0, Some(45.0)));
    let nan_lat = MISSION_ITEM_DATA { x: f32::NAN, ..m };
    assert_eq!(result_float(&nan_lat, 1), Err(MAV_MISSION_INVALID_PARAM5_X));
}

#[test]
fn every_validation_name_maps_to_a_param() {
    for name in [
        "hold",
        "loiter time",
        "acceptance radius",
        "speed",
        "repeat",
        "yaw",
        "delay",
        "jump target",
    ] {
        let e = ItemError::Param { name, value: 0.0 };
        assert_ne!(item_error_result(&e), MAV_MISSION_INVALID, "{name}");
    }
}

/// Fields compared bit for bit, so NaN yaw equals NaN yaw.
fn wire(m: &MISSION_ITEM_INT_DATA) -> (MavFrame, MavCmd, [u32; 4], i32, i32, u32) {
    let p = [m.param1, m.param2, m.param3, m.param4].map(f32::to_bits);
    (m.frame, m.command, p, m.x, m.y, m.z.to_bits())
}

#[test]
fn canonical_forms_round_trip() {
    let items = [
        with(|m| {
            m.command = MavCmd::MAV_CMD_NAV_TAKEOFF;
            [m.param1, m.param2, m.param3] = [0.0; 3];
            (m.x, m.y) = (0, 0);
        }),
        waypoint(),
        with(|m| {
            m.frame = MavFrame::MAV_FRAME_GLOBAL_INT;
            (m.param1, m.param2, m.param4, m.z) = (0.0, 0.0, -90.0, 520.5);
        }),
        with(|m| {
            m.command = MavCmd::MAV_CMD_NAV_LOITER_TIME;
            (m.param1, m.param2, m.param4) = (12.0, 0.0, 180.0);
        }),
        with(|m| {
            m.command = MavCmd::MAV_CMD_NAV_LAND;
            [m.param1, m.param2, m.param3] = [0.0; 3];
            m.z = 0.0;
        }),
        do_item(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, 4.0, -1.0, 0.0]),
        do_item(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, -1.0, -1.0, 0.0]),
        do_item(MavCmd::MAV_CMD_DO_JUMP, [1.0, 2.0, 0.0, 0.0]),
        do_item(MavCmd::MAV_CMD_DO_JUMP, [0.0, -1.0, 0.0, 0.0]),
        do_item(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 4]),
        do_item(MavCmd::MAV_CMD_NAV_DELAY, [3.0, -1.0, -1.0, -1.0]),
    ];
    for (seq, sent) in items.iter().enumerate() {
        let mut sent = sent.clone();
        if sent.frame == MavFrame::MAV_FRAME_MISSION {
            sent.z = 0.0;
        }
        let item = item_from_int(&sent, items.len()).unwrap();
        let back = item_to_int(&item, seq as u16, (255, 190));
        assert_eq!(wire(&back), wire(&sent), "{item:?}");
        assert_eq!(
            (back.seq, back.target_system, back.target_component),
            (seq as u16, 255, 190)
        );
        assert_eq!(back.mission_type, MavMissionType::MAV_MISSION_TYPE_MISSION);
        assert_eq!(result(&back, items.len()), Ok(item));
    }
}

/// MAVSDK's items for `loiter_time_s`, `gimbal_pitch_deg`/`gimbal_yaw_deg` and each
/// `camera_action`, as its mission_impl.cpp (v3) writes them, and QGroundControl's gimbal.
fn mavsdk_extra_items() -> Vec<MISSION_ITEM_INT_DATA> {
    use MavCmd::*;
    let nan = f32::NAN;
    // GIMBAL_MANAGER_FLAGS_ROLL_LOCK | GIMBAL_MANAGER_FLAGS_PITCH_LOCK.
    let locks = 4 | 8;
    let item = in_mission_frame;
    vec![
        item(MAV_CMD_NAV_DELAY, [3.0, -1.0, -1.0, -1.0], (0, 0, 0.0)),
        // Gimbal control taken, pitch only, pitch and yaw.
        item(
            MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE,
            [-2.0, -2.0, -1.0, -1.0],
            (0, 0, 0.0),
        ),
        item(
            MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
            [-45.0, nan, nan, nan],
            (locks, 0, 0.0),
        ),
        item(
            MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
            [-90.0, 30.0, nan, nan],
            (locks, 0, 0.0),
        ),
        // Take photo, start photo interval 2.5 s, stop it, start and stop video.
        item(
            MAV_CMD_IMAGE_START_CAPTURE,
            [0.0, 0.0, 1.0, 0.0],
            (0, 0, nan),
        ),
        item(
            MAV_CMD_IMAGE_START_CAPTURE,
            [0.0, 2.5, 0.0, 0.0],
            (0, 0, nan),
        ),
        item(
            MAV_CMD_IMAGE_STOP_CAPTURE,
            [0.0, nan, nan, nan],
            (0, 0, nan),
        ),
        item(
            MAV_CMD_VIDEO_START_CAPTURE,
            [0.0, 0.0, nan, nan],
            (0, 0, nan),
        ),
        item(
            MAV_CMD_VIDEO_STOP_CAPTURE,
            [0.0, nan, nan, nan],
            (0, 0, nan),
        ),
        // Start photo distance 20 m, stop it.
        item(
            MAV_CMD_DO_SET_CAM_TRIGG_DIST,
            [20.0, 0.0, 1.0, nan],
            (0, 0, nan),
        ),
        item(
            MAV_CMD_DO_SET_CAM_TRIGG_DIST,
            [0.0, 0.0, 0.0, nan],
            (0, 0, nan),
        ),
        // Gimbal control released after the last item.
        item(
            MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE,
            [-3.0, -3.0, -1.0, -1.0],
            (0, 0, 0.0),
        ),
        // QGroundControl's camera section: gimbal pitch and yaw, mount mode 2 in z.
        item(
            MAV_CMD_DO_MOUNT_CONTROL,
            [-30.0, 0.0, 90.0, 0.0],
            (0, 0, 2.0),
        ),
    ]
}

#[test]
fn mavsdk_delay_gimbal_and_camera_items_come_back_bit_for_bit() {
    let items = mavsdk_extra_items();
    for (seq, sent) in items.iter().enumerate() {
        let command = sent.command;
        let item = item_from_int(sent, items.len()).unwrap_or_else(|e| panic!("{command:?}: {e}"));
        assert_eq!(
            item.is_nav(),
            command == MavCmd::MAV_CMD_NAV_DELAY,
            "{command:?}"
        );
        let back = item_to_int(&item, seq as u16, (255, 190));
        assert_eq!(wire(&back), wire(sent), "{item:?}");
    }
    assert_eq!(
        item_from_int(&items[0], 1),
        Ok(MissionItem::Delay { time_s: 3.0 })
    );
}

#[test]
fn every_payload_command_has_its_own_mav_cmd() {
    let cmds: Vec<MavCmd> = PayloadCommand::ALL.into_iter().map(payload_cmd).collect();
    for (i, c) in cmds.iter().enumerate() {
        assert!(!cmds[..i].contains(c), "{c:?} twice");
        let Ok(MissionItem::Payload { command, .. }) = item_from_int(&do_item(*c, [0.0; 4]), 1)
        else {
            panic!("{c:?}")
        };
        assert_eq!(payload_cmd(command), *c);
    }
}

#[test]
fn missions_numbers_are_mavlinks() {
    use missions::mav::{COMMANDS, FRAMES};
    for (n, name) in COMMANDS {
        let c = MavCmd::from_u16(n);
        assert_eq!(
            c.map(|c| format!("{c:?}")),
            Some(format!("MAV_CMD_{name}")),
            "{n}"
        );
    }
    for (n, name) in FRAMES {
        let f = MavFrame::from_u8(n);
        assert_eq!(
            f.map(|f| format!("{f:?}")),
            Some(format!("MAV_FRAME_{name}")),
            "{n}"
        );
    }
}
