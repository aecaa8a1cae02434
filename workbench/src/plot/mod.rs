//! PNG plots with `plotters`, drawn with the font embedded in the binary (no system font
//! libraries).

pub mod bode;
pub mod flight;
pub mod font;
pub mod histogram;
