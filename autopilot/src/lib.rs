//! The autopilot: estimator, cascaded controllers, allocation (and later commander,
//! navigator, parameters). Pure: every step takes its inputs and the simulated time; no
//! sockets, clocks or globals. It knows the vehicle only through its own copy of the
//! airframe file and senses only what HIL_SENSOR and HIL_GPS carry.

pub mod control;
pub mod estimator;
pub mod flight;
pub mod sensors;
