//! Flight-log files (SPEC §1): ULog in PX4's format, and the `.tlog` ground stations record.
//! Used by the process edges (logging), the workbench (plots) and the viewer (replay).

#![warn(missing_docs)]

pub mod tlog;
pub mod ulog;
