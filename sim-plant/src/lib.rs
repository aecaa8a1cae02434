//! 6-DOF plant.
