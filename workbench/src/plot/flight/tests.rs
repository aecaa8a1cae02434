//! `plot_all` over a synthetic flight: every plot written and legible in size, the CSVs
//! holding the values the signals imply, missing topics skipping the right plots.

mod synthetic;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{Outcome, Written, plot_all, plot_names};
use synthetic::{EPH_M, NORTH_ERROR_M, Synthetic};

/// A fresh directory for one test's plots, removed when the test ends unless
/// `WORKBENCH_KEEP_PLOTS` is set (to look at them).
struct OutDir(PathBuf);

impl OutDir {
    fn new(test: &str) -> Self {
        let name = format!("workbench-flight-{}-{test}", std::process::id());
        let dir = std::env::temp_dir().join(name);
        let _ = std::fs::remove_dir_all(&dir);
        Self(dir)
    }
}

impl std::ops::Deref for OutDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if std::env::var_os("WORKBENCH_KEEP_PLOTS").is_none() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A CSV's series: name → (t_s, value) rows, in file order.
fn read_csv(path: &Path) -> BTreeMap<String, Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("series,t_s,value"));
    let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for line in lines {
        let mut cells = line.split(',');
        let (name, t, v) = (
            cells.next().unwrap(),
            cells.next().unwrap(),
            cells.next().unwrap(),
        );
        series
            .entry(name.to_string())
            .or_default()
            .push((t.parse().unwrap(), v.parse().unwrap()));
    }
    series
}

fn drawn<'a>(written: &'a [Written], plot: &str) -> (&'a Path, &'a Path) {
    match &written.iter().find(|w| w.plot == plot).unwrap().outcome {
        Outcome::Drawn { png, csv } => (png, csv),
        Outcome::Skipped { reason } => panic!("{plot} skipped: {reason}"),
    }
}

fn skipped<'a>(written: &'a [Written], plot: &str) -> &'a str {
    match &written.iter().find(|w| w.plot == plot).unwrap().outcome {
        Outcome::Skipped { reason } => reason,
        Outcome::Drawn { .. } => panic!("{plot} was drawn"),
    }
}

#[test]
fn a_full_log_draws_every_plot() {
    let dir = OutDir::new("full");
    let written = plot_all(&Synthetic::full(), &dir).unwrap();
    assert_eq!(written.len(), 8);
    for plot in plot_names() {
        let (png, csv) = drawn(&written, plot);
        let bytes = std::fs::read(png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{plot}");
        // A blank 1600×1200 PNG compresses to a few kB; axes, text and lines take more.
        assert!(bytes.len() > 20_000, "{plot}: {} bytes", bytes.len());
        assert_eq!(
            png.file_name().unwrap().to_str().unwrap(),
            format!("{plot}.png")
        );
        assert!(!read_csv(csv).is_empty(), "{plot}");
    }
}

#[test]
fn the_states_csv_holds_altitude_up_and_yaw_in_degrees() {
    let dir = OutDir::new("states");
    let written = plot_all(&Synthetic::full(), &dir).unwrap();
    let csv = read_csv(drawn(&written, "states").1);
    // Climbing at 1 m/s: altitude = −z = t.
    for &(t, up) in &csv["altitude_m"] {
        assert!((up - t).abs() < 1e-12, "altitude {up} at {t}");
    }
    assert!(csv["v_up_truth_mps"].iter().all(|&(_, v)| v == 1.0));
    // Raw columns are the logged samples, unchanged.
    let x = &csv["vehicle_local_position.x"];
    assert_eq!(x.len(), 1000);
    assert_eq!(x[10], (0.2, 2.0 * 0.2 + NORTH_ERROR_M));
    // The yaw ramp ends at 90° and holds; halfway it is 45°.
    let yaw = &csv["yaw_deg"];
    assert!((yaw.last().unwrap().1 - 90.0).abs() < 1e-9);
    let half = yaw.iter().find(|(t, _)| (t - 5.0).abs() < 1e-9).unwrap();
    assert!((half.1 - 45.0).abs() < 1e-9, "{half:?}");
    assert!(csv["roll_truth_deg"].iter().all(|&(_, r)| r.abs() < 1e-9));
    // π/20 rad/s is 9 deg/s.
    assert!((csv["yaw_rate_degps"][0].1 - 9.0).abs() < 1e-12);
}

#[test]
fn the_estimator_error_is_estimate_minus_interpolated_truth() {
    let dir = OutDir::new("error");
    let written = plot_all(&Synthetic::full(), &dir).unwrap();
    let csv = read_csv(drawn(&written, "estimator_error").1);
    // Truth starts at 0.013 s: the estimate's first sample has no truth and is not drawn.
    let north = &csv["north_error_m"];
    assert_eq!(north[0].0, 0.02);
    assert!(
        north.iter().all(|&(_, e)| (e - NORTH_ERROR_M).abs() < 1e-9),
        "{north:?}"
    );
    assert!(csv["down_error_m"].iter().all(|&(_, e)| e.abs() < 1e-9));
    let two_sigma = &csv["north_2sigma_m"];
    assert!(
        two_sigma
            .iter()
            .all(|&(t, h)| h == if t < 1.0 { 100.0 } else { 2.0 * EPH_M })
    );
    assert!(csv["v_down_2sigma_mps"].iter().all(|&(_, h)| h == 0.4));
}

#[test]
fn a_nan_laden_setpoint_draws_only_its_finite_samples() {
    let dir = OutDir::new("nan");
    let written = plot_all(&Synthetic::full(), &dir).unwrap();
    let (_, velocity_csv) = drawn(&written, "loop_velocity");
    let text = std::fs::read_to_string(velocity_csv).unwrap();
    assert!(!text.to_lowercase().contains("nan"));
    let csv = read_csv(velocity_csv);
    assert!(!csv.contains_key("trajectory_setpoint.velocity[0]"));
    // velocity[2] is NaN before 5 s: 750 of the 1000 samples are drawn.
    let up = &csv["v_up_sp_mps"];
    assert_eq!(up.len(), 750);
    assert!(up.iter().all(|&(t, v)| t >= 5.0 - 1e-9 && v == 1.0));
    let position = read_csv(drawn(&written, "loop_position").1);
    assert_eq!(position["trajectory_setpoint.position[0]"].len(), 1000);
    assert!(!position.contains_key("altitude_sp_m"));
    // Motors 5 to 12 are NaN and ESCs past esc_count are not rotors.
    let motors = read_csv(drawn(&written, "motors").1);
    let names: Vec<&str> = motors.keys().map(String::as_str).collect();
    assert_eq!(names.len(), 8, "{names:?}");
    assert!(motors.contains_key("actuator_motors.control[3]"));
    assert!(motors.contains_key("esc_status.esc[3].esc_rpm"));
    assert!(!motors.contains_key("esc_status.esc[4].esc_rpm"));
}

#[test]
fn waypoints_and_home_are_in_the_local_frame() {
    let dir = OutDir::new("path");
    let written = plot_all(&Synthetic::full(), &dir).unwrap();
    let csv = read_csv(drawn(&written, "trajectory_3d").1);
    let north: Vec<f64> = csv["waypoint_north_m"].iter().map(|r| r.1).collect();
    let up: Vec<f64> = csv["waypoint_up_m"].iter().map(|r| r.1).collect();
    // 0.001° of latitude is about 111.2 m at 47.4° N.
    assert!(
        north[0].abs() < 1e-9 && (north[2] - 2.0 * 111.2).abs() < 1.0,
        "{north:?}"
    );
    assert_eq!(up, vec![10.0, 20.0, 30.0]);
    assert!(csv["waypoint_east_m"].iter().all(|r| r.1.abs() < 1e-9));
    assert_eq!(csv["home_up_m"], vec![(0.5, 0.0)]);
}

#[test]
fn a_log_without_truth_or_setpoints_skips_those_plots_with_reasons() {
    let mut src = Synthetic::full();
    for topic in [
        "vehicle_local_position_groundtruth",
        "vehicle_attitude_groundtruth",
        "vehicle_rates_setpoint",
        "vehicle_attitude_setpoint",
        "trajectory_setpoint",
        "actuator_motors",
        "esc_status",
        "navigator_mission_item",
    ] {
        src.drop_topic(topic);
    }
    let dir = OutDir::new("partial");
    let written = plot_all(&src, &dir).unwrap();
    assert!(skipped(&written, "estimator_error").contains("groundtruth"));
    assert!(skipped(&written, "loop_rate").contains("vehicle_rates_setpoint"));
    assert!(skipped(&written, "loop_attitude").contains("vehicle_attitude_setpoint"));
    assert!(skipped(&written, "loop_velocity").contains("trajectory_setpoint.velocity"));
    assert!(skipped(&written, "loop_position").contains("trajectory_setpoint.position"));
    assert!(skipped(&written, "motors").contains("actuator_motors"));
    assert!(!dir.join("motors.png").exists() && !dir.join("motors.csv").exists());
    let line = written
        .iter()
        .find(|w| w.plot == "motors")
        .unwrap()
        .to_string();
    assert!(
        line.starts_with("motors: skipped (no finite actuator_motors"),
        "{line}"
    );
    let line = written
        .iter()
        .find(|w| w.plot == "states")
        .unwrap()
        .to_string();
    assert!(
        line.starts_with("states: ") && line.ends_with("states.csv"),
        "{line}"
    );
    // What remains is drawn without truth: the estimate alone.
    let states = read_csv(drawn(&written, "states").1);
    assert!(states.contains_key("altitude_m") && !states.contains_key("altitude_truth_m"));
    let path = read_csv(drawn(&written, "trajectory_3d").1);
    assert!(path.contains_key("home_up_m") && !path.contains_key("waypoint_up_m"));
}

#[test]
fn an_empty_log_skips_everything_and_writes_nothing() {
    let dir = OutDir::new("empty");
    let written = plot_all(&Synthetic::default(), &dir).unwrap();
    assert_eq!(written.len(), 8);
    for w in &written {
        assert!(matches!(w.outcome, Outcome::Skipped { .. }), "{w:?}");
    }
    assert_eq!(std::fs::read_dir(&*dir).unwrap().count(), 0);
}

#[test]
fn a_panel_missing_its_topic_draws_the_rest() {
    let mut src = Synthetic::full();
    src.drop_topic("vehicle_attitude");
    src.drop_topic("vehicle_attitude_groundtruth");
    let dir = OutDir::new("no-attitude");
    let written = plot_all(&src, &dir).unwrap();
    let states = read_csv(drawn(&written, "states").1);
    assert!(states.contains_key("yaw_rate_degps") && !states.contains_key("yaw_deg"));
    // The attitude loop has its setpoint still, and draws it alone.
    let attitude = read_csv(drawn(&written, "loop_attitude").1);
    assert!(attitude.contains_key("yaw_sp_deg") && !attitude.contains_key("yaw_deg"));
}

#[test]
fn single_samples_draw_without_panicking() {
    let mut src = Synthetic::default();
    let once = [3.0];
    for field in ["x", "y", "z", "vx", "eph", "ref_lat", "ref_lon", "ref_alt"] {
        src.set("vehicle_local_position", field, &once, |_| 47.0);
    }
    for field in ["latitude", "longitude", "altitude"] {
        src.set("navigator_mission_item", field, &once, |_| 47.0);
    }
    src.set("vehicle_local_position_groundtruth", "x", &once, |_| 47.0);
    let dir = OutDir::new("single");
    let written = plot_all(&src, &dir).unwrap();
    drawn(&written, "states");
    let path = read_csv(drawn(&written, "trajectory_3d").1);
    assert_eq!(path["waypoint_up_m"], vec![(3.0, 0.0)]);
    // One truth sample cannot be interpolated: no error to draw.
    assert!(skipped(&written, "estimator_error").contains("time span"));
}
