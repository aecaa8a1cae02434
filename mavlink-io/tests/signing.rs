//! MAVLink 2 signing on a link, and commands the dialect cannot name.

mod common;

use common::*;
use mavlink_io::mavlink::dialects::common::*;
use mavlink_io::mavlink::{self, MavHeader};
use mavlink_io::{
    RxStats, Signing, Sink, UnknownCommand, codec, decode_datagram_with, encode_with,
};

const KEY: [u8; 32] = [7; 32];

fn decode_signed(bytes: &[u8], signing: &Signing, stats: &mut RxStats) -> usize {
    let mut n = 0;
    decode_datagram_with(bytes, Some(signing), stats, &mut |_: MavHeader, _| n += 1);
    n
}

#[test]
fn signed_frames_verify_with_the_same_key() {
    let tx = Signing::new(KEY, 1);
    let rx = Signing::new(KEY, 0);
    let mut buf = Vec::new();
    let len = encode_with(header(1), &command_long(), Some(&tx), &mut buf);
    assert_eq!(buf[2] & 0x01, 0x01, "signed flag set");
    assert_eq!(len, buf.len());
    let mut stats = RxStats::default();
    assert_eq!(decode_signed(&buf, &rx, &mut stats), 1, "{stats:?}");
}

#[test]
fn replayed_signed_frame_is_rejected() {
    let tx = Signing::new(KEY, 1);
    let rx = Signing::new(KEY, 0);
    let mut buf = Vec::new();
    encode_with(header(1), &command_long(), Some(&tx), &mut buf);
    let mut stats = RxStats::default();
    assert_eq!(decode_signed(&buf, &rx, &mut stats), 1);
    assert_eq!(decode_signed(&buf, &rx, &mut stats), 0);
    assert_eq!(stats.bad_signature, 1);
}

#[test]
fn wrong_key_is_a_bad_signature() {
    let tx = Signing::new([8; 32], 1);
    let rx = Signing::new(KEY, 0);
    let mut buf = Vec::new();
    encode_with(header(1), &command_long(), Some(&tx), &mut buf);
    let mut stats = RxStats::default();
    assert_eq!(decode_signed(&buf, &rx, &mut stats), 0);
    assert_eq!(stats.bad_signature, 1, "{stats:?}");
}

#[test]
fn unsigned_frames_are_dropped_except_heartbeat_and_radio_status() {
    let rx = Signing::new(KEY, 0);
    let radio = Message::RADIO_STATUS(RADIO_STATUS_DATA::default());
    let mut buf = Vec::new();
    mavlink_io::encode(header(1), &command_long(), &mut buf);
    mavlink_io::encode(header(2), &heartbeat(), &mut buf);
    mavlink_io::encode(header(3), &radio, &mut buf);
    mavlink::write_v1_msg(&mut buf, header(4), &command_long()).expect("v1");
    let mut stats = RxStats::default();
    assert_eq!(decode_signed(&buf, &rx, &mut stats), 2);
    assert_eq!(stats.unsigned_dropped, 2, "{stats:?}");
}

use mavlink_io::Message;

#[derive(Default)]
struct Collect {
    messages: usize,
    unknown: Vec<UnknownCommand>,
}

impl Sink for Collect {
    fn message(&mut self, _: MavHeader, _: Message) {
        self.messages += 1;
    }
    fn unknown_command(&mut self, cmd: UnknownCommand) {
        self.unknown.push(cmd);
    }
}

/// A COMMAND_LONG for MAV_CMD 45_678 (not in common), from system 255 component 190.
fn unknown_command_long() -> Vec<u8> {
    let mut payload = [0u8; 33];
    payload[28..30].copy_from_slice(&45_678u16.to_le_bytes());
    payload[30] = 1;
    payload[31] = 1;
    let mut f = vec![0xFD, 33, 0, 0, 9, 255, 190, 76, 0, 0];
    f.extend_from_slice(&payload);
    let crc = mavlink::calculate_crc(&f[1..], 152); // COMMAND_LONG's CRC_EXTRA
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

#[test]
fn command_with_unknown_id_is_reported_not_lost() {
    let mut sink = Collect::default();
    let mut stats = RxStats::default();
    decode_datagram_with(&unknown_command_long(), None, &mut stats, &mut sink);
    assert_eq!(stats.unknown_command, 1, "{stats:?}");
    assert_eq!(sink.messages, 0);
    let cmd = sink.unknown[0];
    assert_eq!(
        (cmd.command, cmd.from_system, cmd.from_component),
        (45_678, 255, 190)
    );
    assert!(cmd.is_for(1, 1) && !cmd.is_for(2, 1));
}

#[test]
fn raw_ack_frames_with_valid_crc_and_the_raw_command_id() {
    let cmd = UnknownCommand {
        command: 45_678,
        from_system: 255,
        from_component: 190,
        target_system: 1,
        target_component: 1,
    };
    let mut buf = Vec::new();
    codec::encode_command_ack_raw(
        header(3),
        &cmd,
        MavResult::MAV_RESULT_UNSUPPORTED,
        None,
        &mut buf,
    );
    assert_eq!(&buf[7..10], &[77, 0, 0], "COMMAND_ACK");
    assert_eq!(
        &buf[10..13],
        &[0x6E, 0xB2, 3],
        "command 45678 LE, UNSUPPORTED"
    );
    // Our own decoder cannot type it either (MavCmd again), but the CRC must check.
    let mut stats = RxStats::default();
    mavlink_io::decode_datagram(&buf, &mut stats, &mut |_, _| {});
    assert_eq!((stats.bad_crc, stats.malformed), (0, 1), "{stats:?}");
}
