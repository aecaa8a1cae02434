//! Judging a default-sensor flight against the truth: the judge lives in the package
//! (Monte Carlo judges its trials with it too).
#![allow(dead_code, unused_imports)]

pub use quadsitl::judge::GpsError;
