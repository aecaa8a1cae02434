//! Atmosphere and wind.
