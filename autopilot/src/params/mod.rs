//! Every parameter of the vehicle, declared once: name (PX4's where PX4 has the same
//! parameter, at most 16 characters), type, unit, range and a one-line meaning, with how it
//! reads and writes the typed parameter structs. Defaults are the structs' `Default`s, so a
//! default lives in one place, beside the reasoning for it.
//!
//! The MAVLink parameter service and the parameter file both work through [`ParamStore`].
//! Pure: no I/O.

mod commander;
mod control;
mod def;
mod ekf;
mod error;
mod manual;
mod navigator;
mod store;
mod system;
#[cfg(test)]
mod tests;

pub use error::ParamError;
pub use store::ParamStore;

use crate::commander::CommanderParams;
use crate::flight::FlightParams;
use crate::navigator::NavigatorParams;
use crate::vehicle::ManualParams;

/// The names of the controllers' parameters: the table's rows that set `ControlParams`.
pub fn control_param_names() -> impl Iterator<Item = &'static str> {
    control::DEFS.iter().map(|d| d.info.name)
}

/// How a parameter is typed on the wire and in files (PX4 has exactly these two).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    /// A 32-bit signed integer (PX4's `int32`, also its booleans and enums).
    Int32,
    /// A 32-bit float on the wire (stored as f64 here).
    Float,
}

/// What a parameter is: the part of the table a ground station or a file reader needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamInfo {
    /// PX4's name where PX4 has the parameter; at most 16 characters.
    pub name: &'static str,
    /// Integer or float.
    pub ty: ParamType,
    /// Unit as PX4 writes it ("m/s", "deg", "norm"); empty when unitless.
    pub unit: &'static str,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// For an enum whose numbering has gaps (PX4 retired a value, or this build lacks one),
    /// the only values accepted; empty: every value from `min` to `max`.
    pub values: &'static [f64],
    /// One line: what the parameter does.
    pub description: &'static str,
}

/// System parameters a ground station reads; nothing in the cores acts on them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemParams {
    /// `SYS_AUTOSTART`: airframe id; 4001 is PX4's generic quadcopter (QGC shows it).
    pub sys_autostart: i32,
    /// `MAV_SYS_ID`: MAVLink system id, informational (the instance number sets the real
    /// one: `--instance I` is system I+1).
    pub mav_sys_id: i32,
}

impl Default for SystemParams {
    fn default() -> Self {
        Self {
            sys_autostart: 4001,
            mav_sys_id: 1,
        }
    }
}

/// Every typed parameter struct of the vehicle.
#[derive(Debug, Clone, Default)]
pub struct VehicleParams {
    /// Estimator and controllers.
    pub flight: FlightParams,
    /// Modes, arming and failsafes.
    pub commander: CommanderParams,
    /// Auto-mode trajectories and missions.
    pub navigator: NavigatorParams,
    /// What the pilot's sticks command in POSCTL and ALTCTL.
    pub manual: ManualParams,
    /// What a ground station reads about the system.
    pub system: SystemParams,
}

impl VehicleParams {
    /// The defaults for `airframe`: the structs' with the airframe file's `[params]` over
    /// them ([`ParamStore::for_airframe`]).
    pub fn for_airframe(airframe: &airframe::Airframe) -> Result<Self, ParamError> {
        ParamStore::for_airframe(airframe).map(|s| s.params().clone())
    }
}
