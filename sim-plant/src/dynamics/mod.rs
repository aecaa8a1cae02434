//! Rigid-body dynamics, rotors and ground contact, and the integrators.

pub mod contact;
pub mod integrate;
pub mod model;
pub mod state;

pub use integrate::{AdaptiveStats, Tolerance, dopri45, rk4_step};
pub use model::{Evaluation, Inputs, Model, derivative, evaluate};
pub use state::State;
