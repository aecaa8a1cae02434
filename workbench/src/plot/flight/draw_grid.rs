//! Draws a [`Grid`] of time-series panels to a PNG: a shared time axis, each panel's y-axis
//! fitted to its lines and band, legends where there is more than nothing.

use std::ops::Range;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::figure::{Grid, Panel, Role};
use super::style;
use crate::plot::font;

/// Draws `grid` into the PNG at `path`; the error is plotters' message.
pub fn draw(grid: &Grid, path: &Path) -> Result<(), String> {
    font::register();
    let root = BitMapBackend::new(path, style::SIZE_PX).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = root
        .margin(12, 6, 6, 6)
        .titled(&grid.title, style::title())
        .map_err(|e| e.to_string())?;
    let cols = grid.cols.max(1);
    let rows = grid.panels.len().div_ceil(cols).max(1);
    let times = grid
        .panels
        .iter()
        .flat_map(|p| p.lines.iter().flat_map(|l| l.series.t_s.iter().copied()));
    let t_range = style::range(times);
    for (panel, area) in grid.panels.iter().zip(body.split_evenly((rows, cols))) {
        draw_panel(panel, &area, t_range.clone()).map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Pixels taken by a panel's caption, its time axis, and its margin on each side.
const CAPTION_PX: u32 = 30;
const X_LABELS_PX: u32 = 45;
const MARGIN_PX: u32 = 10;

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    t_range: Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let band = panel.band.as_ref();
    // The estimator's σ is huge until it converges: the band's 90th percentile sets the
    // axis, not its start, and the band is cut at the axis.
    let band_extent = band.and_then(|b| style::percentile(&b.half_width.values, 0.9));
    let band_values = band_extent.into_iter().flat_map(|h| [h, -h]);
    let line_values = panel
        .lines
        .iter()
        .flat_map(|l| l.series.values.iter().copied());
    // The legend sits in headroom above the data: its entries' height over the plot's.
    let entries = panel.lines.len() + usize::from(band.is_some());
    let legend_px = if entries > 0 { 20 * entries + 16 } else { 0 };
    let plot_px = area
        .dim_in_pixel()
        .1
        .saturating_sub(CAPTION_PX + X_LABELS_PX + 2 * MARGIN_PX);
    let headroom = legend_px as f64 / plot_px.max(1) as f64;
    let y_range = style::with_headroom(style::range(band_values.chain(line_values)), headroom);
    let (x_ticks, y_ticks) = (8, 6);
    let x_format = style::tick_formatter(t_range.clone(), x_ticks);
    let y_format = style::tick_formatter(y_range.clone(), y_ticks);

    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, style::caption())
        .margin(MARGIN_PX)
        .x_label_area_size(X_LABELS_PX)
        .y_label_area_size(95)
        .build_cartesian_2d(t_range, y_range.clone())?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(&panel.y_label)
        .label_style(style::label())
        .axis_desc_style(style::axis())
        .x_labels(x_ticks)
        .y_labels(y_ticks)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .max_light_lines(4)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;

    if let Some(b) = band {
        let s = &b.half_width;
        let (lo, hi) = (y_range.start, y_range.end);
        let upper = s.t_s.iter().zip(&s.values).map(|(&t, &h)| (t, h.min(hi)));
        let lower = s
            .t_s
            .iter()
            .zip(&s.values)
            .rev()
            .map(|(&t, &h)| (t, (-h).max(lo)));
        chart
            .draw_series(std::iter::once(Polygon::new(
                upper.chain(lower).collect::<Vec<_>>(),
                style::band(),
            )))?
            .label(&b.legend)
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], style::band()));
    }
    for line in &panel.lines {
        let stroke = style::stroke(line.role);
        let points = line
            .series
            .t_s
            .iter()
            .copied()
            .zip(line.series.values.iter().copied());
        if line.role == Role::Setpoint {
            // Dashed, so a response that tracks it exactly still shows both.
            chart
                .draw_series(DashedLineSeries::new(points, 12, 6, stroke))?
                .label(&line.legend)
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (8, 0)], stroke)
                        + PathElement::new(vec![(12, 0), (20, 0)], stroke)
                });
        } else {
            chart
                .draw_series(LineSeries::new(points, stroke))?
                .label(&line.legend)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke));
        }
    }

    if panel.lines.is_empty() && band.is_none() {
        let (w, h) = area.dim_in_pixel();
        let text = style::axis().pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ));
        area.draw_text("not in this log", &text, (w as i32 / 2, h as i32 / 2))?;
    } else {
        style::legend(&mut chart, style::label())?;
    }
    Ok(())
}
