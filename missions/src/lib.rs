//! The mission model in its own types (not MAVLink's): what the mission protocol fills, what
//! the navigator executes, and (later) what `.plan` and WPL files read and write. Positions
//! are geodetic degrees; altitudes say what they are measured from; speeds m/s, times s.

mod item;
mod validate;

pub use item::{Altitude, GlobalPosition, Mission, MissionItem, PayloadCommand, Waypoint};
pub use validate::{ItemError, MAX_ITEMS, validate_item};
