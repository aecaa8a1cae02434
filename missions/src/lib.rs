//! The mission model in its own types (not MAVLink's): what the mission protocol fills, what
//! the navigator executes, and what `.plan` and WPL files read and write — the mission, its
//! geofence and its rally points. Positions are geodetic degrees; altitudes say what they
//! are measured from; speeds m/s, times s.

mod check;
pub mod fence;
mod file;
mod item;
pub mod mav;
mod plan;
pub mod plan_file;
mod raw;
mod validate;
pub mod wpl;

pub use check::{
    Caution, FIRST_WAYPOINT_WARN_M, Place, PlanError, Problem, Warning, validate_plan,
};
pub use fence::{Fence, FenceError, FenceRegion, FenceShape, LatLon, RegionError};
pub use file::{FileError, FileErrorKind, FormatError, read_file, read_text};
pub use item::{Altitude, GlobalPosition, Mission, MissionItem, PayloadCommand, Waypoint};
pub use plan::Plan;
pub use raw::{RawItem, Refusal};
pub use validate::{ItemError, MAX_ITEMS, validate_item, validate_position};
