//! Cascaded control and allocation: position P → velocity PID → thrust vector → reduced-
//! attitude P → rate PID → allocation to rotor commands, after PX4's multicopter stack.
//!
//! Pure code: each loop is a struct with `update(…, dt)` and `reset()`; the caller owns time,
//! parameters and I/O. Torque is normalized to the airframe's full scale and thrust to its
//! maximum total thrust (see `effectiveness`), so PX4's gains keep their meaning.

mod allocator;
mod attitude;
mod derivative;
mod effectiveness;
mod excitation;
mod inner;
mod lqr;
mod params;
mod position;
mod rate;
mod setpoint;
mod spin;
mod thrust;

#[cfg(test)]
mod closed_loop_tests;
#[cfg(test)]
mod test_sim;

pub use allocator::{Allocation, Allocator, Saturation};
pub use attitude::AttitudeController;
pub use effectiveness::Effectiveness;
pub use excitation::{Excitation, ExciteAxis, ExciteOffset, ExciteSignal};
pub use inner::{InnerLoop, InnerOutput, InnerSetpoint};
pub use lqr::{LQR_STATES, LqrGain, LqrInput, LqrLaw};
pub use params::ControlParams;
pub use position::PositionController;
pub use rate::RateController;
pub use setpoint::{AttitudeSetpoint, TrajectorySetpoint};
pub use spin::{RelaxedHover, SpinCommand, SpinControl, SpinModel, relaxed_hover};
