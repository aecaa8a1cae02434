//! The ULog reader on damaged, foreign and hand-built input: never a panic, damage named
//! by its byte offset, unknown messages skipped, PX4's nested types and padding read.

use flightlog::ulog::{Error, Format, Level, Log, Row, Type, Writer};
use proptest::prelude::*;

/// A small valid log; returns it and the offset where each message starts.
fn sample() -> (Vec<u8>, Vec<usize>) {
    let mut w = Writer::new(Vec::new(), 0).unwrap();
    w.format(&Format::new("sensor_baro").field(Type::F32, "pressure_pa"))
        .unwrap();
    w.info_str("sys_name", "quadsitl").unwrap();
    w.param_i32("SYS_AUTOSTART", 4001).unwrap();
    let id = w.subscribe("sensor_baro", 0).unwrap();
    for i in 0..5 {
        let mut row = Row::new(i * 10_000);
        row.push_f32(101_325.0 - i as f32);
        w.data(id, &row).unwrap();
    }
    w.log(Level::Info, 60_000, "done").unwrap();
    let bytes = w.into_inner().unwrap();
    let mut starts = Vec::new();
    let mut at = 16;
    while at < bytes.len() {
        starts.push(at);
        at += 3 + u16::from_le_bytes([bytes[at], bytes[at + 1]]) as usize;
    }
    (bytes, starts)
}

/// Appends a raw message.
fn message(out: &mut Vec<u8>, ty: u8, body: &[u8]) {
    out.extend_from_slice(&(body.len() as u16).to_le_bytes());
    out.push(ty);
    out.extend_from_slice(body);
}

#[test]
fn every_truncation_reads_up_to_the_cut() {
    let (bytes, starts) = sample();
    for cut in 0..bytes.len() {
        let part = &bytes[..cut];
        if cut < 16 {
            assert!(matches!(Log::parse_lossy(part), Err(Error::NotUlog)));
            continue;
        }
        let log = Log::parse_lossy(part).unwrap();
        let on_boundary = cut == 16 || starts.contains(&cut);
        match &log.damage {
            None => assert!(on_boundary, "cut {cut}"),
            Some(d) => {
                assert!(!on_boundary, "cut {cut}");
                // Named by the start of the message it cut.
                let last = *starts.iter().rev().find(|&&s| s < cut).unwrap();
                assert_eq!(d.offset, last, "cut {cut}");
                assert!(matches!(Log::parse(part), Err(Error::Corrupt(_))));
            }
        }
        // Messages: B F I P A, then the five rows, then L.
        let end = |i: usize| starts.get(i + 1).copied().unwrap_or(bytes.len());
        let whole_rows = (5..10).filter(|&i| end(i) <= cut).count();
        let rows = log.dataset("sensor_baro", 0).map_or(0, |d| d.len());
        assert_eq!(rows, whole_rows, "cut {cut}");
    }
}

#[test]
fn unknown_message_types_are_skipped() {
    let (mut bytes, _) = sample();
    let tail = bytes.split_off(bytes.len() - 3 - 13);
    message(&mut bytes, b'Z', b"from a newer PX4");
    message(
        &mut bytes,
        b'S',
        &[0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12],
    );
    bytes.extend_from_slice(&tail);
    let log = Log::parse(&bytes).unwrap();
    assert_eq!(log.unknown_messages, 1);
    assert_eq!(log.logged[0].text, "done");
}

#[test]
fn a_bad_row_is_skipped_and_named() {
    let (mut bytes, starts) = sample();
    // The first data row's size one byte short: the row no longer fits its format, and
    // what follows is misframed; the first damage is the row.
    let first_row = starts[5];
    assert_eq!(bytes[first_row + 2], b'D');
    bytes[first_row] -= 1;
    let log = Log::parse_lossy(&bytes).unwrap();
    let damage = log.damage.as_ref().unwrap();
    assert_eq!(
        (damage.offset, damage.what),
        (first_row, "data row size differs from its format")
    );
    assert!(matches!(Log::parse(&bytes), Err(Error::Corrupt(d)) if d.offset == first_row));
}

#[test]
fn refused_flag_bits_are_an_error() {
    let (mut bytes, _) = sample();
    // incompat_flags[0] is body byte 8 of 'B'; bit 0 (data appended) is fine, bit 1 not.
    bytes[16 + 3 + 8] = 0x01;
    assert!(Log::parse(&bytes).is_ok());
    bytes[16 + 3 + 8] = 0x02;
    assert!(matches!(Log::parse(&bytes), Err(Error::Incompatible(2))));
}

#[test]
fn px4_nested_types_and_padding_flatten_like_pyulog() {
    let mut b = b"ULog\x01\x12\x35\x01".to_vec();
    b.extend_from_slice(&0u64.to_le_bytes());
    message(&mut b, b'B', &[0; 40]);
    message(
        &mut b,
        b'F',
        b"esc_report:int32_t esc_rpm;uint8_t esc_state;uint8_t[3] _padding0;",
    );
    message(
        &mut b,
        b'F',
        b"esc_status:uint64_t timestamp;uint8_t esc_count;uint8_t[7] _padding0;esc_report[2] esc;uint8_t[4] _padding1;",
    );
    message(&mut b, b'A', b"\x00\x03\x00esc_status");
    let mut row = vec![3, 0];
    row.extend_from_slice(&42u64.to_le_bytes());
    row.extend_from_slice(&[2, 0, 0, 0, 0, 0, 0, 0]);
    for (rpm, state) in [(1200i32, 1u8), (-5, 2)] {
        row.extend_from_slice(&rpm.to_le_bytes());
        row.extend_from_slice(&[state, 0, 0, 0]);
    }
    // PX4 leaves trailing padding out of the row; both lengths must read.
    message(&mut b, b'D', &row);
    row.extend_from_slice(&[0; 4]);
    message(&mut b, b'D', &row);
    let log = Log::parse(&b).unwrap();
    let esc = log.dataset("esc_status", 0).unwrap();
    assert_eq!(
        esc.field_names(),
        [
            "timestamp",
            "esc_count",
            "esc[0].esc_rpm",
            "esc[0].esc_state",
            "esc[1].esc_rpm",
            "esc[1].esc_state"
        ]
    );
    assert_eq!(esc.column("esc[1].esc_rpm").unwrap(), [-5.0, -5.0]);
    assert_eq!(esc.column("esc[0].esc_state").unwrap(), [1.0, 1.0]);
    assert_eq!(esc.timestamps_us(), [42, 42]);
}

#[test]
fn self_nesting_formats_are_damage_not_a_stack_overflow() {
    let mut b = b"ULog\x01\x12\x35\x01".to_vec();
    b.extend_from_slice(&0u64.to_le_bytes());
    message(&mut b, b'F', b"loop:uint64_t timestamp;loop inner;");
    message(
        &mut b,
        b'F',
        b"huge:uint64_t timestamp;float[4000000000] x;",
    );
    message(&mut b, b'A', b"\x00\x00\x00loop");
    message(&mut b, b'A', b"\x00\x01\x00huge");
    let log = Log::parse_lossy(&b).unwrap();
    assert!(log.damage.is_some());
    assert!(log.datasets.is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_bytes_after_a_header_never_panic(tail in proptest::collection::vec(any::<u8>(), 0..400)) {
        let mut b = b"ULog\x01\x12\x35\x01".to_vec();
        b.extend_from_slice(&[0; 8]);
        b.extend_from_slice(&tail);
        let _ = Log::parse_lossy(&b);
    }

    #[test]
    fn flipped_bytes_never_panic(at in 0usize..1000, value in any::<u8>()) {
        let (mut bytes, _) = sample();
        let n = bytes.len();
        bytes[at % n] = value;
        let _ = Log::parse_lossy(&bytes);
    }
}
