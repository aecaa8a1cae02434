//! `quadsitl autopilot`: the HIL link to a plant, the GCS and API links to ground stations.

use crate::cli::AutopilotArgs;

/// Runs the autopilot until killed.
pub fn run(_args: &AutopilotArgs) -> Result<std::convert::Infallible, String> {
    Err("the autopilot process is not built yet".into())
}
