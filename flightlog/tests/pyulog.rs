//! What pyulog makes of a file this crate wrote: its info keys, topics with their counts,
//! logged strings, dropouts and CSV values. Runs when pyulog is found (`PYULOG_BIN_DIR`, or
//! the workspace's `.venv/bin`), and says so when it is not.

use std::path::PathBuf;
use std::process::Command;

use flightlog::ulog::{Format, Level, Row, Type, Writer};

fn bin_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("PYULOG_BIN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin"));
    dir.join("ulog_info").exists().then_some(dir)
}

fn run(dir: &std::path::Path, tool: &str, args: &[&std::ffi::OsStr]) -> String {
    let out = Command::new(dir.join(tool)).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{tool}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn pyulog_reads_what_we_write() {
    let Some(bin) = bin_dir() else {
        eprintln!("pyulog not found; set PYULOG_BIN_DIR to run this check");
        return;
    };
    let dir = std::env::temp_dir().join(format!("flightlog-pyulog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.ulg");

    let mut w = Writer::new(Vec::new(), 0).unwrap();
    w.format(&Format::new("vehicle_local_position").array(Type::F32, 3, "pos_ned_m"))
        .unwrap();
    w.info_str("sys_name", "quadsitl").unwrap();
    w.param_f32("MPC_XY_VEL_MAX", 12.0).unwrap();
    let id = w.subscribe("vehicle_local_position", 0).unwrap();
    for i in 0..7u64 {
        let mut row = Row::new(i * 100_000);
        row.push_f32s(&[i as f32 * 0.5, -1.25, -(i as f32)]);
        w.data(id, &row).unwrap();
    }
    w.log(Level::Error, 300_000, "estimator reset").unwrap();
    w.dropout(40).unwrap();
    std::fs::write(&path, w.into_inner().unwrap()).unwrap();

    let info = run(&bin, "ulog_info", &[path.as_os_str()]);
    assert!(info.contains("sys_name: quadsitl"), "{info}");
    assert!(info.contains("Dropouts: count: 1"), "{info}");
    let topic = info
        .lines()
        .find(|l| l.contains("vehicle_local_position (0, 20)"))
        .unwrap_or_else(|| panic!("{info}"));
    assert_eq!(topic.split_whitespace().nth(3), Some("7"), "{topic}");

    let messages = run(&bin, "ulog_messages", &[path.as_os_str()]);
    assert!(messages.contains("ERROR: estimator reset"), "{messages}");
    let params = run(&bin, "ulog_params", &[path.as_os_str()]);
    assert!(params.contains("MPC_XY_VEL_MAX,12.0"), "{params}");

    let csv_dir = dir.join("csv");
    run(
        &bin,
        "ulog2csv",
        &[path.as_os_str(), "-o".as_ref(), csv_dir.as_os_str()],
    );
    let csv = std::fs::read_to_string(csv_dir.join("t_vehicle_local_position_0.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "timestamp,pos_ned_m[0],pos_ned_m[1],pos_ned_m[2]");
    assert_eq!(lines[7], "600000,3.0,-1.25,-6.0");
    std::fs::remove_dir_all(&dir).unwrap();
}
