//! Parameter identification from a flight log: what the vehicle sensed and commanded, never
//! the plant's truth.
//!
//! Known: the mass, the rotor geometry and spin, the rotor inertia J_r, the command map's
//! ω_min, ω_max and the pack's cells (the airframe given as the starting point). Fitted, each
//! by Levenberg–Marquardt ([`lm`]) on its own equation, in this order (each stage uses the
//! ones before it):
//!
//! 1. the motor time constant τ_m: the command map driven by the logged commands and pack
//!    voltage, through the first-order lag, against the ESCs' reported speeds;
//! 2. kT: the accelerometer's z against −kT·(ρ/ρ₀)·Σω²/m (ω the motor model's speeds, ρ the
//!    standard atmosphere at the barometer's pressure altitude), with an accelerometer bias;
//! 3. Ixx, Iyy: the gyro's angular acceleration against the rotors' thrust torques, with the
//!    rotors' gyroscopic torque, a rate damping, a velocity coupling and a bias;
//! 4. Izz and kQ: the yaw acceleration against the drag torque kQ·Σ s_i·ω_i² and the
//!    spin-up reaction J_r·Σ s_i·ω̇_i. J_r is known, so the spin-up torque fixes Izz and the
//!    drag torque then fixes kQ: kQ is separated from Izz through the known rotor inertia
//!    (not the ESC current, which would need the drive efficiency as well);
//! 5. one horizontal drag coefficient D, N/(m/s): the accelerometer's body x and y against
//!    −D·v/m, v the estimated velocity in body axes (near hover linear drag and rotor drag,
//!    c·Σω·v, cannot be told apart).
//!
//! The rate and drag equations are equation-error fits: both sides filtered by the same
//! zero-phase low-pass, so the gyro's noise needs no differentiating raw.

pub mod filter;
pub mod fits;
pub mod lm;
pub mod motor;
pub mod output;

use nalgebra::{UnitQuaternion, Vector3};

/// What the log holds, in SI units and the airframe's physical rotor order.
#[derive(Debug, Clone, Default)]
pub struct FlightSignals {
    /// Frame times, s: the IMU and the motor commands are on every frame.
    pub t_s: Vec<f64>,
    pub gyro_radps: Vec<Vector3<f64>>,
    /// Specific force, body FRD, m/s².
    pub accel_mps2: Vec<Vector3<f64>>,
    /// Motor commands 0..1 per frame, one per rotor.
    pub command: Vec<Vec<f64>>,
    /// ESC reports: time, s, and each rotor's speed, rad/s.
    pub esc: Vec<(f64, Vec<f64>)>,
    /// Pack voltage, (s, V).
    pub battery_v: Vec<(f64, f64)>,
    /// Barometric pressure, (s, Pa).
    pub pressure_pa: Vec<(f64, f64)>,
    /// Estimated NED velocity and attitude, with their time.
    pub velocity: Vec<(f64, Vector3<f64>, UnitQuaternion<f64>)>,
    /// Whether each frame is in the air, clear of the ground.
    pub airborne: Vec<bool>,
}

/// Why identification refused or failed: one line each.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentError {
    #[error("the log has no {0}")]
    Missing(&'static str),
    #[error("the log has only {0:.1} s of airborne flight with motor commands; 20 s needed")]
    TooShort(f64),
    #[error("the log's {0} do not match the airframe's {1} rotors")]
    RotorCount(&'static str, usize),
    #[error("{stage}: {reason}")]
    Fit { stage: &'static str, reason: String },
}

/// One identified value.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The airframe file's key (or `horizontal_drag_n_per_mps` for the combined drag).
    pub name: &'static str,
    pub value: f64,
    /// 95 % confidence half-width.
    pub ci95: f64,
    /// The starting airframe's value.
    pub nominal: f64,
    pub unit: &'static str,
}

/// The result of [`identify`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct Identified {
    pub kt_n_per_radps2: Estimate,
    pub kq_nm_per_radps2: Estimate,
    pub ixx_kgm2: Estimate,
    pub iyy_kgm2: Estimate,
    pub izz_kgm2: Estimate,
    pub horizontal_drag_n_per_mps: Estimate,
    pub tau_motor_s: Estimate,
    /// The flight's mean density ratio ρ/ρ₀ (kT and kQ are given at sea level).
    pub density_ratio: f64,
    /// Airborne seconds used.
    pub duration_s: f64,
}

impl Identified {
    /// The values in a fixed order.
    pub fn all(&self) -> [&Estimate; 7] {
        [
            &self.kt_n_per_radps2,
            &self.kq_nm_per_radps2,
            &self.ixx_kgm2,
            &self.iyy_kgm2,
            &self.izz_kgm2,
            &self.horizontal_drag_n_per_mps,
            &self.tau_motor_s,
        ]
    }
}

/// Fits the parameters of `nominal` that the log `s` can tell (module doc).
pub fn identify(s: &FlightSignals, nominal: &airframe::Airframe) -> Result<Identified, IdentError> {
    let flight = fits::Prepared::new(s, nominal)?;
    let motor = motor::fit_tau(&flight, nominal)?;
    let speeds = motor::simulate(&flight, nominal, motor::MotorModel::of(&motor));
    fits::all(&flight, nominal, &motor, &speeds)
}
