//! The filtered derivative both D terms use (rate loop on the gyro, velocity loop on the
//! velocity): a backward difference through a first-order low-pass.

use std::f64::consts::PI;

use nalgebra::Vector3;

/// The low-passed time derivative of a 3-vector signal.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FilteredDerivative {
    previous: Option<Vector3<f64>>,
    value: Vector3<f64>,
}

impl FilteredDerivative {
    /// Feed the next sample `dt_s` after the previous one; returns the filtered derivative.
    /// The first sample, a non-positive or non-finite `dt_s`, or a non-finite sample leave
    /// the output unchanged (zero after a reset), so a glitch never reaches a D term; a
    /// non-finite sample also restarts the difference, which must not span the glitch.
    pub fn update(&mut self, x: Vector3<f64>, dt_s: f64, cutoff_hz: f64) -> Vector3<f64> {
        if !x.iter().all(|v| v.is_finite()) {
            self.previous = None;
            return self.value;
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return self.value;
        }
        if let Some(prev) = self.previous {
            let raw = (x - prev) / dt_s;
            // Discretized RC filter; a cutoff of 0 (or nonsense) means no filtering.
            let alpha = if cutoff_hz.is_finite() && cutoff_hz > 0.0 {
                dt_s / (dt_s + 1.0 / (2.0 * PI * cutoff_hz))
            } else {
                1.0
            };
            self.value += (raw - self.value) * alpha;
        }
        self.previous = Some(x);
        self.value
    }

    /// The filtered derivative as of the latest sample (zero after a reset).
    pub fn value(&self) -> Vector3<f64> {
        self.value
    }

    /// Forget the history: the next sample starts a new difference.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_converges_to_its_slope_and_glitches_are_ignored() {
        let mut d = FilteredDerivative::default();
        let dt = 0.004;
        let mut out = Vector3::zeros();
        for k in 0..200 {
            let t = k as f64 * dt;
            out = d.update(Vector3::new(2.0 * t, -t, 0.0), dt, 30.0);
        }
        assert!((out - Vector3::new(2.0, -1.0, 0.0)).norm() < 1e-9);
        assert_eq!(d.update(Vector3::new(f64::NAN, 0.0, 0.0), dt, 30.0), out);
        assert_eq!(d.update(Vector3::zeros(), 0.0, 30.0), out);
        // The glitch restarted the difference: the next sample does not span it.
        assert_eq!(d.update(Vector3::new(9.0, 9.0, 9.0), dt, 30.0), out);
        d.reset();
        assert_eq!(
            d.update(Vector3::new(5.0, 5.0, 5.0), dt, 30.0),
            Vector3::zeros()
        );
    }
}
