//! The 6-DOF quadcopter plant: rigid body, rotors, motors, battery, environment (atmosphere,
//! wind, ground), sensor models and the fault API. Pure: every function here is a
//! deterministic function of (state, input, dt); no sockets, clocks or globals.

pub mod battery;
pub mod dynamics;
pub mod environment;
pub mod esc;
pub mod faults;
pub mod plant;
pub mod rng;
pub mod sensors;

pub use plant::{EscReading, Plant, PlantConfig, RotorCommand, Touchdown, Truth};
