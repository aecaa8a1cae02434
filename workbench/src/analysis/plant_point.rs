//! The plant as the analyses see it: the airframe's `sim_plant` model, evaluated far above
//! the ground (ground effect and contact out of range) in still air at sea-level ISA density
//! (ρ/ρ₀ = 1; the battery does not enter the derivative), so an operating point depends only
//! on attitude, velocity, body rates and rotor speeds.

use airframe::Airframe;
use nalgebra::{UnitQuaternion, Vector3};
use sim_plant::dynamics::{Inputs, Model, State, derivative};

/// Height of every operating point above the ground plane: far beyond one rotor diameter
/// plus the farthest hub, so neither ground effect nor the gear acts.
pub const ANALYSIS_ALTITUDE_M: f64 = 100.0;

/// The airframe and its plant model, arranged for the analyses.
#[derive(Debug, Clone)]
pub struct AnalysisPlant {
    /// The airframe as loaded (names, limits, geometry).
    pub airframe: Airframe,
    /// The plant's model of it, with the airframe's own effects switched as the file says.
    pub model: Model,
}

impl AnalysisPlant {
    /// The plant with the airframe's own effects (rotor drag, rotational drag, …).
    pub fn new(airframe: &Airframe) -> AnalysisPlant {
        AnalysisPlant {
            airframe: airframe.clone(),
            model: Model::new(airframe, airframe.effects),
        }
    }

    /// Number of rotors.
    pub fn rotor_count(&self) -> usize {
        self.model.rotor_count
    }

    /// The plant state with this attitude, NED velocity, body rates and rotor speeds.
    pub fn state(
        &self,
        att: &UnitQuaternion<f64>,
        vel_ned_mps: &Vector3<f64>,
        rate_body_radps: &Vector3<f64>,
        rotor_radps: &[f64],
    ) -> State {
        let mut x = State::at_rest(Vector3::new(0.0, 0.0, -ANALYSIS_ALTITUDE_M));
        x.att = *att.quaternion();
        x.vel_body_mps = att.inverse_transform_vector(vel_ned_mps);
        x.rate_body_radps = *rate_body_radps;
        x.rotor_radps[..rotor_radps.len()].copy_from_slice(rotor_radps);
        x
    }

    /// The plant's derivative at `x` with rotor speed commands `cmd_radps` (physical order).
    pub fn derivative(&self, x: &State, cmd_radps: &[f64]) -> State {
        let mut cmd = [0.0; airframe::MAX_ROTORS];
        cmd[..cmd_radps.len()].copy_from_slice(cmd_radps);
        let mut d = State::zero();
        derivative(&self.model, x, &Inputs::new(cmd), &mut d);
        d
    }

    /// The physical rotor names M1..Mn.
    pub fn rotor_names(&self) -> Vec<String> {
        self.airframe
            .rotors
            .iter()
            .map(|r| r.name.clone())
            .collect()
    }
}
