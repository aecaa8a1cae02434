//! Loop margins of the cascade on one axis (seed §23): the rate loop broken at the torque,
//! the attitude loop at the rate setpoint, the velocity loop at the acceleration setpoint,
//! each with every other loop closed as the hovering vehicle flies them (position hold
//! included), from the linearized plant with the motor lag.
//!
//! Each is given twice: continuous (the controllers' transfer functions, the plant without
//! sampling) and as flown (the plant through a zero-order hold at the controller's rate, a
//! pure delay of whole frames, and the controllers' own difference equations). What the
//! second loses against the first is what sampling, the hold and the delay cost.
//!
//! With G_ω, G_θ, G_v and G_x the plant's rate, attitude, velocity and position per unit
//! torque, C_fb and C_sp a PID's feedback and setpoint paths (`controller`), P_θ the attitude
//! gain, P_x the position gain and g gravity (a tilt θ asks for an acceleration g·θ near
//! hover), the torque feeds back through three paths:
//! - the rate: t_ω = C_fb·G_ω;
//! - the attitude: t_θ = C_sp·P_θ·G_θ;
//! - the velocity and position: t_v = C_sp·P_θ·C_v,fb·(G_v + P_x·G_x)/g (none on yaw).
//!
//! Broken at the torque, L_ω = t_ω + t_θ + t_v; at the rate setpoint, L_θ = (t_θ + t_v)/(1 +
//! t_ω); at the acceleration setpoint, L_v = t_v/(1 + t_ω + t_θ). The rate loop's margin is
//! then the one flying the vehicle has: raising every rate gain (MC_xRATE_K) scales all of
//! L_ω, which is what `analyze margins --flown` does in flight.
//!
//! The estimator is taken as exact at these frequencies (the rate loop flies the gyro; the
//! attitude and velocity estimates follow the IMU within a frame). Every loop is sampled at
//! the frame rate; the autopilot runs the position and velocity loops at 50 Hz, which at the
//! velocity loop's 0.3 Hz crossover costs about 1° more than is shown (ωT/2 for T = 20 ms).

mod controller;
mod crossings;
mod response;

use airframe::frames::GRAVITY_MPS2;
use nalgebra::Complex;

pub use controller::Pid;
pub use crossings::Margins;
pub use response::{AxisPlant, Outputs, Responses};

use super::error::AnalysisError;

/// Which loop is broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loop {
    /// At the torque: the rate PID and the plant.
    Rate,
    /// At the rate setpoint: the attitude P around the closed rate loop.
    Attitude,
    /// At the acceleration setpoint: the velocity PID around the closed attitude loop.
    Velocity,
}

impl Loop {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Loop::Rate => "rate",
            Loop::Attitude => "attitude",
            Loop::Velocity => "velocity",
        }
    }
}

/// The controllers on one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisGains {
    /// The rate PID, normalized torque per rad/s.
    pub rate: Pid,
    /// The attitude P, rad/s per rad.
    pub attitude_p: f64,
    /// The horizontal position P, m/s per m (unused on yaw).
    pub position_p: f64,
    /// The horizontal velocity PID, m/s² per m/s (none on yaw).
    pub velocity: Option<Pid>,
}

/// One point of the Bode data: L at a frequency, continuous and as flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodePoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// L(jω).
    pub continuous: Complex<f64>,
    /// L(e^{jωT}) (none above the Nyquist frequency).
    pub discrete: Option<Complex<f64>>,
}

/// A loop's margins and its Bode data.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopMargins {
    /// The loop analysed.
    pub which: Loop,
    /// Continuous.
    pub continuous: Margins,
    /// Sampled, held and delayed as flown.
    pub discrete: Margins,
    /// The sample period, s.
    pub period_s: f64,
    /// L over the band, log-spaced.
    pub bode: Vec<BodePoint>,
}

/// The lowest frequency searched, Hz.
const LO_HZ: f64 = 0.01;
/// Bode points per decade written out.
const BODE_POINTS_PER_DECADE: usize = 40;

/// The margins of `which` on the axis `plant` describes, flown by `gains` at the rate and
/// delay `responses` was built with.
pub fn loop_margins(
    responses: &Responses,
    gains: &AxisGains,
    which: Loop,
) -> Result<LoopMargins, AnalysisError> {
    check_gains(gains, which)?;
    let t = responses.period_s();
    let nyquist_hz = 0.5 / t;
    let continuous = |w: f64| {
        let g = responses.continuous(w)?;
        let rate = gains.rate.continuous(w);
        let vel = gains.velocity.map(|v| v.continuous(w).0);
        Some(assemble(which, &g, rate, gains, vel))
    };
    let discrete = |w: f64| {
        let g = responses.discrete(w)?;
        let rate = gains.rate.discrete(w, t);
        let vel = gains.velocity.map(|v| v.discrete(w, t).0);
        Some(assemble(which, &g, rate, gains, vel))
    };
    // The continuous loop is searched a decade past Nyquist (its phase crossover may lie
    // there); the sampled one up to Nyquist, past which its response folds back.
    let hi_continuous_hz = 10.0 * nyquist_hz;
    let hi_discrete_hz = nyquist_hz;
    let decades = (hi_continuous_hz / LO_HZ).log10();
    let points = (decades * BODE_POINTS_PER_DECADE as f64).round() as usize;
    let bode = (0..=points)
        .filter_map(|k| {
            let freq_hz = LO_HZ * 10f64.powf(decades * k as f64 / points as f64);
            let w = 2.0 * std::f64::consts::PI * freq_hz;
            Some(BodePoint {
                freq_hz,
                continuous: continuous(w)?,
                discrete: (freq_hz <= nyquist_hz).then(|| discrete(w)).flatten(),
            })
        })
        .collect();
    Ok(LoopMargins {
        which,
        continuous: crossings::margins(&continuous, LO_HZ, hi_continuous_hz),
        discrete: crossings::margins(&discrete, LO_HZ, hi_discrete_hz),
        period_s: t,
        bode,
    })
}

/// L of `which` from the plant's outputs and the controllers' responses at one frequency.
fn assemble(
    which: Loop,
    g: &Outputs,
    (rate_fb, rate_sp): (Complex<f64>, Complex<f64>),
    gains: &AxisGains,
    velocity_fb: Option<Complex<f64>>,
) -> Complex<f64> {
    let one = Complex::new(1.0, 0.0);
    let t_rate = rate_fb * g.rate;
    let t_att = rate_sp * gains.attitude_p * g.attitude;
    let t_vel = velocity_fb.map_or(Complex::new(0.0, 0.0), |c_v| {
        rate_sp * gains.attitude_p * c_v * (g.velocity + g.position * gains.position_p)
            / GRAVITY_MPS2
    });
    match which {
        Loop::Rate => t_rate + t_att + t_vel,
        Loop::Attitude => (t_att + t_vel) / (one + t_rate),
        Loop::Velocity => t_vel / (one + t_rate + t_att),
    }
}

fn check_gains(gains: &AxisGains, which: Loop) -> Result<(), AnalysisError> {
    let bad = |what: &str| {
        Err(AnalysisError::BadGains(format!(
            "the {what} gains are not finite numbers (cutoff ≥ 0)"
        )))
    };
    if !gains.rate.is_valid() {
        return bad("rate loop's");
    }
    if !gains.attitude_p.is_finite() {
        return bad("attitude loop's");
    }
    if !gains.position_p.is_finite() {
        return bad("position loop's");
    }
    match (which, gains.velocity) {
        (Loop::Velocity, None) => Err(AnalysisError::BadGains(
            "this axis has no velocity loop (only roll and pitch tilt toward a velocity)".into(),
        )),
        (Loop::Velocity, Some(v)) if !v.is_valid() => bad("velocity loop's"),
        _ => Ok(()),
    }
}
