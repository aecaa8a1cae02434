//! QGroundControl's `.plan` files (JSON, file version 1), in the shape QGC 4.x reads and
//! writes them (its PlanMasterController, MissionController, MissionItem,
//! TransectStyleComplexItem, GeoFenceController and RallyPointController):
//!
//! - `mission` (version 2): `plannedHomePosition` [lat, lon, alt AMSL] and `items`, each a
//!   `SimpleItem` (one MAVLink item: `command`, `frame`, seven `params` with null for NaN,
//!   `doJumpId`) or a `ComplexItem`. A survey or a corridor scan is flown through the simple
//!   items QGC generated for it (`TransectStyleComplexItem.Items`); a complex item without
//!   generated items (a structure scan, a landing pattern) is refused.
//! - Sequence numbers: QGC numbers items from 1 (0 is the planned home) across the flattened
//!   mission, generated items included; each item's `doJumpId` is its number when saved, and a
//!   DO_JUMP's param1 names the `doJumpId` it goes to (MissionController resolves it on load,
//!   PlanManager subtracts the home when sending to PX4). Here it becomes the 0-based index.
//! - Altitudes: the frame decides, as on the wire: 3 (GLOBAL_RELATIVE_ALT) above home, 0
//!   (GLOBAL) above sea level, their `_INT` forms the same; 2 (MISSION) for items without a
//!   position; terrain frames are refused. `AltitudeMode`/`Altitude` are QGC's editor's view
//!   of the same number and are written for it, not read.
//! - `geoFence` (version 2): inclusion/exclusion `polygons` and `circles`; `rallyPoints`
//!   (version 2): [lat, lon, alt above home].
//!
//! A planned home of 0°, 0° means none, as QGC reads a vehicle's home item.

mod read;
mod write;

pub use read::read_plan;
pub use write::{WriteError, write_plan};
