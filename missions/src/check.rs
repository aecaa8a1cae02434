//! A whole plan checked before it is flown or sent: each item (as [`validate_item`] checks it),
//! the mission as a whole, each fence region, the rally points and the planned home — the
//! errors that refuse it and the warnings a pilot should read, each saying where it is.
//!
//! PX4's mission feasibility checks are the model: a takeoff must climb above home, every
//! position must lie inside the geofence, and the first waypoint's distance from home is a
//! warning only (MIS_DIST_1WP, since PX4 PR #23568, 2024: "First waypoint mission check only
//! generates a warning, but mission can still be executed"), as is a waypoint below home.

use std::fmt;

use crate::fence::{LatLon, RegionError};
use crate::item::{Altitude, GlobalPosition, MissionItem};
use crate::mav::command_name;
use crate::plan::Plan;
use crate::raw::Refusal;
use crate::validate::{ItemError, MAX_ITEMS, check_lat_lon, validate_item, validate_position};

/// The first waypoint farther than this from the planned home is warned about, m (PX4's
/// MIS_DIST_1WP default).
pub const FIRST_WAYPOINT_WARN_M: f64 = 900.0;

/// Where in a plan something is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Place {
    /// The mission as a whole.
    Mission,
    /// Mission item `index` (0-based, the vehicle's sequence number) and its MAV_CMD.
    Item { index: usize, command: u16 },
    /// Fence region `index`, in [`crate::Fence::regions`]'s order.
    FenceRegion(usize),
    /// Rally point `index`.
    Rally(usize),
    /// The position the plan was made for.
    PlannedHome,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Place::Mission => write!(f, "mission"),
            Place::Item { index, command } => {
                write!(f, "mission item {index} ({})", command_name(command))
            }
            Place::FenceRegion(i) => write!(f, "fence region {i}"),
            Place::Rally(i) => write!(f, "rally point {i}"),
            Place::PlannedHome => write!(f, "planned home"),
        }
    }
}

/// What is wrong.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Problem {
    /// Not an item this vehicle flies (from a file: the conversion refused it).
    #[error(transparent)]
    Refused(#[from] Refusal),
    #[error(transparent)]
    Item(#[from] ItemError),
    #[error("jumps to itself")]
    JumpToItself,
    /// A `.plan`'s DO_JUMP names a doJumpId that no item has.
    #[error("jumps to doJumpId {0}, which no item has")]
    UnknownJumpId(f64),
    /// A WPL DO_JUMP names line index 0, the home position.
    #[error("jumps to index 0, the home position")]
    JumpToHome,
    #[error("takeoff altitude {0} m above home does not climb")]
    TakeoffNotAboveHome(f64),
    #[error("is outside the geofence")]
    OutsideFence,
    #[error("has no items")]
    Empty,
    #[error("has {0} items, more than the {MAX_ITEMS} a vehicle holds")]
    TooMany(usize),
    #[error(transparent)]
    Region(#[from] RegionError),
}

/// A plan refused, and where.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{at}: {problem}")]
pub struct PlanError {
    pub at: Place,
    pub problem: Problem,
}

/// What a pilot should know about an acceptable plan.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Caution {
    #[error(
        "the first waypoint is {distance_m:.0} m from the planned home, more than {limit_m:.0} m: is this the mission for this field?"
    )]
    FirstWaypointFar { distance_m: f64, limit_m: f64 },
    #[error("{0:.1} m below home")]
    BelowHome(f64),
}

/// A warning, and where.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{at}: {caution}")]
pub struct Warning {
    pub at: Place,
    pub caution: Caution,
}

/// The horizontal position an item flies to, degrees (`None`: where the vehicle is, or none).
fn horizontal(item: &MissionItem) -> Option<LatLon> {
    let (lat_deg, lon_deg) = match *item {
        MissionItem::Waypoint(w) => (w.position.lat_deg, w.position.lon_deg),
        MissionItem::LoiterTime { position, .. } => (position.lat_deg, position.lon_deg),
        MissionItem::Takeoff { lat_lon_deg, .. } | MissionItem::Land { lat_lon_deg, .. } => {
            lat_lon_deg?
        }
        _ => return None,
    };
    Some(LatLon { lat_deg, lon_deg })
}

/// The altitude an item flies to a position at (a takeoff's is judged on its own).
fn altitude(item: &MissionItem) -> Option<Altitude> {
    match *item {
        MissionItem::Waypoint(w) => Some(w.position.alt),
        MissionItem::LoiterTime { position, .. } => Some(position.alt),
        _ => None,
    }
}

/// Metres above home, where that can be told.
fn above_home(alt: &Altitude, home: Option<&GlobalPosition>) -> Option<f64> {
    match (*alt, home.map(|h| h.alt)) {
        (Altitude::AboveHome(h), _) => Some(h),
        (Altitude::Amsl(a), Some(home)) => Some(a - home.amsl_m(0.0)),
        (Altitude::Amsl(_), None) => None,
    }
}

/// Every error that refuses `plan` and every warning about it, in the plan's order.
pub fn validate_plan(plan: &Plan) -> (Vec<PlanError>, Vec<Warning>) {
    let mut errors = Vec::new();
    let mut warnings = Vec::new();
    let mut refuse = |at, problem| errors.push(PlanError { at, problem });
    let items = &plan.mission.items;
    let count = items.len();
    if count == 0 {
        refuse(Place::Mission, Problem::Empty);
    } else if count > MAX_ITEMS {
        refuse(Place::Mission, Problem::TooMany(count));
    }

    let home = plan.planned_home.as_ref();
    if let Some(h) = home
        && let Err(e) = validate_position(h)
    {
        refuse(Place::PlannedHome, e.into());
    }
    // Judged against the fence only when every region is sound.
    let mut fence_sound = true;
    for (i, region) in plan.fence.regions.iter().enumerate() {
        if let Err(e) = region.validate() {
            fence_sound = false;
            refuse(Place::FenceRegion(i), e.into());
        }
    }
    let fence = (fence_sound && !plan.fence.is_empty()).then_some(&plan.fence);
    let home_ll = home
        .filter(|h| check_lat_lon(h.lat_deg, h.lon_deg).is_ok())
        .map(|h| LatLon {
            lat_deg: h.lat_deg,
            lon_deg: h.lon_deg,
        });
    if let (Some(fence), Some(h)) = (fence, home_ll)
        && !fence.allows(&h)
    {
        refuse(Place::PlannedHome, Problem::OutsideFence);
    }

    let mut first_found = false;
    for (index, item) in items.iter().enumerate() {
        let at = Place::Item {
            index,
            command: item.command(),
        };
        if let Err(e) = validate_item(item, count) {
            refuse(at, e.into());
            continue;
        }
        if let MissionItem::Jump { target, .. } = *item
            && target as usize == index
        {
            refuse(at, Problem::JumpToItself);
        }
        if let MissionItem::Takeoff { alt, .. } = item
            && let Some(h) = above_home(alt, home)
            && h <= 0.0
        {
            refuse(at, Problem::TakeoffNotAboveHome(h));
        }
        if let Some(alt) = altitude(item)
            && let Some(h) = above_home(&alt, home)
            && h < 0.0
        {
            warnings.push(Warning {
                at,
                caution: Caution::BelowHome(-h),
            });
        }
        let Some(p) = horizontal(item) else {
            continue;
        };
        if let Some(fence) = fence
            && !fence.allows(&p)
        {
            refuse(at, Problem::OutsideFence);
        }
        if !first_found {
            first_found = true;
            if let Some(h) = home_ll {
                let (n, e) = p.ne_from(&h);
                let distance_m = n.hypot(e);
                if distance_m > FIRST_WAYPOINT_WARN_M {
                    warnings.push(Warning {
                        at,
                        caution: Caution::FirstWaypointFar {
                            distance_m,
                            limit_m: FIRST_WAYPOINT_WARN_M,
                        },
                    });
                }
            }
        }
    }

    for (i, point) in plan.rally.iter().enumerate() {
        if let Err(e) = validate_position(point) {
            refuse(Place::Rally(i), e.into());
        }
    }
    (errors, warnings)
}
