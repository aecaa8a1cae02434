//! Nothing that arrives may panic: random bytes, random payloads behind valid CRCs, mutations.

mod common;

use common::*;
use mavlink_io::mavlink::{self, Message as _};
use mavlink_io::{Message, RxStats, StreamDecoder, encode};

fn known_ids() -> Vec<u32> {
    (0..100_000)
        .filter(|&id| Message::default_message_from_id(id).is_some())
        .collect()
}

#[test]
fn random_datagrams_never_panic() {
    let mut rng = XorShift(0xDEAD_BEEF_CAFE_F00D);
    let mut stats = RxStats::default();
    let mut buf = Vec::new();
    for _ in 0..10_000 {
        buf.clear();
        let len = rng.below(600) as usize;
        buf.extend((0..len).map(|_| rng.byte()));
        // Seed some start markers so candidate frames, not just skips, are exercised.
        for _ in 0..rng.below(4) {
            if !buf.is_empty() {
                let at = rng.below(buf.len() as u64) as usize;
                buf[at] = if rng.below(2) == 0 { 0xFD } else { 0xFE };
            }
        }
        mavlink_io::decode_datagram(&buf, &mut stats, &mut |_, _| {});
    }
    assert!(stats.garbage_bytes > 0);
    assert!(stats.rejected() > 0, "{stats:?}");
}

#[test]
fn random_payloads_behind_valid_crcs_never_panic() {
    let ids = known_ids();
    assert!(ids.len() > 200, "common has a few hundred messages");
    let mut rng = XorShift(7);
    let mut stats = RxStats::default();
    let mut frame = Vec::new();
    for _ in 0..20_000 {
        let id = ids[rng.below(ids.len() as u64) as usize];
        let len = rng.below(256) as usize;
        frame.clear();
        if id < 256 && rng.below(4) == 0 {
            frame.extend_from_slice(&[0xFE, len as u8, 0, 1, 1, id as u8]);
        } else {
            let b = id.to_le_bytes();
            frame.extend_from_slice(&[0xFD, len as u8, 0, 0, 0, 1, 1, b[0], b[1], b[2]]);
        }
        frame.extend((0..len).map(|_| rng.byte()));
        let crc = mavlink::calculate_crc(&frame[1..], Message::extra_crc(id));
        frame.extend_from_slice(&crc.to_le_bytes());
        mavlink_io::decode_datagram(&frame, &mut stats, &mut |_, _| {});
    }
    assert_eq!(
        stats.bad_crc + stats.unknown_id + stats.truncated,
        0,
        "{stats:?}"
    );
    assert!(stats.frames_ok > 10_000, "{stats:?}");
    assert!(
        stats.malformed > 0,
        "random enum values are refused: {stats:?}"
    );
}

#[test]
fn mutated_frames_never_panic_and_never_decode_wrongly_unnoticed() {
    let mut rng = XorShift(99);
    let mut stats = RxStats::default();
    let mut buf = Vec::new();
    for i in 0..10_000u64 {
        buf.clear();
        encode(header(i as u8), &hil_sensor(i, 0), &mut buf);
        encode(header(i as u8), &command_long(), &mut buf);
        match rng.below(3) {
            0 => {
                let at = rng.below(buf.len() as u64) as usize;
                buf[at] ^= 1 << rng.below(8);
            }
            1 => buf.truncate(rng.below(buf.len() as u64) as usize),
            _ => {
                let at = rng.below(buf.len() as u64) as usize;
                buf.insert(at, rng.byte());
            }
        }
        mavlink_io::decode_datagram(&buf, &mut stats, &mut |_, m| {
            // Whatever survives must be one of the two messages, exactly.
            assert!(
                same(&m, &hil_sensor(i, 0)) || same(&m, &command_long()),
                "{m:?}"
            );
        });
    }
    assert!(stats.rejected() > 0);
}

#[test]
fn random_stream_chunks_never_panic_and_stay_bounded() {
    let mut rng = XorShift(1234);
    let mut dec = StreamDecoder::new();
    let mut stats = RxStats::default();
    let mut bytes = Vec::new();
    let mut frames = 0u64;
    for i in 0..5_000u64 {
        bytes.clear();
        if rng.below(3) == 0 {
            bytes.extend((0..rng.below(300)).map(|_| rng.byte()));
        } else {
            encode(header(i as u8), &actuators(i), &mut bytes);
        }
        let mut rest = &bytes[..];
        while !rest.is_empty() {
            let n = (1 + rng.below(rest.len() as u64)) as usize;
            dec.push(&rest[..n], &mut stats, &mut |_, _| frames += 1);
            rest = &rest[n..];
        }
        assert!(dec.pending() < mavlink::consts::MAX_FRAME_SIZE);
    }
    assert!(frames > 2_500, "{frames} frames, {stats:?}");
}
