//! The state estimator.
