//! A plan: what QGroundControl keeps in a `.plan` file and uploads together, and what a
//! `QGC WPL 110` file holds the mission part of.

use crate::fence::Fence;
use crate::item::{GlobalPosition, Mission};

/// A mission with its geofence, rally points and the home it was planned from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plan {
    pub mission: Mission,
    pub fence: Fence,
    /// Rally points: where a return may go instead of home (RTL_TYPE).
    pub rally: Vec<GlobalPosition>,
    /// Where the plan was made for (`.plan`'s `plannedHomePosition`, a WPL file's line 0),
    /// altitude AMSL; `None` when the file does not say.
    pub planned_home: Option<GlobalPosition>,
}
