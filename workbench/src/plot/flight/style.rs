//! The look shared by every flight plot: image size, fonts, colours by role, axis ranges
//! with margins.

use plotters::chart::{ChartContext, SeriesLabelPosition};
use plotters::coord::CoordTranslate;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::DrawingBackend;
use plotters::style::{Color, RGBColor, ShapeStyle, TextStyle, WHITE};

use super::figure::Role;
use crate::plot::font::FAMILY;

/// Pixels of every PNG: readable on a laptop screen and in a report.
pub const SIZE_PX: (u32, u32) = (1600, 1200);

/// The figure's title.
pub fn title() -> TextStyle<'static> {
    (FAMILY, 30).into()
}

/// A panel's caption.
pub fn caption() -> TextStyle<'static> {
    (FAMILY, 20).into()
}

/// Tick labels and legends.
pub fn label() -> TextStyle<'static> {
    (FAMILY, 15).into()
}

/// Axis descriptions.
pub fn axis() -> TextStyle<'static> {
    (FAMILY, 17).into()
}

/// Matplotlib's tab10, which stays distinguishable for the eight rotors.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of a role's lines.
pub fn colour(role: Role) -> RGBColor {
    match role {
        Role::Estimate => PALETTE[0],
        Role::Truth => RGBColor(20, 20, 20),
        Role::Setpoint => PALETTE[3],
        Role::Channel(i) => PALETTE[i % PALETTE.len()],
    }
}

/// The stroke of a role's lines: truth thinner, so the estimate under it still shows.
pub fn stroke(role: Role) -> ShapeStyle {
    let width = if role == Role::Truth { 1 } else { 2 };
    colour(role).stroke_width(width)
}

/// The colour of the 2σ band.
pub fn band() -> ShapeStyle {
    PALETTE[0].mix(0.18).filled()
}

/// Draws the chart's legend, top right on a translucent box.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    font: TextStyle<'static>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(font)
        .draw()
}

/// `lo..hi` covering `values` with 5 % margins each side; a flat series gets a span
/// around its value so its line is not on the frame, and no data gets `0..1`.
pub fn range(values: impl IntoIterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return 0.0..1.0;
    }
    let span = hi - lo;
    let pad = if span > 1e-9 * hi.abs().max(1.0) {
        0.05 * span
    } else {
        (0.1 * hi.abs()).max(1.0)
    };
    lo - pad..hi + pad
}

/// The `q` quantile (0..1) of the finite `values`, nearest rank; None when there are none.
pub fn percentile(values: &[f64], q: f64) -> Option<f64> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let last = sorted.len().checked_sub(1)?;
    Some(sorted[((q.clamp(0.0, 1.0) * last as f64).round() as usize).min(last)])
}

/// `range` raised at the top so that the top `fraction` of the panel is free of data, for
/// the legend to sit in without hiding a line.
pub fn with_headroom(r: std::ops::Range<f64>, fraction: f64) -> std::ops::Range<f64> {
    let fraction = fraction.clamp(0.0, 0.6);
    r.start..r.start + (r.end - r.start) / (1.0 - fraction)
}

/// Tick labels for an axis spanning `r` with about `ticks` ticks: as many decimals as the
/// tick step needs, and never `-0`.
pub fn tick_formatter(r: std::ops::Range<f64>, ticks: usize) -> impl Fn(&f64) -> String {
    let step = (r.end - r.start) / ticks.max(1) as f64;
    let decimals = (-step.log10().floor()).clamp(0.0, 9.0) as usize;
    move |v: &f64| {
        let text = format!("{v:.decimals$}");
        match text.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => text,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_carry_the_decimals_their_step_needs() {
        let f = tick_formatter(0.49..0.51, 6);
        assert_eq!(f(&0.495), "0.495");
        assert_eq!(tick_formatter(6000.0..6300.0, 6)(&6100.0), "6100");
        assert_eq!(tick_formatter(-0.2..0.2, 6)(&-1e-17), "0.00");
        assert_eq!(tick_formatter(0.0..20.0, 8)(&5.0), "5");
    }

    #[test]
    fn a_percentile_ignores_the_tail() {
        let mut values: Vec<f64> = (0..100).map(f64::from).collect();
        values[0] = 1e6;
        assert_eq!(percentile(&values, 0.9), Some(90.0));
        assert_eq!(percentile(&[f64::NAN], 0.9), None);
    }

    #[test]
    fn headroom_keeps_the_bottom_and_frees_the_top() {
        let r = with_headroom(0.0..10.0, 0.5);
        assert_eq!(r, 0.0..20.0);
    }

    #[test]
    fn ranges_have_margins_and_never_collapse() {
        assert_eq!(range([0.0, 10.0]), -0.5..10.5);
        assert_eq!(range([5.0, 5.0, f64::NAN]), 4.0..6.0);
        assert_eq!(range([]), 0.0..1.0);
    }
}
