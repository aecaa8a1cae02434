//! `quadsitl sitl`: the plant and the autopilot as two supervised child processes.

use crate::cli::SitlArgs;

/// Runs the SITL until Ctrl-C or a child dies; returns the exit code.
pub fn run(_args: &SitlArgs) -> i32 {
    eprintln!("quadsitl: sitl is not built yet");
    2
}
