//! `quadsitl plot LOG [--out DIR]`: the PNG plots of a flight (and the CSV of each plot's
//! series) from a ULog or a `.tlog`, drawn by `workbench::plot::flight`. The log's kind is
//! told by its first bytes, not its name.

pub(crate) mod tlog_topics;
pub(crate) mod ulog_topics;

use std::path::{Path, PathBuf};

use workbench::plot::flight::{Outcome, Topics};

/// Exit codes: 0 plots written (some may be skipped, each said), 2 bad input.
pub fn run(log: &Path, out: Option<&Path>) -> i32 {
    let bytes = match std::fs::read(log) {
        Ok(b) => b,
        Err(e) => return refuse(format!("{}: {e}", log.display())),
    };
    let source: Box<dyn Topics> = if bytes.starts_with(b"ULog") {
        match ulog_topics::UlogTopics::parse(&bytes) {
            Ok(t) => Box::new(t),
            Err(e) => return refuse(format!("{}: {e}", log.display())),
        }
    } else {
        match tlog_topics::TlogTopics::parse(&bytes) {
            Ok(t) => Box::new(t),
            Err(e) => return refuse(format!("{}: {e}", log.display())),
        }
    };
    let out = out.map_or_else(|| default_out(log), Path::to_path_buf);
    match workbench::plot::flight::plot_all(source.as_ref(), &out) {
        Ok(written) => {
            for w in &written {
                println!("{w}");
            }
            if written
                .iter()
                .all(|w| matches!(w.outcome, Outcome::Skipped { .. }))
            {
                return refuse(format!("{}: nothing in it to plot", log.display()));
            }
            0
        }
        Err(e) => {
            eprintln!("quadsitl plot: {e}");
            1
        }
    }
}

/// Beside the log: `FLIGHT.ulg` → `FLIGHT_plots/`.
fn default_out(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map_or_else(|| "flight".into(), |s| s.to_string_lossy().into_owned());
    log.with_file_name(format!("{stem}_plots"))
}

fn refuse(message: String) -> i32 {
    eprintln!("quadsitl plot: {message}");
    2
}
