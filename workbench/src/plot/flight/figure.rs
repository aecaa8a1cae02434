//! What a plot draws, apart from how: panels of time series (or one 3-D path), each line
//! with its role and legend. The CSV beside a PNG is written from the same figure, so it
//! holds exactly the series drawn.

use super::series::Series;

/// How a line is drawn: its role picks the colour and weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// What the vehicle estimated or measured (the loop's response).
    Estimate,
    /// Simulation truth.
    Truth,
    /// What a controller was asked for.
    Setpoint,
    /// One of several like channels (motors, rotors), numbered from 0.
    Channel(usize),
}

/// A line in a panel.
#[derive(Debug, Clone)]
pub struct Line {
    pub series: Series,
    pub legend: String,
    pub role: Role,
}

impl Line {
    /// A line with its legend and role.
    pub fn new(series: Series, legend: impl Into<String>, role: Role) -> Self {
        Self {
            series,
            legend: legend.into(),
            role,
        }
    }
}

/// A shaded band ±`half_width` about zero (the estimator's 2σ), drawn behind the lines.
#[derive(Debug, Clone)]
pub struct Band {
    pub half_width: Series,
    pub legend: String,
}

/// One subplot against time.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    /// The quantity and its unit, e.g. `altitude (m)`.
    pub y_label: String,
    pub lines: Vec<Line>,
    pub band: Option<Band>,
}

impl Panel {
    /// An empty panel with its title and y-axis label.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }

    /// Adds `series` as a line when the log had it; a missing series leaves the panel with
    /// what it has.
    pub fn line(mut self, series: Option<Series>, legend: &str, role: Role) -> Self {
        if let Some(s) = series.filter(|s| !s.is_empty()) {
            self.lines.push(Line::new(s, legend, role));
        }
        self
    }
}

/// Panels on a grid of `cols` columns, filled row by row, sharing the time axis.
#[derive(Debug, Clone)]
pub struct Grid {
    pub title: String,
    pub cols: usize,
    pub panels: Vec<Panel>,
}

/// A path flown, as (north, east, up) series, m.
#[derive(Debug, Clone)]
pub struct Track {
    pub ned_up: [Series; 3],
    pub legend: String,
    pub role: Role,
}

/// Marked points (the waypoints, home) as (north, east, up) series, m.
#[derive(Debug, Clone)]
pub struct Marks {
    pub ned_up: [Series; 3],
    pub legend: String,
    /// Whether each point is labelled with its number from 1 (mission items).
    pub numbered: bool,
}

/// Paths through space with marked points.
#[derive(Debug, Clone)]
pub struct Path3d {
    pub title: String,
    pub tracks: Vec<Track>,
    pub marks: Vec<Marks>,
}

/// One plot's content.
#[derive(Debug, Clone)]
pub enum Figure {
    Grid(Grid),
    Path3d(Path3d),
}

impl Figure {
    /// Every series the figure draws, in drawing order, for the CSV.
    pub fn series(&self) -> Vec<&Series> {
        match self {
            Figure::Grid(g) => g
                .panels
                .iter()
                .flat_map(|p| {
                    let band = p.band.iter().map(|b| &b.half_width);
                    band.chain(p.lines.iter().map(|l| &l.series))
                })
                .collect(),
            Figure::Path3d(p) => p
                .tracks
                .iter()
                .map(|t| &t.ned_up)
                .chain(p.marks.iter().map(|m| &m.ned_up))
                .flatten()
                .collect(),
        }
    }

    /// Whether nothing at all would be drawn.
    pub fn is_empty(&self) -> bool {
        self.series().iter().all(|s| s.is_empty())
    }
}
