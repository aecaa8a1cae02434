//! The autopilot: estimator, cascaded controllers, allocation, commander, navigator and
//! parameters (built in a later stage; the crate exists so the layout is fixed).
