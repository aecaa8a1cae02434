//! Write a ULog file, read it back: every kind of message survives with its values.

use flightlog::ulog::{Error, Format, Level, Log, ParamValue, Row, Type, Value, Writer};

fn attitude() -> Format {
    Format::new("vehicle_attitude")
        .array(Type::F32, 4, "q")
        .field(Type::U8, "quat_reset_counter")
}

fn status() -> Format {
    Format::new("vehicle_status")
        .field(Type::I32, "nav_state")
        .field(Type::Bool, "armed")
        .field(Type::F64, "alt_amsl_m")
        .field(Type::I64, "big")
        .array(Type::Char, 4, "tag")
}

/// A small log with everything the writer can write.
fn sample() -> Vec<u8> {
    let mut w = Writer::new(Vec::new(), 1_000).unwrap();
    w.format(&attitude()).unwrap();
    w.format(&status()).unwrap();
    w.info_str("sys_name", "quadsitl").unwrap();
    w.info_u32("ver_sw_release", 0x0102_0300).unwrap();
    w.info_i32("time_ref_utc", -3600).unwrap();
    w.param_f32("MC_ROLL_P", 6.5).unwrap();
    w.param_i32("SYS_AUTOSTART", 4001).unwrap();
    let att0 = w.subscribe("vehicle_attitude", 0).unwrap();
    let att1 = w.subscribe("vehicle_attitude", 1).unwrap();
    let st = w.subscribe("vehicle_status", 0).unwrap();
    for i in 0..10u64 {
        let t = 2_000 + i * 4_000;
        let mut row = Row::new(t);
        row.push_f32s(&[1.0, 0.1 * i as f32, -0.5, 0.25])
            .push_u8(i as u8);
        w.data(att0, &row).unwrap();
        let mut row = Row::new(t + 1);
        row.push_f32s(&[0.0, 0.0, 0.0, 1.0]).push_u8(7);
        w.data(att1, &row).unwrap();
    }
    let mut row = Row::new(50_000);
    row.push_i32(-4)
        .push_bool(true)
        .push_f64(488.25)
        .push_i64(-(1 << 40))
        .push_chars("ab", 4);
    w.data(st, &row).unwrap();
    w.log(Level::Warning, 45_000, "low battery").unwrap();
    w.log(Level::Emergency, 46_000, "motor failure").unwrap();
    w.param_f32("MC_ROLL_P", 7.0).unwrap();
    w.dropout(12).unwrap();
    w.dropout(70_000).unwrap();
    w.into_inner().unwrap()
}

#[test]
fn header_and_flag_bits_are_px4s() {
    let bytes = sample();
    assert_eq!(&bytes[..8], b"ULog\x01\x12\x35\x01");
    assert_eq!(u64::from_le_bytes(bytes[8..16].try_into().unwrap()), 1_000);
    // 'B' with a 40-byte body directly after the header.
    assert_eq!(&bytes[16..19], &[40, 0, b'B']);
}

#[test]
fn definitions_round_trip() {
    let log = Log::parse(&sample()).unwrap();
    assert_eq!((log.version, log.start_us), (1, 1_000));
    assert_eq!(log.formats.len(), 2);
    assert_eq!(log.formats["vehicle_attitude"][1].array_len, Some(4));
    assert_eq!(log.info["sys_name"], Value::Str("quadsitl".into()));
    assert_eq!(log.info["ver_sw_release"], Value::UInt(0x0102_0300));
    assert_eq!(log.info["time_ref_utc"], Value::Int(-3600));
    assert_eq!(log.params["MC_ROLL_P"], ParamValue::F32(6.5));
    assert_eq!(log.params["SYS_AUTOSTART"], ParamValue::I32(4001));
    assert_eq!(log.changed_params.len(), 1);
    let change = &log.changed_params[0];
    assert_eq!(change.name, "MC_ROLL_P");
    assert_eq!(change.value, ParamValue::F32(7.0));
    // Dated by the last row before it, as pyulog does.
    assert_eq!(change.timestamp_us, 50_000);
}

#[test]
fn data_round_trips_with_arrays_and_instances() {
    let log = Log::parse(&sample()).unwrap();
    let att = log.dataset("vehicle_attitude", 0).unwrap();
    assert_eq!(att.len(), 10);
    assert_eq!(
        att.field_names(),
        [
            "timestamp",
            "q[0]",
            "q[1]",
            "q[2]",
            "q[3]",
            "quat_reset_counter"
        ]
    );
    assert_eq!(att.timestamps_us()[9], 2_000 + 9 * 4_000);
    assert_eq!(att.column("q[1]").unwrap()[3], f64::from(0.1f32 * 3.0));
    assert_eq!(att.column("q[3]").unwrap()[0], 0.25);
    assert_eq!(att.column("quat_reset_counter").unwrap()[9], 9.0);
    let att1 = log.dataset("vehicle_attitude", 1).unwrap();
    assert_eq!(att1.column("quat_reset_counter").unwrap(), [7.0; 10]);
    assert!(log.dataset("vehicle_attitude", 2).is_none());

    let st = log.dataset("vehicle_status", 0).unwrap();
    assert_eq!(st.column("nav_state").unwrap(), [-4.0]);
    assert_eq!(st.column("armed").unwrap(), [1.0]);
    assert_eq!(st.column("alt_amsl_m").unwrap(), [488.25]);
    assert_eq!(st.column("big").unwrap(), [-(2f64.powi(40))]);
    assert_eq!(st.column("tag[0]").unwrap(), [f64::from(b'a')]);
    assert_eq!(st.column("tag[3]").unwrap(), [0.0]);
}

#[test]
fn logged_strings_and_dropouts_round_trip() {
    let log = Log::parse(&sample()).unwrap();
    assert_eq!(log.logged.len(), 2);
    assert_eq!(log.logged[0].level, Some(Level::Warning));
    assert_eq!(log.logged[0].timestamp_us, 45_000);
    assert_eq!(log.logged[0].text, "low battery");
    assert_eq!(log.logged[1].level, Some(Level::Emergency));
    // 70 s does not fit a u16 of ms: two messages.
    assert_eq!(log.dropouts.len(), 3);
    assert_eq!(log.dropout_total_ms(), 70_012);
    assert_eq!(log.unknown_messages, 0);
}

#[test]
fn level_bytes_are_ascii_digits() {
    assert_eq!(Level::Emergency.to_byte(), b'0');
    assert_eq!(Level::Debug.to_byte(), b'7');
    assert_eq!(Level::from_byte(b'4'), Some(Level::Warning));
    assert_eq!(Level::from_byte(3), Some(Level::Error));
    assert_eq!(Level::from_byte(b'8'), None);
}

#[test]
fn writer_refuses_what_readers_could_not_read() {
    let mut w = Writer::new(Vec::new(), 0).unwrap();
    w.format(&attitude()).unwrap();
    assert!(matches!(
        w.subscribe("nope", 0),
        Err(Error::UnknownTopic(_))
    ));
    let id = w.subscribe("vehicle_attitude", 0).unwrap();
    assert!(matches!(
        w.format(&status()),
        Err(Error::LateDefinition(..))
    ));
    assert!(matches!(w.info_u32("x", 1), Err(Error::LateDefinition(..))));
    let short = Row::new(0);
    assert!(matches!(
        w.data(id, &short),
        Err(Error::RowSize {
            got: 8,
            want: 25,
            ..
        })
    ));
    assert!(matches!(
        w.data(flightlog::ulog::MsgId(9), &short),
        Err(Error::UnknownMsgId(9))
    ));
    // Changed parameters are fine after data.
    w.param_i32("SYS_AUTOSTART", 1).unwrap();
}

#[test]
fn nested_formats_read_back_flattened() {
    use flightlog::ulog::{Format, Log, Row, Type, Writer};
    let report = Format::new("esc_report").field(Type::I32, "esc_rpm");
    let status = Format::new("esc_status")
        .field(Type::U8, "esc_count")
        .nested(&report, 2, "esc");
    assert_eq!(
        status.to_ulog_string(),
        "esc_status:uint64_t timestamp;uint8_t esc_count;esc_report[2] esc;"
    );
    let mut w = Writer::new(Vec::new(), 0).unwrap();
    w.format(&report).unwrap();
    w.format(&status).unwrap();
    let id = w.subscribe("esc_status", 0).unwrap();
    let mut row = Row::new(1000);
    row.push_u8(2);
    for rpm in [5000, 5100] {
        row.push_u64(1000).push_i32(rpm);
    }
    w.data(id, &row).unwrap();
    let log = Log::parse(&w.into_inner().unwrap()).unwrap();
    let d = log.dataset("esc_status", 0).unwrap();
    assert_eq!(d.column("esc[0].esc_rpm"), Some(&[5000.0][..]));
    assert_eq!(d.column("esc[1].esc_rpm"), Some(&[5100.0][..]));
}
