//! Writes `sample.ulg`, `sample_logger.ulg` (through the logger thread with a queue small
//! enough to drop) and `sample.tlog` into the directory given (default `.`), for checking
//! against pyulog (`ulog_info`, `ulog2csv`) and pymavlink (`mavlogdump.py`).

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

use flightlog::tlog;
use flightlog::ulog::{Format, Level, Logger, Row, Type, Writer};
use mavlink::MavHeader;
use mavlink::dialects::common::{self, MavMessage};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    write_ulog(&dir.join("sample.ulg"))?;
    write_through_logger(&dir.join("sample_logger.ulg"))?;
    write_tlog(&dir.join("sample.tlog"))?;
    Ok(())
}

fn write_ulog(path: &std::path::Path) -> Result<(), flightlog::ulog::Error> {
    let mut w = Writer::new(BufWriter::new(File::create(path)?), 0)?;
    let attitude = Format::new("vehicle_attitude")
        .array(Type::F32, 4, "q")
        .field(Type::U8, "quat_reset_counter");
    let battery = Format::new("battery_status")
        .field(Type::F32, "voltage_v")
        .field(Type::Bool, "connected")
        .field(Type::I32, "warning");
    w.format(&attitude)?;
    w.format(&battery)?;
    w.info_str("sys_name", "quadsitl")?;
    w.info_str("ver_hw", "SITL")?;
    w.info_u32("ver_sw_release", 0x0001_0000)?;
    w.info_i32("time_ref_utc", 0)?;
    w.param_f32("MC_ROLL_P", 6.5)?;
    w.param_i32("SYS_AUTOSTART", 4001)?;
    let att = w.subscribe("vehicle_attitude", 0)?;
    let bat = w.subscribe("battery_status", 0)?;
    for i in 0..100u64 {
        let t_us = 1_000 + i * 4_000;
        let yaw = i as f32 * 0.01;
        let mut row = Row::new(t_us);
        row.push_f32s(&[(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()])
            .push_u8(0);
        w.data(att, &row)?;
        if i % 10 == 0 {
            let mut row = Row::new(t_us);
            row.push_f32(16.8 - i as f32 * 0.01)
                .push_bool(true)
                .push_i32(0);
            w.data(bat, &row)?;
        }
        if i == 50 {
            w.log(Level::Warning, t_us, "sample warning")?;
            w.dropout(25)?;
            w.param_f32("MC_ROLL_P", 7.0)?;
        }
    }
    w.log(Level::Info, 400_000, "sample done")?;
    w.flush()
}

/// 20,000 rows in bursts of 1,000 into a 64-record queue, with pauses the thread drains in:
/// each burst overflows the queue once, and each overflow shows as a dropout.
fn write_through_logger(path: &std::path::Path) -> Result<(), flightlog::ulog::Error> {
    let mut w = Writer::new(BufWriter::new(File::create(path)?), 0)?;
    w.format(&Format::new("vehicle_angular_velocity").array(Type::F32, 3, "xyz"))?;
    let id = w.subscribe("vehicle_angular_velocity", 0)?;
    let mut logger = Logger::spawn(w, 64)?;
    for i in 0..20_000u64 {
        if i % 1_000 == 0 {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let mut row = Row::new(i * 1_000);
        row.push_f32s(&[i as f32, 0.0, 0.0]);
        logger.data(id, &row)?;
    }
    let stats = logger.close()?;
    println!(
        "sample_logger.ulg: {} rows written, {} dropped, {} dropouts",
        stats.written, stats.dropped, stats.dropouts
    );
    Ok(())
}

fn write_tlog(path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = tlog::Writer::new(BufWriter::new(File::create(path)?));
    let t0_us = 1_766_000_000_000_000u64;
    for i in 0..3u8 {
        let header = MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: i,
        };
        let message = MavMessage::ATTITUDE(common::ATTITUDE_DATA {
            time_boot_ms: u32::from(i) * 100,
            roll: 0.1,
            pitch: -0.2,
            yaw: f32::from(i),
            ..Default::default()
        });
        let mut frame = Vec::new();
        mavlink::write_v2_msg(&mut frame, header, &message)?;
        w.write(t0_us + u64::from(i) * 100_000, &frame)?;
    }
    w.flush()?;
    Ok(())
}
