//! The frame feed: after each HIL frame, what each side knows, handed to whatever records or
//! shows it (flight logs, the 3-D view) — one call per frame from the plant process, the
//! autopilot process and the in-process loop alike. A sink maps core types to its own
//! format, as the HIL edges map them to MAVLink; nothing is computed for it unless it asks.

use autopilot::flight::FlightCore;
use autopilot::sensors::{EscReport, SensorInput};
use autopilot::vehicle::Vehicle;
use sim_plant::Plant;
use sim_plant::sensors::SensorFrame;

/// The plant after it sampled a frame: its truth (`plant.truth()`) and fault state
/// (`plant.faults()`) as of the frame's instant, and the samples sent.
pub struct PlantFrame<'a> {
    pub plant: &'a Plant,
    pub sensors: &'a SensorFrame,
}

/// The autopilot after it stepped a frame: the input, the flight core's trace and estimate,
/// and the whole vehicle's status when a whole vehicle flies.
pub struct AutopilotFrame<'a> {
    pub input: &'a SensorInput,
    /// The ESCs' report that came with the frame, if one did.
    pub esc: Option<&'a EscReport>,
    pub core: &'a FlightCore,
    pub vehicle: Option<&'a Vehicle>,
}

/// Something fed once per frame by each side that runs here.
pub trait FrameSink {
    /// The plant sampled and sent a frame.
    fn plant_frame(&mut self, _frame: &PlantFrame) {}
    /// The autopilot stepped a frame (repeats of a frame are not stepped, so not fed).
    fn autopilot_frame(&mut self, _frame: &AutopilotFrame) {}
}

/// The sink that takes nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFeed;

impl FrameSink for NoFeed {}
