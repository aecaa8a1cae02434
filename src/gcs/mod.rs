//! The autopilot's GCS and API links (SPEC §4): telemetry, commands, parameters and
//! missions in MAVLink terms, translated to and from the autopilot's own types.

pub mod params;
