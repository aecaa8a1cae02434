//! Control design on the plant's own equations of motion (`sim_plant::dynamics::derivative`):
//! trim, linearization by central differences, the continuous and discrete algebraic
//! Riccati equations, zero-order-hold discretization, and the gain file an LQR flight
//! controller reads.
//!
//! Conventions: SI units and radians; NED/FRD; attitude quaternion `[w, x, y, z]` body→NED.
//! The linear models' attitude is a rotation-vector error δθ in body axes,
//! q = q_trim ⊗ exp(δθ/2); velocity is NED. Inputs are rotor speed commands in rad/s in
//! physical order M1..Mn.

pub mod checks;
pub mod design;
pub mod discretize;
pub mod eig;
pub mod error;
pub mod gain_file;
pub mod linearize;
pub mod lyapunov;
pub mod margins;
pub mod plant_point;
mod polish;
pub mod riccati_care;
pub mod riccati_dare;
pub mod trim;

pub use error::AnalysisError;
