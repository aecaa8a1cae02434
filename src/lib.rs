//! The `quadsitl` package: the edges between the cores and MAVLink (one per process), the
//! command-line front end, and the in-process closed loop that tests, benchmarks and
//! Monte Carlo use. The executable is `src/main.rs`.

pub mod analyze_cmd;
pub mod autopilot_edge;
pub mod autopilot_server;
pub mod bench;
pub mod cli;
pub mod diagnostics;
pub mod excite_args;
pub mod feed;
pub mod flight_log;
pub mod fly;
pub mod gcs;
pub mod identify_cmd;
pub mod init;
pub mod judge;
pub mod lqr_gain;
pub mod mavlink_client;
pub mod mission_cmd;
pub mod montecarlo;
pub mod pacing;
pub mod params_file;
pub mod plant_cmd;
pub mod plant_edge;
pub mod plant_server;
pub mod plot_cmd;
pub mod ports;
pub mod replay;
pub(crate) mod signals;
pub mod sim;
pub mod sitl;
pub mod swarm;
pub mod vectors_cmd;
pub mod view;
