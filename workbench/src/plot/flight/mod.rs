//! The plots of one flight (`quadsitl plot LOG`): PNGs of the vehicle's states, its 3-D
//! path, each control loop's setpoint against its response, the motors, and the
//! estimator's error against truth, each with a CSV beside it of exactly the series drawn
//! (format in `csv.rs`, names in `series.rs` and `quantities.rs`).
//!
//! The log comes in through [`Topics`], in PX4's uORB topic and field names; a plot whose
//! topics the log lacks is skipped with the reason, and a panel draws what it has.

mod align;
mod csv;
mod draw_3d;
mod draw_grid;
mod estimator_error;
mod figure;
mod frames;
mod loops;
mod motors;
mod quantities;
mod series;
mod states;
mod style;
mod topics;
mod trajectory;

#[cfg(test)]
mod tests;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use figure::Figure;

pub use topics::{Column, Topics};

/// One plot's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The plot's name, its files' stem (`states`, `loop_rate`, …).
    pub plot: &'static str,
    pub outcome: Outcome,
}

/// A plot drawn, or why not.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The PNG and the CSV of its series, beside it.
    Drawn { png: PathBuf, csv: PathBuf },
    /// Nothing written: what the log lacked.
    Skipped { reason: String },
}

impl std::fmt::Display for Written {
    /// One line for the command line: `states: DIR/states.png, DIR/states.csv` or
    /// `motors: skipped (why)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.outcome {
            Outcome::Drawn { png, csv } => {
                write!(f, "{}: {}, {}", self.plot, png.display(), csv.display())
            }
            Outcome::Skipped { reason } => write!(f, "{}: skipped ({reason})", self.plot),
        }
    }
}

/// What stopped the plots.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The output folder or a CSV could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Plotters failed to draw or save a PNG.
    #[error("drawing {}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
}

type Build = fn(&dyn Topics) -> Result<Figure, String>;

/// Every plot in the order written: its name and how its figure is made.
const PLOTS: [(&str, Build); 8] = [
    ("states", states::figure),
    ("trajectory_3d", trajectory::figure),
    ("loop_rate", loops::rate),
    ("loop_attitude", loops::attitude),
    ("loop_velocity", loops::velocity_loop),
    ("loop_position", loops::position_loop),
    ("motors", motors::figure),
    ("estimator_error", estimator_error::figure),
];

/// The names of the plots [`plot_all`] makes, in order.
pub fn plot_names() -> impl Iterator<Item = &'static str> {
    PLOTS.iter().map(|(name, _)| *name)
}

/// Draws every plot of `src` into `out_dir` (created if missing) as `<plot>.png` with
/// `<plot>.csv` beside it; plots whose data the log lacks are skipped with the reason.
pub fn plot_all(src: &dyn Topics, out_dir: &Path) -> Result<Vec<Written>, Error> {
    std::fs::create_dir_all(out_dir).map_err(|source| Error::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::with_capacity(PLOTS.len());
    for (plot, build) in PLOTS {
        let outcome = match build(src) {
            Ok(fig) if fig.is_empty() => Outcome::Skipped {
                reason: "no finite samples to draw".into(),
            },
            Ok(fig) => write(&fig, out_dir, plot)?,
            Err(reason) => Outcome::Skipped { reason },
        };
        written.push(Written { plot, outcome });
    }
    Ok(written)
}

/// Writes one figure's PNG and CSV.
fn write(fig: &Figure, out_dir: &Path, plot: &str) -> Result<Outcome, Error> {
    let png = out_dir.join(format!("{plot}.png"));
    let drawn = match fig {
        Figure::Grid(grid) => draw_grid::draw(grid, &png),
        Figure::Path3d(path) => draw_3d::draw(path, &png),
    };
    drawn.map_err(|message| Error::Draw {
        path: png.clone(),
        message,
    })?;
    let csv = out_dir.join(format!("{plot}.csv"));
    let io = |source| Error::Io {
        path: csv.clone(),
        source,
    };
    let mut out = BufWriter::new(File::create(&csv).map_err(io)?);
    csv::write(&mut out, &fig.series()).map_err(io)?;
    out.flush().map_err(io)?;
    Ok(Outcome::Drawn { png, csv })
}
