//! The motor stage: τ_m from the commands, the pack voltage and the ESCs' speeds.
//!
//! The command map is SPEC §3's, ω_c = ω_min + u·(k·ω_max·V/V_full − ω_min), V_full = 4.2 V a
//! cell; the motor lags it to first order, ω̇ = (ω_c − ω)/τ_m. k is fitted with τ_m: the
//! logged pack voltage is the power module's, not the voltage at the ESCs under load (1–2 %
//! apart at hover), and the ESCs' speeds calibrate the difference. A command answers its frame
//! and holds until the next one, so over a frame the lag is solved exactly:
//! ω_{k+1} = ω_c,k + (ω_k − ω_c,k)·e^(−Δt/τ_m).

use nalgebra::DVector;

use super::IdentError;
use super::fits::Prepared;
use super::lm::{self, Fit};

/// The full-charge cell voltage the command map's top speed is quoted at, V.
const CELL_FULL_V: f64 = 4.2;

/// The motor model's parameters: τ_m, s, and the top speed's scale k.
#[derive(Debug, Clone, Copy)]
pub struct MotorModel {
    pub tau_s: f64,
    pub top_scale: f64,
}

impl MotorModel {
    /// The model of a fit's parameters.
    pub fn of(fit: &Fit) -> MotorModel {
        MotorModel {
            tau_s: fit.x[0],
            top_scale: fit.x[1],
        }
    }
}

/// Each rotor's modelled speed on each frame of the flight, rad/s: `[frame][rotor]`,
/// started from the first ESC report.
pub fn simulate(f: &Prepared, a: &airframe::Airframe, model: MotorModel) -> Vec<Vec<f64>> {
    let tau_s = model.tau_s;
    let v_full = CELL_FULL_V * a.battery.cells as f64;
    let (w_min, w_max) = (a.rotor.omega_min_radps, a.rotor.omega_max_radps);
    let (k_start, ref first) = f.esc[0];
    let mut w = first.clone();
    let mut out = Vec::with_capacity(f.t_s.len());
    for k in 0..f.t_s.len() {
        if k < k_start {
            out.push(first.clone());
            continue;
        }
        out.push(w.clone());
        let dt = f.t_s.get(k + 1).map_or(f.dt_s, |t| t - f.t_s[k]);
        let decay = (-dt / tau_s).exp();
        let top = model.top_scale * w_max * f.voltage_v[k] / v_full;
        for (i, wi) in w.iter_mut().enumerate() {
            let u = f.command[k][i].clamp(0.0, 1.0);
            let wc = w_min + u * (top - w_min);
            *wi = wc + (*wi - wc) * decay;
        }
    }
    out
}

/// τ_m and k by LM: the modelled speeds against every ESC report after the first.
pub fn fit_tau(f: &Prepared, a: &airframe::Airframe) -> Result<Fit, IdentError> {
    let residuals = |x: &DVector<f64>| {
        let model = MotorModel {
            tau_s: x[0].abs().max(1e-4),
            top_scale: x[1],
        };
        let w = simulate(f, a, model);
        let r: Vec<f64> = f.esc[1..]
            .iter()
            .flat_map(|(k, measured)| {
                let model = &w[*k];
                measured.iter().zip(model).map(|(m, w)| m - w)
            })
            .collect();
        DVector::from_vec(r)
    };
    lm::minimize(
        residuals,
        DVector::from_vec(vec![a.rotor.tau_motor_s, 1.0]),
        &DVector::from_vec(vec![a.rotor.tau_motor_s, 1.0]),
        1.0,
    )
    .map_err(|e| IdentError::Fit {
        stage: "motor time constant",
        reason: e.to_string(),
    })
}
