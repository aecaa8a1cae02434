//! Zero-phase low-pass filtering (a second-order Butterworth run forward then backward) and
//! linear interpolation of logged series onto the frames.
//!
//! Zero phase matters: the equation-error fits filter both sides of an equation of motion
//! with the same filter, which keeps the equation true only if the filter is linear and time
//! invariant — and keeps the regressors aligned with the measured rates only if it delays
//! nothing.

use std::f64::consts::PI;

/// Low-passes `x`, sampled every `dt_s`, at `cutoff_hz`: forward and backward, so with no
/// delay and a fourth-order roll-off. The ends start from the first and last samples.
pub fn zero_phase(x: &[f64], dt_s: f64, cutoff_hz: f64) -> Vec<f64> {
    let forward = butterworth2(x.iter().copied(), dt_s, cutoff_hz);
    let mut back = butterworth2(forward.into_iter().rev(), dt_s, cutoff_hz);
    back.reverse();
    back
}

/// One pass of a second-order Butterworth low-pass (bilinear transform, pre-warped).
fn butterworth2(x: impl Iterator<Item = f64>, dt_s: f64, cutoff_hz: f64) -> Vec<f64> {
    let k = (PI * cutoff_hz * dt_s).tan();
    let q = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + q * k + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - q * k + k * k) * norm;
    let mut out = Vec::new();
    let (mut x1, mut x2, mut y1, mut y2) = (f64::NAN, 0.0, 0.0, 0.0);
    for v in x {
        if x1.is_nan() {
            // Start at rest on the first value: no start-up transient.
            (x1, x2, y1, y2) = (v, v, v, v);
        }
        let y = b0 * v + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
        (x2, x1, y2, y1) = (x1, v, y1, y);
        out.push(y);
    }
    out
}

/// `series` (times ascending) linearly interpolated at each of `at`; held flat past its
/// ends. `None` when the series is empty.
pub fn interpolate(series: &[(f64, f64)], at: &[f64]) -> Option<Vec<f64>> {
    if series.is_empty() {
        return None;
    }
    let mut j = 0;
    Some(
        at.iter()
            .map(|&t| {
                while j + 1 < series.len() && series[j + 1].0 <= t {
                    j += 1;
                }
                let (t0, v0) = series[j];
                match series.get(j + 1) {
                    Some(&(t1, v1)) if t > t0 && t1 > t0 => v0 + (v1 - v0) * (t - t0) / (t1 - t0),
                    _ => v0,
                }
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_slow_signals_undelayed_and_stops_fast_ones() {
        let dt = 0.004;
        let sine = |f: f64| -> Vec<f64> {
            (0..5000)
                .map(|i| (2.0 * PI * f * i as f64 * dt).sin())
                .collect()
        };
        let slow = sine(1.0);
        let y = zero_phase(&slow, dt, 12.0);
        let worst = (1000..4000)
            .map(|i| (y[i] - slow[i]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "1 Hz through a 12 Hz filter: {worst}");
        let fast = zero_phase(&sine(60.0), dt, 12.0);
        let peak = fast[1000..4000].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak < 0.01, "60 Hz: {peak}");
    }

    #[test]
    fn interpolates_between_and_holds_past_the_ends() {
        let s = [(1.0, 10.0), (2.0, 20.0)];
        assert_eq!(
            interpolate(&s, &[0.0, 1.5, 3.0]),
            Some(vec![10.0, 15.0, 20.0])
        );
        assert_eq!(interpolate(&[], &[1.0]), None);
    }
}
