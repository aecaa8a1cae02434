//! The engineer's tools as a library (SPEC §1): plots of flights and campaigns, and Monte
//! Carlo campaigns behind a trial-runner trait. The root package parses the command line and
//! calls in here; nothing here knows MAVLink or the cores' types.

pub mod campaign;
pub mod plot;
