//! `analyze margins --flown`: the rate loop's gain margin found by flying, in process.
//!
//! From a settled hover (ideal sensors, so nothing but the loop itself decides), every
//! gain of the axis's rate loop is raised together through MC_xRATE_K in steps of
//! `STEP_DB`. Each step flies from a copy of the same settled hover: a small kick to the
//! body rate, then `WINDOW_S` of flight, beside the same flight without the kick. The
//! kick's own effect on the rate (the difference of the two) is compared early and late
//! through its first difference: larger late means the oscillation grows. The flown margin is the midpoint between
//! the last step that decayed and the first that grew.

use airframe::Airframe;
use autopilot::control::TrajectorySetpoint;
use autopilot::flight::{FlightParams, Setpoint};
use nalgebra::Vector3;
use sim_plant::esc::EscLinkConfig;
use sim_plant::sensors::{SensorConfig, SensorPreset};

use super::args::AxisName;
use crate::sim::{Sim, SimOptions};

/// Gain steps, dB.
pub const STEP_DB: f64 = 0.25;
/// The highest gain tried, dB above the parameters'.
const MAX_DB: f64 = 40.0;
/// The kick to the body rate, rad/s: far from any limit of the rotors.
const KICK_RADPS: f64 = 0.002;
/// Flight per step after the kick, s.
const WINDOW_S: f64 = 1.5;
/// The early and late windows the oscillation is compared over, s after the kick.
const EARLY_S: (f64, f64) = (0.1, 0.5);
const LATE_S: (f64, f64) = (1.0, 1.5);
/// Hover before the sweep, s.
const SETTLE_S: f64 = 5.0;

/// One gain step flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlownStep {
    /// The loop gain above the parameters', dB.
    pub gain_db: f64,
    /// Late over early oscillation amplitude.
    pub growth: f64,
}

impl FlownStep {
    /// Whether the oscillation grew.
    pub fn growing(&self) -> bool {
        self.growth > 1.0
    }
}

/// The sweep's result.
#[derive(Debug, Clone, PartialEq)]
pub struct FlownMargin {
    /// Every step flown, up to the first that grew.
    pub steps: Vec<FlownStep>,
}

impl FlownMargin {
    /// Midway between the last step that decayed and the first that grew, dB; none if no
    /// step grew (or the first did: the loop is unstable as set).
    pub fn gain_margin_db(&self) -> Option<f64> {
        let first = self.steps.iter().position(FlownStep::growing)?;
        (first > 0).then(|| 0.5 * (self.steps[first - 1].gain_db + self.steps[first].gain_db))
    }
}

/// Fly the sweep for `axis` at `rate_hz` frames a second, the motor commands `delay_frames`
/// late on the ESC link.
pub(super) fn fly(
    airframe: &Airframe,
    params: &FlightParams,
    axis: AxisName,
    rate_hz: f64,
    delay_frames: u32,
) -> Result<FlownMargin, String> {
    let period_us = 1e6 / rate_hz;
    if period_us.fract().abs() > 1e-9 || period_us < 1.0 {
        return Err(format!(
            "--flown --rate {rate_hz}: a frame must last a whole number of microseconds"
        ));
    }
    let options = SimOptions {
        sensors: SensorConfig::preset(SensorPreset::Ideal),
        frame_period_us: period_us as u64,
        start_altitude_m: Some(20.0),
        esc_link: EscLinkConfig {
            delay_frames,
            dshot: false,
        },
        ..SimOptions::default()
    };
    let mut settled = Sim::with_options(airframe, airframe, params.clone(), 1, options);
    settled.set_setpoint(Setpoint::Trajectory(TrajectorySetpoint::position(
        Vector3::zeros(),
        0.0,
    )));
    settled.run_for(SETTLE_S);
    let mut steps = Vec::new();
    let mut gain_db = 0.0;
    while gain_db <= MAX_DB + 1e-9 {
        let mut p = params.clone();
        *rate_k_mut(&mut p, axis) *= 10f64.powf(gain_db / 20.0);
        let step = FlownStep {
            gain_db,
            growth: growth_after_kick(&settled, &p, axis.index(), rate_hz),
        };
        steps.push(step);
        if step.growing() {
            break;
        }
        gain_db += STEP_DB;
    }
    Ok(FlownMargin { steps })
}

/// Late over early peak of the kick's own effect on the rate, flown on `params`: the same
/// flight with and without the kick, subtracted, so what the sensors' own rhythm (a GPS fix
/// fused ten times a second) keeps ringing in a lightly damped loop cancels, and what is
/// left is the loop's answer to the kick alone. Its first difference keeps the rate loop's
/// oscillation and leaves the slow outer loops' answer out.
fn growth_after_kick(settled: &Sim, params: &FlightParams, axis: usize, rate_hz: f64) -> f64 {
    let frames = (WINDOW_S * rate_hz).round() as usize;
    let fly = |kick_radps: f64| {
        let mut sim = settled.clone();
        sim.set_core_params(params);
        let mut state = *sim.true_state();
        state.rate_body_radps[axis] += kick_radps;
        sim.plant_mut().set_state(state);
        (0..frames)
            .map(|_| {
                sim.step();
                sim.true_state().rate_body_radps[axis]
            })
            .collect::<Vec<f64>>()
    };
    let (kicked, quiet) = (fly(KICK_RADPS), fly(0.0));
    let effect: Vec<f64> = kicked.iter().zip(&quiet).map(|(k, q)| k - q).collect();
    let peak = |(from, to): (f64, f64)| {
        let (a, b) = (
            ((from * rate_hz) as usize).max(1),
            ((to * rate_hz) as usize).min(frames),
        );
        effect[a..b]
            .iter()
            .zip(&effect[a - 1..b - 1])
            .map(|(x, prev)| (x - prev).abs())
            .fold(0.0, f64::max)
    };
    let (early, late) = (peak(EARLY_S), peak(LATE_S));
    // A loop that diverged to non-finite rates grew.
    if !(early.is_finite() && late.is_finite()) {
        return f64::INFINITY;
    }
    late / early.max(f64::MIN_POSITIVE)
}

fn rate_k_mut(p: &mut FlightParams, axis: AxisName) -> &mut f64 {
    let c = &mut p.control;
    match axis {
        AxisName::Roll => &mut c.mc_rollrate_k,
        AxisName::Pitch => &mut c.mc_pitchrate_k,
        AxisName::Yaw => &mut c.mc_yawrate_k,
    }
}
