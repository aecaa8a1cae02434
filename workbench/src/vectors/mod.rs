//! Test vectors for a firmware team (seed §25): each control loop's inputs, state and
//! outputs, step by step, from an in-process flight in f64. One CSV per loop, numbers written
//! as the shortest decimal that reads back to the same bits, and a JSON header (`vectors.json`)
//! naming every column's unit and role, each loop's rate, and the controllers' parameters.
//!
//! This module owns the format: the tables, the header, writing and reading them back. The
//! root package flies the flight and fills the tables from the flight core's trace; the
//! replay (Rust, and the C example in `examples/firmware-c/`) reads them with [`read`].

mod error;
mod files;
mod table;

pub use error::VectorError;
pub use files::{HEADER_FILE, read, write};
pub use table::{AllocationInfo, Column, Header, Role, Table, TableInfo};

/// The format's name and version, written in every header.
pub const FORMAT: &str = "quadsitl-vectors/1";
