//! Airframe.
pub mod frames;
