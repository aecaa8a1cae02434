//! Mean wind plus Dryden turbulence, MIL-F-8785C low-altitude form (also MIL-HDBK-1797).
//!
//! Scales (altitude h in feet AGL, floored at 10 ft and capped at 1000 ft):
//! σ_w = 0.1·W20, σ_u = σ_v = σ_w / (0.177 + 0.000823·h)^0.4,
//! L_w = h, L_u = L_v = h / (0.177 + 0.000823·h)^1.2.
//! The floor is PX4's and MATLAB's. Above the cap the 1000 ft values hold (σ_u = σ_v = σ_w,
//! L = 1000 ft) in place of the standard's medium/high-altitude model (L = 1750 ft, σ from its
//! exceedance chart), which a low-flying multicopter does not reach.
//! Spectra: H_u = σ_u·√(2L_u/πV) / (1 + τ_u s) and
//! H_v = σ_v·√(L_v/πV)·(1 + √3·τ_v s) / (1 + τ_v s)² (H_w likewise), τ = L/V.
//!
//! Discretization, exact for any dt: each axis is a linear system driven by white noise, and
//! its state is advanced with the exact transition Φ = e^{A·dt} and the exact process-noise
//! covariance Q = P∞ − Φ·P∞·Φᵀ (Van Loan's integral for a stationary process), so the
//! sampled sequence has the continuous process's variance and autocorrelation at every dt.
//! States are kept normalised to unit variance and scaled by σ on output, so a change of
//! altitude rescales the gust at once. The second-order filter is realised as two cascaded
//! lags z₁ = w/(1+τs), z₂ = z₁/(1+τs) with output (1+√3τs)·z₂ = √3·z₁ + (1−√3)·z₂, whose
//! variance is 2 when Var z₁ = 1 (hence the 1/√2). The states advance once per 10 ms of
//! accumulated dt (once per call when calls are further apart) and the gust is held in
//! between, which keeps a 1 kHz caller's cost to a few nanoseconds per call.

use std::str::FromStr;

use nalgebra::Vector3;

use crate::rng::{self, Rng};

/// Feet per metre (the MIL-F-8785C formulas take feet).
const FT_PER_M: f64 = 1.0 / 0.3048;
/// Metres per second per knot.
const MPS_PER_KT: f64 = 1852.0 / 3600.0;
/// The low-altitude model's floor and ceiling, ft AGL.
const MIN_ALT_FT: f64 = 10.0;
const MAX_ALT_FT: f64 = 1000.0;
/// Airspeed floor, m/s: Dryden's time scales are L/V, infinite in a hover.
const MIN_AIRSPEED_MPS: f64 = 1.0;
/// Below this horizontal mean wind, m/s, the u axis points north.
const CALM_MPS: f64 = 1e-6;
/// Turbulence update period, s; the gust is held in between. 100 Hz is ten times faster
/// than the shortest Dryden time scale met in practice (τ_w = L_w/V ≥ 3 m / 30 m/s) and a
/// tenth of the cost of updating at the 1 kHz physics rate; the exact discretization keeps
/// the variance and correlation right at this or any step.
const UPDATE_PERIOD_S: f64 = 0.01;
/// Slack on the period, s, so that ten float-summed 1 ms steps count as 10 ms.
const PERIOD_SLACK_S: f64 = 1e-7;

/// Turbulence intensity, by MIL-F-8785C's wind speed at 20 ft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Gusts {
    #[default]
    None,
    Light,
    Moderate,
    Severe,
}

impl Gusts {
    /// W20 in m/s: 15, 30 and 45 kt (MIL-F-8785C light, moderate, severe).
    fn w20_mps(self) -> f64 {
        let kt = match self {
            Gusts::None => 0.0,
            Gusts::Light => 15.0,
            Gusts::Moderate => 30.0,
            Gusts::Severe => 45.0,
        };
        kt * MPS_PER_KT
    }
}

/// A gust intensity name other than none, light, moderate or severe.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown gust intensity {0:?} (expected none, light, moderate or severe)")]
pub struct ParseGustsError(pub String);

impl FromStr for Gusts {
    type Err = ParseGustsError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "none" => Ok(Gusts::None),
            "light" => Ok(Gusts::Light),
            "moderate" => Ok(Gusts::Moderate),
            "severe" => Ok(Gusts::Severe),
            _ => Err(ParseGustsError(s.to_owned())),
        }
    }
}

/// What the user asks for: the mean wind (the air's velocity, NED, m/s, "toward") and gusts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindConfig {
    pub mean_ned_mps: Vector3<f64>,
    pub gusts: Gusts,
}

/// Exact one-step coefficients of the unit-variance lag pair for ε = dt/τ.
#[derive(Debug, Clone, Copy, Default)]
struct Lag {
    /// e^{−ε}: both diagonal entries of Φ.
    a: f64,
    /// ε·e^{−ε}: Φ's coupling of z₁ into z₂.
    b: f64,
    /// Cholesky factor of Q: z₁'s drive, and z₂'s drives from the two normals.
    l11: f64,
    l21: f64,
    l22: f64,
}

impl Lag {
    fn new(eps: f64) -> Self {
        // Beyond ε ≈ 40 the step is fully decorrelated; the cap keeps ε·e^{−ε} finite.
        let eps = eps.min(1e3);
        let a = (-eps).exp();
        let b = eps * a;
        // Q = P∞ − ΦP∞Φᵀ with P∞ = [[1, ½], [½, ½]], written with expm1 so that it keeps
        // its precision when ε is tiny (1 ms steps against a 300 s time scale).
        let q11 = -(-2.0 * eps).exp_m1();
        let q12 = 0.5 * q11 - eps * a * a;
        let q22 = q12 - eps * eps * a * a;
        let l11 = q11.sqrt();
        let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
        let l22 = (q22 - l21 * l21).max(0.0).sqrt();
        Self {
            a,
            b,
            l11,
            l21,
            l22,
        }
    }
}

/// Scales for one (dt, altitude, airspeed), recomputed only when one of them changes.
#[derive(Debug, Clone, Copy, Default)]
struct Scales {
    key: [f64; 3],
    sigma_uv_mps: f64,
    sigma_w_mps: f64,
    lag_uv: Lag,
    lag_w: Lag,
}

/// The wind model: mean wind plus three Dryden channels, each with its own state.
#[derive(Debug, Clone)]
pub struct Wind {
    mean_ned_mps: Vector3<f64>,
    w20_mps: f64,
    /// Unit vectors of the turbulence axes u (along the mean wind) and v (90° to its right);
    /// w is along NED down.
    u_axis: Vector3<f64>,
    v_axis: Vector3<f64>,
    rng: Rng,
    z_u: f64,
    z_v: [f64; 2],
    z_w: [f64; 2],
    scales: Scales,
    /// Time not yet applied to the turbulence states, s.
    pending_s: f64,
    current_ned_mps: Vector3<f64>,
}

/// A draw from the pair's stationary law (Var z₁ = 1, Cov = ½, Var z₂ = ½), so the
/// turbulence is stationary from t = 0.
fn stationary_pair(rng: &mut Rng) -> [f64; 2] {
    let n1 = rng::normal(rng);
    let n2 = rng::normal(rng);
    [n1, 0.5 * (n1 + n2)]
}

impl Wind {
    /// A wind model; its turbulence draws from the wind stream of `seed`.
    pub fn new(config: WindConfig, seed: u64) -> Wind {
        let horizontal = Vector3::new(config.mean_ned_mps.x, config.mean_ned_mps.y, 0.0);
        let u_axis = if horizontal.norm() > CALM_MPS {
            horizontal.normalize()
        } else {
            Vector3::x()
        };
        let v_axis = Vector3::new(-u_axis.y, u_axis.x, 0.0);
        let mut rng = rng::stream(seed, rng::STREAM_WIND);
        let (z_u, z_v, z_w) = if config.gusts == Gusts::None {
            (0.0, [0.0; 2], [0.0; 2])
        } else {
            (
                rng::normal(&mut rng),
                stationary_pair(&mut rng),
                stationary_pair(&mut rng),
            )
        };
        Wind {
            mean_ned_mps: config.mean_ned_mps,
            w20_mps: config.gusts.w20_mps(),
            u_axis,
            v_axis,
            rng,
            z_u,
            z_v,
            z_w,
            scales: Scales {
                key: [f64::NAN; 3],
                ..Scales::default()
            },
            // The first step updates at once, so the output carries turbulence from t = 0.
            pending_s: UPDATE_PERIOD_S,
            current_ned_mps: config.mean_ned_mps,
        }
    }

    /// Whether there is turbulence: without it the air is the mean wind, whatever the
    /// airspeed.
    pub fn is_turbulent(&self) -> bool {
        self.w20_mps != 0.0
    }

    /// Advances time by `dt_s` at `alt_agl_m` and `airspeed_mps`; returns the air's velocity,
    /// NED, m/s (mean + turbulence).
    pub fn step(&mut self, dt_s: f64, alt_agl_m: f64, airspeed_mps: f64) -> Vector3<f64> {
        if self.w20_mps == 0.0 {
            return self.mean_ned_mps;
        }
        self.pending_s += dt_s.max(0.0);
        if self.pending_s < UPDATE_PERIOD_S - PERIOD_SLACK_S {
            return self.current_ned_mps;
        }
        let dt_s = std::mem::take(&mut self.pending_s);
        // NaN inputs degrade to the floors (f64::max returns the non-NaN operand).
        let h_ft = (alt_agl_m * FT_PER_M).max(MIN_ALT_FT);
        let key = [
            dt_s,
            h_ft.min(MAX_ALT_FT),
            airspeed_mps.max(MIN_AIRSPEED_MPS),
        ];
        if key != self.scales.key {
            self.scales = self.scales_for(key);
        }
        let s = self.scales;
        let n = [(); 5].map(|_| rng::normal(&mut self.rng));
        self.z_u = s.lag_uv.a * self.z_u + s.lag_uv.l11 * n[0];
        advance_pair(&mut self.z_v, &s.lag_uv, n[1], n[2]);
        advance_pair(&mut self.z_w, &s.lag_w, n[3], n[4]);
        let u = s.sigma_uv_mps * self.z_u;
        let v = s.sigma_uv_mps * pair_output(&self.z_v);
        let w = s.sigma_w_mps * pair_output(&self.z_w);
        self.current_ned_mps =
            self.mean_ned_mps + self.u_axis * u + self.v_axis * v + Vector3::new(0.0, 0.0, w);
        self.current_ned_mps
    }

    /// The air's velocity returned by the last step (the mean wind before the first).
    pub fn current_ned_mps(&self) -> Vector3<f64> {
        self.current_ned_mps
    }

    fn scales_for(&self, key: [f64; 3]) -> Scales {
        let [dt_s, h_ft, v_mps] = key;
        // (0.177 + 0.000823 h)^0.4 and its cube, the ^1.2 of the length scale.
        let p = (0.177 + 0.000_823 * h_ft).powf(0.4);
        let sigma_w_mps = 0.1 * self.w20_mps;
        let l_uv_m = h_ft / (p * p * p) / FT_PER_M;
        let l_w_m = h_ft / FT_PER_M;
        Scales {
            key,
            sigma_uv_mps: sigma_w_mps / p,
            sigma_w_mps,
            lag_uv: Lag::new(dt_s * v_mps / l_uv_m),
            lag_w: Lag::new(dt_s * v_mps / l_w_m),
        }
    }
}

/// One exact step of the lag pair: z ← Φz + L·n.
#[inline]
fn advance_pair(z: &mut [f64; 2], lag: &Lag, n1: f64, n2: f64) {
    let z1 = lag.a * z[0] + lag.l11 * n1;
    let z2 = lag.b * z[0] + lag.a * z[1] + lag.l21 * n1 + lag.l22 * n2;
    *z = [z1, z2];
}

/// The unit-variance output of the second-order Dryden filter.
#[inline]
fn pair_output(z: &[f64; 2]) -> f64 {
    const SQRT3: f64 = 1.732_050_807_568_877_2;
    (SQRT3 * z[0] + (1.0 - SQRT3) * z[1]) * std::f64::consts::FRAC_1_SQRT_2
}

#[cfg(test)]
mod tests {
    use super::*;

    const MEAN: Vector3<f64> = Vector3::new(3.0, 4.0, 0.5);

    fn moderate() -> WindConfig {
        WindConfig {
            mean_ned_mps: MEAN,
            gusts: Gusts::Moderate,
        }
    }

    #[test]
    fn no_gusts_is_exactly_the_mean_wind() {
        let mut wind = Wind::new(
            WindConfig {
                mean_ned_mps: MEAN,
                gusts: Gusts::None,
            },
            1,
        );
        for k in 0..1000 {
            assert_eq!(wind.step(0.001, k as f64, 10.0), MEAN);
        }
        assert_eq!(wind.current_ned_mps(), MEAN);
        assert_eq!(
            Wind::new(WindConfig::default(), 1).step(0.01, 5.0, 0.0),
            Vector3::zeros()
        );
    }

    #[test]
    fn scales_are_mil_f_8785c_low_altitude_ones() {
        // The standard's formulas worked here in feet (h floored at 10 ft, as PX4's and
        // MATLAB's Dryden models clamp it, and held at the low-altitude model's top of
        // 1000 ft above it), against the scales the model steps with: its σ as stored, its L
        // read back from its lag coefficient e^{−dt·V/L}. The statistics and spectra these
        // give are checked from outside in tests/dryden.rs.
        let (dt_s, v_mps) = (0.01, 10.0);
        for (gusts, w20_kt) in [
            (Gusts::Light, 15.0),
            (Gusts::Moderate, 30.0),
            (Gusts::Severe, 45.0),
        ] {
            for alt_m in [0.5, 2.0, 10.0, 50.0, 200.0, 400.0] {
                let h_ft = (alt_m / 0.3048_f64).clamp(10.0, 1000.0);
                let sigma_w = 0.1 * w20_kt * 1852.0 / 3600.0;
                let sigma_uv = sigma_w / (0.177 + 0.000_823 * h_ft).powf(0.4);
                let l_uv_m = 0.3048 * h_ft / (0.177 + 0.000_823 * h_ft).powf(1.2);
                let l_w_m = 0.3048 * h_ft;
                let mut wind = Wind::new(
                    WindConfig {
                        mean_ned_mps: MEAN,
                        gusts,
                    },
                    1,
                );
                wind.step(dt_s, alt_m, v_mps);
                let s = wind.scales;
                let length_m = |lag: Lag| s.key[0] * s.key[2] / -lag.a.ln();
                let got = [
                    s.sigma_uv_mps,
                    s.sigma_w_mps,
                    length_m(s.lag_uv),
                    length_m(s.lag_w),
                ];
                let want = [sigma_uv, sigma_w, l_uv_m, l_w_m];
                println!(
                    "{gusts:?} {alt_m} m: σ_uv, σ_w, L_uv, L_w {got:.4?}, standard {want:.4?}"
                );
                for (g, w) in got.iter().zip(want) {
                    assert!(
                        (g / w - 1.0).abs() < 1e-9,
                        "{gusts:?} at {alt_m} m: {got:?} against {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn same_seed_same_gusts() {
        let run = |seed| {
            let mut wind = Wind::new(moderate(), seed);
            (0..500)
                .map(|k| wind.step(0.001, 20.0 + k as f64 * 0.01, 8.0))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn gusts_parse_and_bad_inputs_stay_finite() {
        assert_eq!("Severe".parse::<Gusts>(), Ok(Gusts::Severe));
        assert_eq!("light".parse::<Gusts>(), Ok(Gusts::Light));
        assert!("gale".parse::<Gusts>().is_err());
        let mut wind = Wind::new(
            WindConfig {
                gusts: Gusts::Severe,
                ..Default::default()
            },
            3,
        );
        for (dt, h, v) in [
            (f64::NAN, 10.0, 5.0),
            (0.01, f64::NAN, f64::NAN),
            (0.0, -5.0, 0.0),
        ] {
            assert!(wind.step(dt, h, v).iter().all(|x| x.is_finite()));
        }
        assert!(wind.step(1e9, 1e9, 1e9).iter().all(|x| x.is_finite()));
    }
}
