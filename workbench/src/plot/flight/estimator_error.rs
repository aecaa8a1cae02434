//! `estimator_error.png`: estimate − truth for position and velocity, north/east/down,
//! inside the estimator's own ±2σ (PX4's 1σ accuracies: `eph` for horizontal position,
//! `epv` vertical, `evh`/`evv` for velocity). Truth is interpolated onto the estimate's
//! times. Skipped when the log has no truth.

use super::align::interpolate;
use super::figure::{Band, Figure, Grid, Panel, Role};
use super::series::Series;
use super::topics::Topics;

const ESTIMATE: &str = "vehicle_local_position";
const TRUTH: &str = "vehicle_local_position_groundtruth";

/// One axis: the field in both topics, the accuracy field, the derived name's stem and
/// unit, and the panel's title and y label.
struct Axis {
    field: &'static str,
    sigma: &'static str,
    stem: &'static str,
    unit: &'static str,
    title: &'static str,
    y_label: &'static str,
}

// A table reads best one row a line.
#[rustfmt::skip]
const AXES: [Axis; 6] = [
    Axis { field: "x", sigma: "eph", stem: "north", unit: "m", title: "north position error", y_label: "error (m)" },
    Axis { field: "y", sigma: "eph", stem: "east", unit: "m", title: "east position error", y_label: "error (m)" },
    Axis { field: "z", sigma: "epv", stem: "down", unit: "m", title: "down position error", y_label: "error (m)" },
    Axis { field: "vx", sigma: "evh", stem: "v_north", unit: "mps", title: "north velocity error", y_label: "error (m/s)" },
    Axis { field: "vy", sigma: "evh", stem: "v_east", unit: "mps", title: "east velocity error", y_label: "error (m/s)" },
    Axis { field: "vz", sigma: "evv", stem: "v_down", unit: "mps", title: "down velocity error", y_label: "error (m/s)" },
];

/// `<stem>_error_<unit>`: estimate − truth at the estimate's times, or None without both.
fn error(src: &dyn Topics, axis: &Axis) -> Option<Series> {
    let estimate = src.column(ESTIMATE, axis.field)?;
    let truth = src.column(TRUTH, axis.field)?;
    let truth_then = interpolate(&truth.t_s, &truth.values, &estimate.t_s);
    let values = estimate
        .values
        .iter()
        .zip(truth_then)
        .map(|(e, t)| e - t)
        .collect();
    let name = format!("{}_error_{}", axis.stem, axis.unit);
    Some(Series::derived(name, estimate.t_s, values))
}

/// `<stem>_2sigma_<unit>`: twice the estimator's 1σ accuracy, the band's half-width.
fn two_sigma(src: &dyn Topics, axis: &Axis) -> Option<Band> {
    let sigma = Series::raw(src, ESTIMATE, axis.sigma)?;
    let half_width = sigma.map(format!("{}_2sigma_{}", axis.stem, axis.unit), |s| 2.0 * s);
    (!half_width.is_empty()).then(|| Band {
        half_width,
        legend: format!("±2σ ({})", axis.sigma),
    })
}

/// The estimator's errors against truth, or why they cannot be drawn.
pub fn figure(src: &dyn Topics) -> Result<Figure, String> {
    if src.column(TRUTH, "x").is_none() && src.column(TRUTH, "vx").is_none() {
        return Err(format!("no {TRUTH}: nothing to compare the estimate with"));
    }
    let panels: Vec<Panel> = AXES
        .iter()
        .map(|axis| {
            let mut panel = Panel::new(axis.title, axis.y_label).line(
                error(src, axis),
                "estimate − truth",
                Role::Estimate,
            );
            panel.band = two_sigma(src, axis);
            panel
        })
        .collect();
    if panels.iter().all(|p| p.lines.is_empty()) {
        return Err(format!(
            "no {ESTIMATE} sample inside the time span of {TRUTH}"
        ));
    }
    Ok(Figure::Grid(Grid {
        title: "Estimator error against truth, with the estimator's ±2σ".into(),
        cols: 3,
        panels,
    }))
}
