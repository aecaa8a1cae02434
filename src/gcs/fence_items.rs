//! Mission items of mission_type FENCE and RALLY to and from the vehicle's own types, as
//! PX4 reads them: MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION / _EXCLUSION (5001, 5002: one
//! item per vertex, param1 the polygon's vertex count on each, x/y the vertex),
//! MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION / _EXCLUSION (5003, 5004: param1 the radius, m, x/y
//! the centre) and MAV_CMD_NAV_RALLY_POINT (5100: x/y/z a position), each in
//! MAV_FRAME_GLOBAL(_INT) or GLOBAL_RELATIVE_ALT(_INT) (in MISSION_ITEM_INT x/y are 1e7
//! degrees in every one of them, as for mission items).
//!
//! A fence arrives item by item ([`FenceBuilder`]): every vertex of a polygon names the same
//! kind and count, the polygon is complete before the next region starts, and it fits in
//! the upload. Download gives one canonical form: fence items in MAV_FRAME_GLOBAL_INT with
//! z = 0 (a fence has no altitude; GF_MAX_VER_DIST limits height), rally points in
//! GLOBAL_RELATIVE_ALT_INT or GLOBAL_INT as their altitude says.

// The protocol must still accept MISSION_ITEM; the non-INT global frames are superseded.
#![allow(deprecated)]

use mavlink_io::mavlink::dialects::common::{
    MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA, MavCmd, MavFrame, MavMissionResult, MavMissionType,
};
use mavlink_io::units::{deg_e7, deg_from_e7};
use missions::{
    Altitude, Fence, FenceRegion, FenceShape, GlobalPosition, ItemError, LatLon, validate_position,
};

use super::mission_items::item_error_result;

/// The most fence items a fence holds (PX4's DM_KEY_FENCE_POINTS_MAX): NO_SPACE beyond.
pub const MAX_FENCE_ITEMS: usize = 64;
/// The most rally points (PX4's DM_KEY_SAFE_POINTS_MAX): NO_SPACE beyond.
pub const MAX_RALLY_POINTS: usize = 32;

/// Why a fence or rally item is refused; [`PlanRefusal::result`] is its MISSION_ACK.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlanRefusal {
    #[error("{0:?} is not a fence item")]
    NotFence(MavCmd),
    #[error("{0:?} is not a rally point")]
    NotRally(MavCmd),
    #[error("frame {0:?} is not a global frame")]
    Frame(MavFrame),
    #[error("vertex count {0} is not a whole number from 3 up")]
    VertexCount(f64),
    #[error("the polygon begun at item {first} has {count} vertices, {left} items are left")]
    PolygonPastEnd {
        first: u16,
        count: usize,
        left: usize,
    },
    #[error(
        "the polygon begun at item {first} has {got} of its {count} vertices: this item does \
         not continue it"
    )]
    PolygonCut {
        first: u16,
        count: usize,
        got: usize,
    },
    #[error("circle radius {0} m is not positive")]
    Radius(f64),
    #[error(transparent)]
    Item(#[from] ItemError),
}

impl PlanRefusal {
    /// The MAV_MISSION_RESULT that refuses the item.
    pub fn result(&self) -> MavMissionResult {
        use MavMissionResult::*;
        match self {
            PlanRefusal::NotFence(_) | PlanRefusal::NotRally(_) => MAV_MISSION_UNSUPPORTED,
            PlanRefusal::Frame(_) => MAV_MISSION_UNSUPPORTED_FRAME,
            PlanRefusal::VertexCount(_)
            | PlanRefusal::PolygonPastEnd { .. }
            | PlanRefusal::PolygonCut { .. }
            | PlanRefusal::Radius(_) => MAV_MISSION_INVALID_PARAM1,
            PlanRefusal::Item(e) => item_error_result(e),
        }
    }
}

/// What a fence or rally item says, whichever message carried it.
#[derive(Debug, Clone, Copy)]
pub struct Raw {
    command: MavCmd,
    frame: MavFrame,
    param1: f64,
    lat_deg: f64,
    lon_deg: f64,
    z: f64,
}

impl Raw {
    /// What a MISSION_ITEM_INT says (x/y 1e7 degrees).
    pub fn from_int(m: &MISSION_ITEM_INT_DATA) -> Raw {
        Raw {
            command: m.command,
            frame: m.frame,
            param1: f64::from(m.param1),
            lat_deg: deg_from_e7(m.x),
            lon_deg: deg_from_e7(m.y),
            z: f64::from(m.z),
        }
    }

    /// What a legacy MISSION_ITEM says (x/y float degrees).
    pub fn from_float(m: &MISSION_ITEM_DATA) -> Raw {
        Raw {
            command: m.command,
            frame: m.frame,
            param1: f64::from(m.param1),
            lat_deg: f64::from(m.x),
            lon_deg: f64::from(m.y),
            z: f64::from(m.z),
        }
    }

    /// The position the item gives, its altitude by its frame.
    fn position(&self) -> Result<GlobalPosition, PlanRefusal> {
        let alt = match self.frame {
            MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => Altitude::Amsl(self.z),
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => Altitude::AboveHome(self.z),
            other => return Err(PlanRefusal::Frame(other)),
        };
        let p = GlobalPosition {
            lat_deg: self.lat_deg,
            lon_deg: self.lon_deg,
            alt,
        };
        validate_position(&p)?;
        Ok(p)
    }

    /// The item's horizontal position (a fence item's altitude is not used: any finite z).
    fn lat_lon(&self) -> Result<LatLon, PlanRefusal> {
        let p = self.position()?;
        Ok(LatLon {
            lat_deg: p.lat_deg,
            lon_deg: p.lon_deg,
        })
    }
}

/// A rally point from its item.
pub fn rally_point(raw: &Raw) -> Result<GlobalPosition, PlanRefusal> {
    if raw.command != MavCmd::MAV_CMD_NAV_RALLY_POINT {
        return Err(PlanRefusal::NotRally(raw.command));
    }
    raw.position()
}

/// A polygon under way: its kind, the count its first vertex named, the vertices so far.
#[derive(Debug, Clone)]
struct OpenPolygon {
    first: u16,
    command: MavCmd,
    count: usize,
    vertices: Vec<LatLon>,
}

impl OpenPolygon {
    /// The refusal of an item that does not continue this polygon.
    fn cut(&self) -> PlanRefusal {
        PlanRefusal::PolygonCut {
            first: self.first,
            count: self.count,
            got: self.vertices.len(),
        }
    }
}

/// A fence assembled from its items in order.
#[derive(Debug, Clone, Default)]
pub struct FenceBuilder {
    regions: Vec<FenceRegion>,
    /// The item each region starts at.
    first_items: Vec<u16>,
    open: Option<OpenPolygon>,
}

/// A complete fence and the item each region starts at (for naming a refused region).
#[derive(Debug, Clone, PartialEq)]
pub struct ReceivedFence {
    pub fence: Fence,
    pub first_items: Vec<u16>,
}

impl ReceivedFence {
    /// The item region `region` starts at.
    pub fn item_of(&self, region: usize) -> u16 {
        self.first_items.get(region).copied().unwrap_or(0)
    }
}

impl FenceBuilder {
    /// Item `seq` of an upload of `total` items.
    pub fn push(&mut self, seq: u16, total: usize, raw: &Raw) -> Result<(), PlanRefusal> {
        use MavCmd::*;
        let inclusion = matches!(
            raw.command,
            MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION | MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
        );
        match raw.command {
            MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
            | MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION => {
                let n = raw.param1;
                if !(n.is_finite() && n.fract() == 0.0 && n >= 3.0) {
                    return Err(PlanRefusal::VertexCount(n));
                }
                let vertex = raw.lat_lon()?;
                let open = self.open.get_or_insert_with(|| OpenPolygon {
                    first: seq,
                    command: raw.command,
                    count: n as usize,
                    vertices: Vec::new(),
                });
                if open.command != raw.command || open.count != n as usize {
                    // A new polygon while one is under way: the first is cut short.
                    return Err(open.cut());
                }
                let left = total - open.first as usize;
                if open.count > left {
                    return Err(PlanRefusal::PolygonPastEnd {
                        first: open.first,
                        count: open.count,
                        left,
                    });
                }
                open.vertices.push(vertex);
                if open.vertices.len() == open.count
                    && let Some(done) = self.open.take()
                {
                    self.regions.push(FenceRegion {
                        inclusion,
                        shape: FenceShape::Polygon(done.vertices),
                    });
                    self.first_items.push(done.first);
                }
                Ok(())
            }
            MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION | MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION => {
                if let Some(open) = &self.open {
                    return Err(open.cut());
                }
                let radius_m = raw.param1;
                if !(radius_m.is_finite() && radius_m > 0.0) {
                    return Err(PlanRefusal::Radius(radius_m));
                }
                self.regions.push(FenceRegion {
                    inclusion,
                    shape: FenceShape::Circle {
                        center: raw.lat_lon()?,
                        radius_m,
                    },
                });
                self.first_items.push(seq);
                Ok(())
            }
            other => Err(PlanRefusal::NotFence(other)),
        }
    }

    /// The fence, once every item is in (each polygon was checked to fit, so none is open).
    pub fn finish(self) -> ReceivedFence {
        ReceivedFence {
            fence: Fence {
                regions: self.regions,
            },
            first_items: self.first_items,
        }
    }
}

/// One fence or rally item for a download: command, frame, param1, position, z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanItem {
    command: MavCmd,
    frame: MavFrame,
    param1: f32,
    lat_deg: f64,
    lon_deg: f64,
    z: f32,
}

/// A fence as its items, in the canonical form.
pub fn fence_items(fence: &Fence) -> Vec<PlanItem> {
    use MavCmd::*;
    let mut items = Vec::new();
    for r in &fence.regions {
        let item = |command, param1, p: &LatLon| PlanItem {
            command,
            frame: MavFrame::MAV_FRAME_GLOBAL_INT,
            param1,
            lat_deg: p.lat_deg,
            lon_deg: p.lon_deg,
            z: 0.0,
        };
        match &r.shape {
            FenceShape::Polygon(vertices) => {
                let command = if r.inclusion {
                    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
                } else {
                    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
                };
                for v in vertices {
                    items.push(item(command, vertices.len() as f32, v));
                }
            }
            FenceShape::Circle { center, radius_m } => {
                let command = if r.inclusion {
                    MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
                } else {
                    MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
                };
                items.push(item(command, *radius_m as f32, center));
            }
        }
    }
    items
}

/// Rally points as their items, in the canonical form.
pub fn rally_items(rally: &[GlobalPosition]) -> Vec<PlanItem> {
    rally
        .iter()
        .map(|p| {
            let (frame, z) = match p.alt {
                Altitude::AboveHome(h) => (MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, h),
                Altitude::Amsl(a) => (MavFrame::MAV_FRAME_GLOBAL_INT, a),
            };
            PlanItem {
                command: MavCmd::MAV_CMD_NAV_RALLY_POINT,
                frame,
                param1: 0.0,
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
                z: z as f32,
            }
        })
        .collect()
}

impl PlanItem {
    /// As MISSION_ITEM_INT `seq` of `mission_type` for `to` (sysid, compid).
    pub fn to_int(
        &self,
        seq: u16,
        mission_type: MavMissionType,
        to: (u8, u8),
    ) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            param1: self.param1,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            // Validated on the way in: within ±180°, well inside i32 at 1e7.
            x: deg_e7(self.lat_deg),
            y: deg_e7(self.lon_deg),
            z: self.z,
            seq,
            command: self.command,
            target_system: to.0,
            target_component: to.1,
            frame: self.frame,
            current: 0,
            autocontinue: 0,
            mission_type,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use MavCmd::*;

    /// Degrees × 1e7 near PX4's Zürich home, `dn`, `de` in 1e-5 degrees.
    fn raw(command: MavCmd, param1: f32, dn: i32, de: i32) -> Raw {
        Raw {
            command,
            frame: MavFrame::MAV_FRAME_GLOBAL_INT,
            param1: f64::from(param1),
            lat_deg: deg_from_e7(473_977_420 + dn * 100),
            lon_deg: deg_from_e7(85_455_940 + de * 100),
            z: 0.0,
        }
    }

    fn build(items: &[Raw]) -> Result<ReceivedFence, (u16, PlanRefusal)> {
        let mut b = FenceBuilder::default();
        for (seq, r) in items.iter().enumerate() {
            b.push(seq as u16, items.len(), r)
                .map_err(|e| (seq as u16, e))?;
        }
        Ok(b.finish())
    }

    fn square(command: MavCmd, half: i32) -> Vec<Raw> {
        [(-1, -1), (1, -1), (1, 1), (-1, 1)]
            .iter()
            .map(|(n, e)| raw(command, 4.0, n * half, e * half))
            .collect()
    }

    #[test]
    fn polygons_and_circles_assemble_and_round_trip() {
        let mut items = square(MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, 50);
        items.push(raw(MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 12.5, 10, 10));
        items.extend(square(MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, 5));
        let got = build(&items).expect("a valid fence");
        assert_eq!(got.fence.regions.len(), 3);
        assert_eq!(got.first_items, [0, 4, 5]);
        assert!(got.fence.regions[0].inclusion && !got.fence.regions[1].inclusion);
        assert_eq!(got.fence.validate(), Ok(()));
        // Download gives the same commands, counts, radii and positions.
        let back = fence_items(&got.fence);
        assert_eq!(back.len(), items.len());
        for (seq, (b, sent)) in back.iter().zip(&items).enumerate() {
            let m = b.to_int(
                seq as u16,
                MavMissionType::MAV_MISSION_TYPE_FENCE,
                (255, 190),
            );
            assert_eq!(m.command, sent.command, "{seq}");
            assert_eq!(f64::from(m.param1), sent.param1, "{seq}");
            assert_eq!(m.x, deg_e7(sent.lat_deg), "{seq}");
            assert_eq!(m.y, deg_e7(sent.lon_deg), "{seq}");
            assert_eq!(m.frame, MavFrame::MAV_FRAME_GLOBAL_INT);
            assert_eq!(m.mission_type, MavMissionType::MAV_MISSION_TYPE_FENCE);
        }
    }

    #[test]
    fn inconsistent_groups_and_bad_numbers_are_refused_at_their_item() {
        let incl = MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
        let excl = MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION;
        let result = |r: Result<ReceivedFence, (u16, PlanRefusal)>| {
            r.map(|_| ()).map_err(|(seq, e)| (seq, e.result()))
        };
        use MavMissionResult::*;
        let mut mixed = square(incl, 50);
        mixed[2].param1 = 5.0;
        let cut = build(&mixed).unwrap_err();
        assert_eq!(
            cut,
            (
                2,
                PlanRefusal::PolygonCut {
                    first: 0,
                    count: 4,
                    got: 2
                }
            )
        );
        assert_eq!(
            cut.1.to_string(),
            "the polygon begun at item 0 has 2 of its 4 vertices: this item does not continue it"
        );
        let mut kinds = square(incl, 50);
        kinds[1].command = excl;
        assert_eq!(result(build(&kinds)), Err((1, MAV_MISSION_INVALID_PARAM1)));
        // Four vertices announced, three items sent.
        assert_eq!(
            build(&square(incl, 50)[..3]),
            Err((
                0,
                PlanRefusal::PolygonPastEnd {
                    first: 0,
                    count: 4,
                    left: 3
                }
            ))
        );
        // A circle in the middle of a polygon.
        let mut cut = square(incl, 50);
        cut.insert(2, raw(MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 10.0, 0, 0));
        assert_eq!(result(build(&cut)), Err((2, MAV_MISSION_INVALID_PARAM1)));
        let cases = [
            (
                "2 vertices",
                raw(incl, 2.0, 0, 0),
                MAV_MISSION_INVALID_PARAM1,
            ),
            (
                "3.5 vertices",
                raw(incl, 3.5, 0, 0),
                MAV_MISSION_INVALID_PARAM1,
            ),
            (
                "NaN vertices",
                raw(incl, f32::NAN, 0, 0),
                MAV_MISSION_INVALID_PARAM1,
            ),
            (
                "radius 0",
                raw(MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 0.0, 0, 0),
                MAV_MISSION_INVALID_PARAM1,
            ),
            (
                "a waypoint",
                raw(MAV_CMD_NAV_WAYPOINT, 0.0, 0, 0),
                MAV_MISSION_UNSUPPORTED,
            ),
            (
                "a return point",
                raw(MAV_CMD_NAV_FENCE_RETURN_POINT, 0.0, 0, 0),
                MAV_MISSION_UNSUPPORTED,
            ),
            (
                "local frame",
                Raw {
                    frame: MavFrame::MAV_FRAME_LOCAL_NED,
                    ..raw(MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 10.0, 0, 0)
                },
                MAV_MISSION_UNSUPPORTED_FRAME,
            ),
            (
                "latitude 95°",
                Raw {
                    lat_deg: 95.0,
                    ..raw(MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 10.0, 0, 0)
                },
                MAV_MISSION_INVALID_PARAM5_X,
            ),
        ];
        for (what, item, want) in cases {
            let mut b = FenceBuilder::default();
            let got = b.push(0, 8, &item).map_err(|e| e.result());
            assert_eq!(got, Err(want), "{what}");
        }
    }

    #[test]
    fn rally_points_keep_their_altitude_and_frame() {
        let rel = Raw {
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            z: 15.0,
            ..raw(MAV_CMD_NAV_RALLY_POINT, 0.0, 30, 0)
        };
        let amsl = Raw {
            frame: MavFrame::MAV_FRAME_GLOBAL,
            z: 500.0,
            ..raw(MAV_CMD_NAV_RALLY_POINT, 0.0, -30, 0)
        };
        let points = [rally_point(&rel).unwrap(), rally_point(&amsl).unwrap()];
        assert_eq!(points[0].alt, Altitude::AboveHome(15.0));
        assert_eq!(points[1].alt, Altitude::Amsl(500.0));
        let back = rally_items(&points);
        assert_eq!(back[0].frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT);
        assert_eq!(back[1].frame, MavFrame::MAV_FRAME_GLOBAL_INT);
        assert_eq!((back[0].z, back[1].z), (15.0, 500.0));
        assert_eq!(
            rally_point(&raw(MAV_CMD_NAV_WAYPOINT, 0.0, 0, 0)).map_err(|e| e.result()),
            Err(MavMissionResult::MAV_MISSION_UNSUPPORTED)
        );
        let nan = Raw { z: f64::NAN, ..rel };
        assert_eq!(
            rally_point(&nan).map_err(|e| e.result()),
            Err(MavMissionResult::MAV_MISSION_INVALID_PARAM7)
        );
    }
}
