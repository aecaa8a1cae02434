//! What the page draws, as it goes over the wire (JSON): the vehicles' airframes, their
//! states over time, the mission, and the events a replay can jump to.

use serde::{Deserialize, Serialize};

/// A rotor as the page draws it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RotorModel {
    /// The physical name (M1..Mn).
    pub name: String,
    /// The hub in body FRD, m.
    pub position_frd_m: [f64; 3],
    /// Clockwise seen from above.
    pub clockwise: bool,
    pub diameter_m: f64,
}

/// A vehicle's fixed description: who it is and its airframe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleModel {
    /// MAVLink system id, the vehicle's label.
    pub system_id: u8,
    pub airframe: String,
    /// In the order of [`Sample::motors`].
    pub rotors: Vec<RotorModel>,
}

/// One moment of one vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Simulated (or log) time, s.
    pub t_s: f64,
    pub system_id: u8,
    /// Position from home, NED, m.
    pub position_ned_m: [f64; 3],
    /// Attitude `[w, x, y, z]`, body FRD to NED.
    pub attitude: [f64; 4],
    /// Each rotor's command, 0..1, in [`VehicleModel::rotors`]' order (empty when unknown).
    pub motors: Vec<f64>,
    /// Each rotor stopped while the vehicle is armed (its ESC reads 0 rpm), same order.
    pub rotor_failed: Vec<bool>,
    /// PX4's mode name, empty when unknown.
    pub mode: String,
    pub armed: bool,
    /// A failsafe is acting.
    pub failsafe: bool,
}

/// What happened at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    Mode,
    Arming,
    Failsafe,
    Fault,
    ItemReached,
    Text,
}

/// An event of a flight (a replay jumps to them; a live view lists them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub t_s: f64,
    pub system_id: u8,
    pub kind: EventKind,
    pub text: String,
}

/// One fence region as drawn: its outline on the ground (a circle as a polygon).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FenceOutline {
    /// The vehicle must stay inside (else outside).
    pub inclusion: bool,
    /// The vertices, from home, NED, m (the page closes the loop).
    pub ned_m: Vec<[f64; 3]>,
}

/// The plan the vehicle holds: the mission's points in the order they are flown, the
/// fence's regions and the rally points, from home, NED, m.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Mission {
    pub waypoints_ned_m: Vec<[f64; 3]>,
    pub fence: Vec<FenceOutline>,
    pub rally_ned_m: Vec<[f64; 3]>,
}

/// One vehicle's plan, drawn in the frame its samples are in (a live page may show
/// vehicles whose homes differ).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VehicleMission {
    pub system_id: u8,
    pub mission: Mission,
}

/// Where a live page's frame is: the geodetic point every NED position it draws is measured
/// from (WGS-84 degrees, metres above mean sea level). A launcher joining the page measures
/// its vehicle and plan from it, so vehicles whose homes differ are drawn where they are.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Home {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_amsl_m: f64,
}

/// What a page is, as `/config.json` says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PageKind {
    Replay,
    Live,
}

/// `/config.json`: the page's kind and, for a live page, its home.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PageConfig {
    pub kind: PageKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home: Option<Home>,
}

/// One vehicle's recorded flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    pub vehicle: VehicleModel,
    /// Increasing in time.
    pub samples: Vec<Sample>,
    /// The plan it flew, from its home.
    pub mission: Mission,
}

/// Everything a replay page is given at start.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub tracks: Vec<Track>,
    /// Sorted by time.
    pub events: Vec<Event>,
}

/// What a launcher joining another's live view (`sitl --view-join`) posts to it, at most at
/// the page's rate: its vehicle once, then the latest state and the events since, and its
/// plan whenever it changes (and again on every new connection).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Publish {
    #[serde(default)]
    pub vehicle: Option<VehicleModel>,
    #[serde(default)]
    pub sample: Option<Sample>,
    #[serde(default)]
    pub events: Vec<Event>,
    #[serde(default)]
    pub mission: Option<VehicleMission>,
}
