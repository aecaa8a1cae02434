//! System-identification excitation: a known signal added to the rate setpoint (or the
//! collective) while the vehicle holds a hover, as PX4's `mc_rate_control` system-ID input
//! injection does. Pure: the signal is a function of the time passed in.
//!
//! The axes are excited one after another, each for `axis_duration_s`, with a quiet
//! `gap_s` between them so each axis's response dies out before the next begins. Every
//! signal fades in and out over [`TAPER_S`] (a raised cosine), so the setpoint never jumps.

use std::f64::consts::PI;

use nalgebra::Vector3;

/// Fade-in and fade-out of every axis's signal, s.
pub const TAPER_S: f64 = 0.5;
/// The chirp's and the multisine's band, Hz: from well below the attitude loop's bandwidth
/// (so the rates are large) to past the motor lag's corner (so the lag shows).
const BAND_HZ: (f64, f64) = (0.3, 8.0);
/// Sines in the multisine.
const MULTISINE_TONES: usize = 24;
/// One doublet's pulse width, s, and its repetition period, s.
const DOUBLET_WIDTH_S: f64 = 0.3;
const DOUBLET_PERIOD_S: f64 = 2.0;

/// The shape of the signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExciteSignal {
    /// A sine sweeping the band exponentially in frequency.
    Chirp,
    /// Harmonics of the axis duration across the band, Schroeder phases (low crest factor).
    Multisine,
    /// Repeated doublets: +A for a pulse width, −A for another, then rest.
    Doublet,
}

/// What the signal is added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExciteAxis {
    Roll,
    Pitch,
    Yaw,
    /// The collective, fraction of the maximum thrust.
    Thrust,
}

impl ExciteAxis {
    /// The default amplitude: rad/s on the rate axes, fraction of the maximum thrust on
    /// the collective. Large enough to lift the response well above the sensor noise, small
    /// enough to stay far from the rotors' limits.
    pub fn default_amplitude(self) -> f64 {
        match self {
            ExciteAxis::Roll | ExciteAxis::Pitch => 2.0,
            ExciteAxis::Yaw => 2.0,
            ExciteAxis::Thrust => 0.06,
        }
    }
}

/// An identification manoeuvre: which signal, on which axes in turn, from when.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    pub signal: ExciteSignal,
    /// The axes, excited in this order.
    pub axes: Vec<ExciteAxis>,
    /// When the first axis starts, µs after lift-off (the time [`Excitation::offset`] and
    /// [`Excitation::active`] are given is counted from lift-off too).
    pub start_us: u64,
    /// How long each axis is excited, s.
    pub axis_duration_s: f64,
    /// The quiet time between axes, s.
    pub gap_s: f64,
}

/// What the excitation adds on a frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExciteOffset {
    /// Added to the body-rate setpoint, rad/s FRD.
    pub rate_radps: Vector3<f64>,
    /// Added to the collective, fraction of the maximum thrust.
    pub thrust_norm: f64,
}

impl Excitation {
    /// When the last axis ends, µs after lift-off.
    pub fn end_us(&self) -> u64 {
        let n = self.axes.len() as f64;
        let total_s = n * self.axis_duration_s + (n - 1.0).max(0.0) * self.gap_s;
        self.start_us + (total_s * 1e6) as u64
    }

    /// The axis being excited at `time_us` and the time into it, s (`None` before, between
    /// and after the axes).
    pub fn active(&self, time_us: u64) -> Option<(ExciteAxis, f64)> {
        if time_us < self.start_us {
            return None;
        }
        let t = (time_us - self.start_us) as f64 * 1e-6;
        let slot = self.axis_duration_s + self.gap_s;
        let k = (t / slot).floor() as usize;
        let into = t - k as f64 * slot;
        let axis = *self.axes.get(k)?;
        (into < self.axis_duration_s).then_some((axis, into))
    }

    /// What to add to the setpoints at `time_us`.
    pub fn offset(&self, time_us: u64) -> ExciteOffset {
        let mut out = ExciteOffset::default();
        let Some((axis, t)) = self.active(time_us) else {
            return out;
        };
        let v = axis.default_amplitude()
            * taper(t, self.axis_duration_s)
            * unit_signal(self.signal, t, self.axis_duration_s);
        match axis {
            ExciteAxis::Roll => out.rate_radps.x = v,
            ExciteAxis::Pitch => out.rate_radps.y = v,
            ExciteAxis::Yaw => out.rate_radps.z = v,
            ExciteAxis::Thrust => out.thrust_norm = v,
        }
        out
    }
}

/// The raised-cosine fade in and out over [`TAPER_S`] of a `duration_s` window.
fn taper(t: f64, duration_s: f64) -> f64 {
    let edge = t.min(duration_s - t).max(0.0);
    if edge >= TAPER_S {
        1.0
    } else {
        0.5 * (1.0 - (PI * edge / TAPER_S).cos())
    }
}

/// The signal with unit peak (about unit, for the multisine), `t` s into a `duration_s`
/// window.
fn unit_signal(signal: ExciteSignal, t: f64, duration_s: f64) -> f64 {
    let (f0, f1) = BAND_HZ;
    match signal {
        ExciteSignal::Chirp => {
            // Exponential sweep: f(t) = f0·(f1/f0)^(t/T), phase the integral of 2π f.
            let k = (f1 / f0).ln() / duration_s;
            (2.0 * PI * f0 * ((k * t).exp() - 1.0) / k).sin()
        }
        ExciteSignal::Multisine => {
            // Distinct harmonics of 1/T spread log-evenly across the band (so each completes
            // whole cycles in the window), Schroeder's phases; divided by 2√N, which puts
            // the peak near 1.5 (log-spaced tones keep Schroeder's low crest factor only in
            // part).
            let base = 1.0 / duration_s;
            let n = MULTISINE_TONES;
            let (mut sum, mut last) = (0.0, 0.0);
            for k in 0..n {
                let f = f0 * (f1 / f0).powf(k as f64 / (n - 1) as f64);
                let harmonic = (f / base).round().max(last + 1.0);
                last = harmonic;
                let phase = -PI * (k * (k + 1)) as f64 / n as f64;
                sum += (2.0 * PI * harmonic * base * t + phase).sin();
            }
            sum / (2.0 * (n as f64).sqrt())
        }
        ExciteSignal::Doublet => {
            let p = t % DOUBLET_PERIOD_S;
            if p < DOUBLET_WIDTH_S {
                1.0
            } else if p < 2.0 * DOUBLET_WIDTH_S {
                -1.0
            } else {
                0.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roll_then_thrust(signal: ExciteSignal) -> Excitation {
        Excitation {
            signal,
            axes: vec![ExciteAxis::Roll, ExciteAxis::Thrust],
            start_us: 10_000_000,
            axis_duration_s: 10.0,
            gap_s: 2.0,
        }
    }

    #[test]
    fn axes_take_turns_with_quiet_gaps() {
        let e = roll_then_thrust(ExciteSignal::Chirp);
        assert_eq!(e.active(9_999_999), None);
        assert_eq!(e.active(15_000_000).map(|a| a.0), Some(ExciteAxis::Roll));
        assert_eq!(e.active(21_000_000), None);
        assert_eq!(e.active(23_000_000).map(|a| a.0), Some(ExciteAxis::Thrust));
        assert_eq!(e.end_us(), 32_000_000);
        assert_eq!(e.active(32_000_001), None);
        let o = e.offset(25_000_000);
        assert_eq!(o.rate_radps, Vector3::zeros());
        assert!(o.thrust_norm.abs() <= ExciteAxis::Thrust.default_amplitude() * 1.0001);
    }

    #[test]
    fn every_signal_starts_and_ends_at_zero_and_stays_bounded() {
        for s in [
            ExciteSignal::Chirp,
            ExciteSignal::Multisine,
            ExciteSignal::Doublet,
        ] {
            let e = roll_then_thrust(s);
            assert_eq!(e.offset(10_000_000).rate_radps.x, 0.0, "{s:?}");
            assert!(e.offset(19_999_000).rate_radps.x.abs() < 1e-3, "{s:?}");
            let peak = (0..10_000)
                .map(|i| e.offset(10_000_000 + i * 1000).rate_radps.x.abs())
                .fold(0.0, f64::max);
            let a = ExciteAxis::Roll.default_amplitude();
            assert!(peak > 0.5 * a && peak < 2.5 * a, "{s:?}: peak {peak}");
        }
    }
}
