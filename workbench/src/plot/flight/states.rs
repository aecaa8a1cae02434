//! `states.png`: the twelve states on a 4×3 grid — position, velocity, attitude and body
//! rates — the estimate with simulation truth over it where the log has truth.

use super::figure::{Figure, Grid, Panel, Role};
use super::quantities::{Who, euler, position, rates_degps, velocity};
use super::series::Series;
use super::topics::Topics;

const ESTIMATE: &str = "vehicle_local_position";
const TRUTH: &str = "vehicle_local_position_groundtruth";

/// A panel of the estimate and, where there is one, the truth.
fn panel(title: &str, y_label: &str, estimate: Option<Series>, truth: Option<Series>) -> Panel {
    Panel::new(title, y_label)
        .line(estimate, "estimate", Role::Estimate)
        .line(truth, "truth", Role::Truth)
}

/// The 12-state panel, or why it cannot be drawn.
pub fn figure(src: &dyn Topics) -> Result<Figure, String> {
    let rows = [
        (
            position(src, ESTIMATE, Who::Estimate),
            position(src, TRUTH, Who::Truth),
            [
                ("north", "north (m)"),
                ("east", "east (m)"),
                ("altitude", "altitude (m)"),
            ],
        ),
        (
            velocity(src, ESTIMATE, Who::Estimate),
            velocity(src, TRUTH, Who::Truth),
            [
                ("north velocity", "v_north (m/s)"),
                ("east velocity", "v_east (m/s)"),
                ("vertical velocity", "v_up (m/s)"),
            ],
        ),
        (
            euler(src, "vehicle_attitude", "q", Who::Estimate),
            euler(src, "vehicle_attitude_groundtruth", "q", Who::Truth),
            [
                ("roll", "roll (deg)"),
                ("pitch", "pitch (deg)"),
                ("yaw", "yaw (deg)"),
            ],
        ),
        (
            rates_degps(
                src,
                "vehicle_angular_velocity",
                ["xyz[0]", "xyz[1]", "xyz[2]"],
                Who::Estimate,
            ),
            [None, None, None],
            [
                ("roll rate", "roll rate (deg/s)"),
                ("pitch rate", "pitch rate (deg/s)"),
                ("yaw rate", "yaw rate (deg/s)"),
            ],
        ),
    ];
    let panels: Vec<Panel> = rows
        .into_iter()
        .flat_map(|(estimate, truth, labels)| {
            estimate
                .into_iter()
                .zip(truth)
                .zip(labels)
                .map(|((e, t), (title, y))| panel(title, y, e, t))
        })
        .collect();
    if panels.iter().all(|p| p.lines.is_empty()) {
        return Err(format!(
            "no {ESTIMATE}, vehicle_attitude or vehicle_angular_velocity samples"
        ));
    }
    Ok(Figure::Grid(Grid {
        title: "Vehicle states: estimate and truth".into(),
        cols: 3,
        panels,
    }))
}
