//! The autopilot's GCS and API links (SPEC §4): telemetry, commands, parameters and
//! missions in MAVLink terms, translated to and from the autopilot's own types. [`Gcs`] is
//! the whole ground-station side; the server carries out the [`Effects`] it returns.

pub mod budget;
pub mod commands;
pub mod dispatch;
pub mod fence_items;
#[cfg(test)]
mod fixture;
pub mod link;
pub mod messages;
pub mod mission_items;
pub mod mission_transfer;
pub mod offboard;
pub mod params;
pub mod px4_mode;
pub mod service;
pub mod side;
pub mod telemetry;

pub use side::{AUTOPILOT_COMPONENT_ID, Effects, Gcs, WallTime};
