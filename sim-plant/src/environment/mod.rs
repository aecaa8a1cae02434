//! Atmosphere and wind.

pub mod atmosphere;
pub mod wind;

pub use atmosphere::{
    Atmosphere, SEA_LEVEL_DENSITY_KGPM3, density_ratio, isa, pressure_altitude_m,
};
pub use wind::{Gusts, ParseGustsError, Wind, WindConfig};
