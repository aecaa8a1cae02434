//! A histogram of one metric over a campaign's trials, failed trials stacked in red on the
//! passed ones, so a reader sees at once where in the distribution the failures sit.

use std::path::Path;

use plotters::prelude::*;

use super::font;

/// Stacked bar colours: passed, failed.
const PASSED: RGBColor = RGBColor(70, 110, 180);
const FAILED: RGBColor = RGBColor(200, 50, 40);

/// The axis label of a metric named with a unit suffix: `peak_tilt_deg` → "peak tilt (°)".
/// A name without a known suffix is its own label.
pub fn axis_label(metric: &str) -> String {
    const UNITS: [(&str, &str); 8] = [
        ("_mps2", "m/s²"),
        ("_radps", "rad/s"),
        ("_mps", "m/s"),
        ("_deg", "°"),
        ("_rad", "rad"),
        ("_pct", "%"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    for (suffix, unit) in UNITS {
        if let Some(stem) = metric.strip_suffix(suffix).filter(|s| !s.is_empty()) {
            return format!("{} ({unit})", stem.replace('_', " "));
        }
    }
    metric.replace('_', " ")
}

/// Draws `metric`'s histogram to the PNG at `path`: `passed` and `failed` are the values of
/// the trials that passed and failed (finite; together not empty).
pub fn draw(path: &Path, metric: &str, passed: &[f64], failed: &[f64]) -> Result<(), String> {
    font::register();
    let bins = Bins::spanning(passed.iter().chain(failed));
    let (passed_counts, failed_counts) = (bins.count(passed), bins.count(failed));
    let tallest = passed_counts
        .iter()
        .zip(&failed_counts)
        .map(|(p, f)| p + f)
        .max()
        .unwrap_or(0);
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let total = passed.len() + failed.len();
    let caption = format!("{metric}: {total} trials, {} failed", failed.len());
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, (font::FAMILY, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(bins.lo..bins.hi, 0u32..tallest + 1 + tallest / 10)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(axis_label(metric))
        .y_desc("trials")
        .label_style((font::FAMILY, 14))
        .axis_desc_style((font::FAMILY, 16))
        .draw()
        .map_err(|e| e.to_string())?;
    let bars = passed_counts
        .iter()
        .zip(&failed_counts)
        .enumerate()
        .flat_map(|(i, (&p, &f))| {
            let (x0, x1) = bins.edges(i);
            // A sliver of white between neighbours, so equal bars read as bars.
            let gap = (x1 - x0) * 0.03;
            let (x0, x1) = (x0 + gap, x1 - gap);
            [
                Rectangle::new([(x0, 0), (x1, p)], PASSED.filled()),
                Rectangle::new([(x0, p), (x1, p + f)], FAILED.filled()),
            ]
        });
    chart.draw_series(bars).map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Equal-width bins over the values' range.
struct Bins {
    lo: f64,
    hi: f64,
    count: usize,
}

impl Bins {
    fn spanning<'a>(values: impl Iterator<Item = &'a f64> + Clone) -> Bins {
        let n = values.clone().count();
        let lo = values.clone().copied().fold(f64::INFINITY, f64::min);
        let hi = values.copied().fold(f64::NEG_INFINITY, f64::max);
        // √N bins (Excel's rule), kept readable at both ends of campaign sizes.
        let count = ((n as f64).sqrt().ceil() as usize).clamp(5, 40);
        if lo >= hi || !lo.is_finite() {
            // All one value (or none): a unit-wide range around it, so the bar is visible.
            let mid = if lo.is_finite() { lo } else { 0.0 };
            return Bins {
                lo: mid - 0.5,
                hi: mid + 0.5,
                count,
            };
        }
        Bins { lo, hi, count }
    }

    fn width(&self) -> f64 {
        (self.hi - self.lo) / self.count as f64
    }

    fn edges(&self, i: usize) -> (f64, f64) {
        let w = self.width();
        (self.lo + w * i as f64, self.lo + w * (i + 1) as f64)
    }

    fn count(&self, values: &[f64]) -> Vec<u32> {
        let mut counts = vec![0u32; self.count];
        for v in values {
            // The maximum falls on the last bin's right edge; it belongs in that bin.
            let i = (((v - self.lo) / self.width()).floor().max(0.0) as usize).min(self.count - 1);
            counts[i] += 1;
        }
        counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_carry_the_unit_of_the_suffix() {
        assert_eq!(axis_label("peak_tilt_deg"), "peak tilt (°)");
        assert_eq!(axis_label("tracking_rms_m"), "tracking rms (m)");
        assert_eq!(axis_label("settling_time_s"), "settling time (s)");
        assert_eq!(axis_label("touchdown_speed_mps"), "touchdown speed (m/s)");
        assert_eq!(axis_label("peak_accel_mps2"), "peak accel (m/s²)");
        assert_eq!(axis_label("motor_saturations"), "motor saturations");
    }

    #[test]
    fn every_value_lands_in_a_bin() {
        let values: Vec<f64> = (0..100).map(f64::from).collect();
        let bins = Bins::spanning(values.iter());
        assert_eq!(bins.count, 10);
        let counts = bins.count(&values);
        assert_eq!(counts.iter().sum::<u32>(), 100);
        assert_eq!(counts, vec![10; 10]);
        assert_eq!(
            Bins::spanning([2.0].iter()).count(&[2.0]),
            vec![0, 0, 1, 0, 0]
        );
    }

    #[test]
    fn writes_a_non_empty_png() {
        let dir = std::env::temp_dir().join(format!("workbench-hist-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("hist_peak_tilt_deg.png");
        let passed: Vec<f64> = (0..200).map(|k| 5.0 + f64::from(k % 37) * 0.3).collect();
        let failed = [14.0, 15.5, 16.0];
        draw(&path, "peak_tilt_deg", &passed, &failed).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(bytes.len() > 5_000, "{} bytes", bytes.len());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
