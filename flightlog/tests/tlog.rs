//! tlog round trip with frames the mavlink crate makes; damaged files end cleanly.

use flightlog::tlog::{Reader, Stop, Writer};
use mavlink::dialects::common::{self, MavMessage};
use mavlink::{MavHeader, SigningConfig, SigningData};

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(common::HEARTBEAT_DATA {
        custom_mode: 65536,
        mavtype: common::MavType::MAV_TYPE_QUADROTOR,
        autopilot: common::MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: common::MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
        system_status: common::MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn attitude(t_ms: u32) -> MavMessage {
    MavMessage::ATTITUDE(common::ATTITUDE_DATA {
        time_boot_ms: t_ms,
        roll: 0.1,
        pitch: -0.2,
        yaw: 3.0,
        ..Default::default()
    })
}

fn header(sequence: u8) -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: 1,
        sequence,
    }
}

/// Records of v2, v1 and signed v2 frames, with their times and frames.
fn sample() -> (Vec<u8>, Vec<(u64, Vec<u8>)>) {
    let t0 = 1_766_000_000_000_000u64;
    let mut records = Vec::new();
    for i in 0..5u8 {
        let mut frame = Vec::new();
        mavlink::write_v2_msg(&mut frame, header(i), &attitude(u32::from(i) * 20)).unwrap();
        records.push((t0 + u64::from(i) * 20_000, frame));
    }
    let mut v1 = Vec::new();
    mavlink::write_v1_msg(&mut v1, header(5), &heartbeat()).unwrap();
    records.push((t0 + 200_000, v1));
    let signing = SigningData::from_config(SigningConfig::new([7; 32], 0, true, false));
    let mut signed = Vec::new();
    mavlink::write_v2_msg_signed(&mut signed, header(6), &heartbeat(), Some(&signing)).unwrap();
    records.push((t0 + 300_000, signed));

    let mut w = Writer::new(Vec::new());
    for (t, frame) in &records {
        w.write(*t, frame).unwrap();
    }
    (w.into_inner().unwrap(), records)
}

#[test]
fn records_are_a_big_endian_time_then_the_frame() {
    let (bytes, records) = sample();
    assert_eq!(&bytes[..8], &records[0].0.to_be_bytes());
    assert_eq!(bytes[8], 0xFD);
    assert_eq!(
        bytes.len(),
        records.iter().map(|(_, f)| 8 + f.len()).sum::<usize>()
    );
}

#[test]
fn frames_and_messages_round_trip() {
    let (bytes, records) = sample();
    let mut reader = Reader::new(&bytes);
    let frames: Vec<(u64, Vec<u8>)> = reader.frames().map(|(t, f)| (t, f.to_vec())).collect();
    assert_eq!(frames, records);
    assert_eq!(reader.stop(), None);
    // The signed frame carries its flag and 13 signature bytes after the CRC.
    assert_eq!(frames[6].1[2] & 0x01, 0x01);
    assert_eq!(frames[6].1.len(), 10 + frames[6].1[1] as usize + 2 + 13);

    let mut reader = Reader::new(&bytes);
    let messages: Vec<_> = reader.messages().collect();
    assert_eq!(messages.len(), 7);
    assert_eq!((reader.bad_crc(), reader.undecodable()), (0, 0));
    let (t, h, m) = &messages[3];
    assert_eq!(*t, records[3].0);
    assert_eq!(h.sequence, 3);
    match m {
        MavMessage::ATTITUDE(a) => assert_eq!((a.time_boot_ms, a.pitch), (60, -0.2)),
        other => panic!("{other:?}"),
    }
    assert!(matches!(messages[5].2, MavMessage::HEARTBEAT(_)));
    assert!(matches!(messages[6].2, MavMessage::HEARTBEAT(_)));
}

#[test]
fn bad_crc_is_skipped_and_reading_goes_on() {
    let (mut bytes, _) = sample();
    // A payload byte of the second record.
    let second = 8 + (bytes[9] as usize + 12);
    bytes[second + 8 + 12] ^= 0xFF;
    let mut reader = Reader::new(&bytes);
    assert_eq!(reader.messages().count(), 6);
    assert_eq!((reader.bad_crc(), reader.undecodable()), (1, 0));
    assert_eq!(reader.stop(), None);
}

#[test]
fn every_truncation_ends_cleanly() {
    let (bytes, records) = sample();
    let mut ends = vec![0];
    for (_, f) in &records {
        ends.push(ends.last().unwrap() + 8 + f.len());
    }
    for cut in 0..bytes.len() {
        let mut reader = Reader::new(&bytes[..cut]);
        let n = reader.messages().count();
        let whole = ends.iter().filter(|&&e| e <= cut).count() - 1;
        assert_eq!(n, whole, "cut at {cut}");
        let at_boundary = ends.contains(&cut);
        assert_eq!(reader.stop().is_none(), at_boundary, "cut at {cut}");
        if let Some(Stop::Truncated(at)) = reader.stop() {
            assert_eq!(at, ends[whole]);
        }
    }
}

#[test]
fn garbage_stops_without_panicking() {
    let mut bytes = vec![0u8; 8];
    bytes.extend_from_slice(b"not mavlink at all");
    let mut reader = Reader::new(&bytes);
    assert_eq!(reader.frames().count(), 0);
    assert_eq!(reader.stop(), Some(Stop::NotAFrame(0)));
    let mut state = 0x1234_5678u32;
    for len in 0..300 {
        let noise = (0..len)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                state as u8
            })
            .collect::<Vec<u8>>();
        let mut noise = noise;
        // A marker where a frame starts, so lengths and CRCs of noise get exercised.
        if let Some(b) = noise.get_mut(8) {
            *b = if len % 2 == 0 { 0xFD } else { 0xFE };
        }
        let mut reader = Reader::new(&noise);
        let _ = reader.messages().count();
    }
}

#[test]
fn messages_outside_the_common_dialect_are_counted_apart() {
    let (mut bytes, records) = sample();
    // Rewrite the first frame's message id to one common lacks (ArduPilot's AHRS, 163),
    // CRC left as it was: not decodable, and not called a CRC failure.
    bytes[8 + 7] = 163;
    let mut reader = Reader::new(&bytes);
    assert_eq!(reader.messages().count(), records.len() - 1);
    assert_eq!((reader.bad_crc(), reader.undecodable()), (0, 1));
}

#[test]
fn a_datagram_splits_into_its_frames_past_garbage() {
    use mavlink::dialects::common::{HEARTBEAT_DATA, MavMessage};
    let header = mavlink::MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 7,
    };
    let mut one = Vec::new();
    mavlink::write_v2_msg(
        &mut one,
        header,
        &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
    )
    .unwrap();
    let mut datagram = vec![0x00, 0x42];
    datagram.extend_from_slice(&one);
    datagram.extend_from_slice(&one);
    // A third frame cut off: not a frame.
    datagram.extend_from_slice(&one[..5]);
    let frames: Vec<&[u8]> = flightlog::tlog::split_frames(&datagram).collect();
    assert_eq!(frames, vec![&one[..], &one[..]]);
    assert_eq!(flightlog::tlog::split_frames(&[]).count(), 0);
    assert_eq!(flightlog::tlog::split_frames(&[1, 2, 3]).count(), 0);
}
