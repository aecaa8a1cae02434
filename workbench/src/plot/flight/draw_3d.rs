//! Draws a [`Path3d`] to a PNG with plotters' 3-D chart. Plotters' vertical axis is its y
//! and its (x, y, z) are right-handed, so a point (north, east, up) is drawn at
//! (x, y, z) = (north, up, east) — (east, up, north) would show the flight mirrored. North
//! and east share one scale so the path's shape is not stretched.

use std::path::Path;

use plotters::prelude::*;

use super::figure::{Path3d, Role};
use super::series::Series;
use super::style;
use crate::plot::font;

/// (north, east, up) points of a series triple, cut to the shortest.
fn points(s: &[Series; 3]) -> impl Iterator<Item = (f64, f64, f64)> + Clone + '_ {
    let [n, e, u] = s;
    n.values
        .iter()
        .zip(&e.values)
        .zip(&u.values)
        .map(|((&n, &e), &u)| (n, e, u))
}

/// Draws `fig` into the PNG at `path`; the error is plotters' message.
pub fn draw(fig: &Path3d, path: &Path) -> Result<(), String> {
    font::register();
    draw_inner(fig, path).map_err(|e| e.to_string())
}

fn draw_inner(
    fig: &Path3d,
    path: &Path,
) -> Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>> {
    let root = BitMapBackend::new(path, style::SIZE_PX).into_drawing_area();
    root.fill(&WHITE)?;
    let all = || {
        fig.tracks
            .iter()
            .map(|t| &t.ned_up)
            .chain(fig.marks.iter().map(|m| &m.ned_up))
            .flat_map(points)
    };
    let north = style::range(all().map(|p| p.0));
    let east = style::range(all().map(|p| p.1));
    let up = style::range(all().map(|p| p.2).chain([0.0]));
    // One horizontal scale: widen the narrower of north and east about its centre.
    let half = 0.5 * (north.end - north.start).max(east.end - east.start);
    let centred = |r: std::ops::Range<f64>| {
        let c = 0.5 * (r.start + r.end);
        c - half..c + half
    };
    let (north, east) = (centred(north), centred(east));

    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, style::title())
        .margin(30)
        .build_cartesian_3d(north, up.clone(), east)?;
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.65;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style(style::label())
        .light_grid_style(RGBColor(230, 230, 230))
        .max_light_lines(4)
        .x_formatter(&|v| format!("N {v:.0} m"))
        .y_formatter(&|v| format!("up {v:.0} m"))
        .z_formatter(&|v| format!("E {v:.0} m"))
        .draw()?;

    // Each track's shadow on the floor first, for depth: a path alone floats.
    for track in &fig.tracks {
        let floor = points(&track.ned_up).map(|(n, e, _)| (n, up.start, e));
        chart.draw_series(LineSeries::new(
            floor,
            RGBColor(150, 150, 150).stroke_width(2),
        ))?;
    }
    for track in &fig.tracks {
        let stroke = style::stroke(track.role);
        let at = points(&track.ned_up).map(|(n, e, u)| (n, u, e));
        chart
            .draw_series(LineSeries::new(at, stroke))?
            .label(&track.legend)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke));
    }
    for (i, marks) in fig.marks.iter().enumerate() {
        // Past the estimate's and the setpoint's colours.
        let colour = style::colour(Role::Channel(i + 2));
        let fill = colour.filled();
        if marks.numbered {
            // Numbered points are a route (mission items in the order flown): join them.
            let route = points(&marks.ned_up).map(|(n, e, u)| (n, u, e));
            chart.draw_series(DashedLineSeries::new(route, 10, 8, colour.stroke_width(1)))?;
        }
        chart
            .draw_series(points(&marks.ned_up).enumerate().map(|(k, (n, e, u))| {
                let label = if marks.numbered {
                    format!("{}", k + 1)
                } else {
                    String::new()
                };
                EmptyElement::at((n, u, e))
                    + Circle::new((0, 0), 7, fill)
                    + Text::new(label, (9, -18), style::label())
            }))?
            .label(&marks.legend)
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, fill));
    }
    style::legend(&mut chart, style::axis())?;
    root.present()
}
