//! Error processes shared by the sensor models. Each caches its per-step coefficients for
//! the last step length, so a steady frame rate costs no transcendental functions.

use nalgebra::Vector3;

use crate::rng::{self, Rng};

/// A first-order Gauss–Markov process x' = −x/τ + w with stationary σ, discretized exactly:
/// x ← φ·x + σ·√(1−φ²)·n with φ = e^{−dt/τ}, so its variance stays σ² at any step length.
/// τ = ∞ gives a constant, τ = 0 white noise of σ.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GaussMarkov {
    sigma: f64,
    tau_s: f64,
    dt_us: u64,
    phi: f64,
    drive: f64,
}

impl GaussMarkov {
    pub(crate) fn new(sigma: f64, tau_s: f64) -> Self {
        let mut gm = Self {
            sigma,
            tau_s,
            dt_us: u64::MAX,
            phi: 1.0,
            drive: 0.0,
        };
        gm.set_step(0);
        gm
    }

    /// A draw from the stationary law, so the process is stationary from t = 0.
    pub(crate) fn stationary3(&self, rng: &mut Rng) -> Vector3<f64> {
        if self.sigma == 0.0 {
            Vector3::zeros()
        } else {
            self.sigma * rng::normal3(rng)
        }
    }

    /// See [`Self::stationary3`].
    pub(crate) fn stationary(&self, rng: &mut Rng) -> f64 {
        if self.sigma == 0.0 {
            0.0
        } else {
            self.sigma * rng::normal(rng)
        }
    }

    fn set_step(&mut self, dt_us: u64) {
        if dt_us != self.dt_us {
            self.dt_us = dt_us;
            self.phi = (-(dt_us as f64 * 1e-6) / self.tau_s).exp();
            // 1 − φ² via expm1 keeps its precision for dt ≪ τ.
            let one_minus_phi2 = -(-2.0 * (dt_us as f64 * 1e-6) / self.tau_s).exp_m1();
            self.drive = self.sigma * one_minus_phi2.max(0.0).sqrt();
            if !self.phi.is_finite() || !self.drive.is_finite() {
                (self.phi, self.drive) = (0.0, self.sigma);
            }
        }
    }

    /// `x` advanced by `dt_us` (no draw when the drive is zero).
    pub(crate) fn step(&mut self, x: f64, dt_us: u64, rng: &mut Rng) -> f64 {
        self.set_step(dt_us);
        if self.drive == 0.0 {
            self.phi * x
        } else {
            self.phi * x + self.drive * rng::normal(rng)
        }
    }

    /// Three independent axes advanced by `dt_us`.
    pub(crate) fn step3(&mut self, x: &Vector3<f64>, dt_us: u64, rng: &mut Rng) -> Vector3<f64> {
        self.set_step(dt_us);
        if self.drive == 0.0 {
            self.phi * x
        } else {
            self.phi * x + self.drive * rng::normal3(rng)
        }
    }
}

/// A random walk x ← x + σ₁·√dt·n whose σ after 1 s is σ₁ (the exact discretization of
/// integrated white noise).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RandomWalk {
    sigma_per_sqrt_s: f64,
    dt_us: u64,
    drive: f64,
}

impl RandomWalk {
    pub(crate) fn new(sigma_per_sqrt_s: f64) -> Self {
        Self {
            sigma_per_sqrt_s,
            dt_us: 0,
            drive: 0.0,
        }
    }

    /// `x` advanced by `dt_us`.
    pub(crate) fn step(&mut self, x: f64, dt_us: u64, rng: &mut Rng) -> f64 {
        if self.sigma_per_sqrt_s == 0.0 {
            return x;
        }
        if dt_us != self.dt_us {
            self.dt_us = dt_us;
            self.drive = self.sigma_per_sqrt_s * (dt_us as f64 * 1e-6).sqrt();
        }
        x + self.drive * rng::normal(rng)
    }
}

/// A sensor's ADC: values saturate at ±`range` and are rounded to a multiple of `lsb`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Adc {
    lsb: f64,
    inv_lsb: f64,
    range: f64,
}

/// 1.5·2⁵²: adding and subtracting it rounds any |x| < 2⁵¹ to the nearest integer (ties to
/// even) in two additions under IEEE arithmetic; `f64::round` is a libm call costing more
/// than the rest of a sample on targets without SSE4.1.
const ROUNDING_MAGIC: f64 = 6_755_399_441_055_744.0;

impl Adc {
    /// An ADC of step `lsb` (0: no quantization) and full scale ±`range`.
    pub(crate) fn new(lsb: f64, range: f64) -> Self {
        Self {
            lsb,
            inv_lsb: if lsb > 0.0 { 1.0 / lsb } else { 0.0 },
            range,
        }
    }

    /// The reading of `x`.
    #[inline]
    pub(crate) fn read(&self, x: f64) -> f64 {
        let x = x.clamp(-self.range, self.range);
        if self.lsb > 0.0 {
            // |x·inv_lsb| ≤ range/lsb, far below 2⁵¹ for any real ADC.
            ((x * self.inv_lsb + ROUNDING_MAGIC) - ROUNDING_MAGIC) * self.lsb
        } else {
            x
        }
    }

    /// [`Self::read`] on each axis.
    #[inline]
    pub(crate) fn read3(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(self.read(v.x), self.read(v.y), self.read(v.z))
    }

    /// The full scale ±.
    pub(crate) fn range(&self) -> f64 {
        self.range
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_markov_keeps_its_variance_at_any_step() {
        // dt/τ from 10⁻³ to 10, over 2000 τ or more.
        for dt_us in [1_000, 100_000, 10_000_000] {
            let mut rng = rng::stream(1, 0);
            let mut gm = GaussMarkov::new(2.0, 1.0);
            let mut x = gm.stationary(&mut rng);
            let n = 2_000_000;
            let mut s2 = 0.0;
            for _ in 0..n {
                x = gm.step(x, dt_us, &mut rng);
                s2 += x * x;
            }
            let var = s2 / n as f64;
            assert!((var / 4.0 - 1.0).abs() < 0.1, "dt {dt_us} µs: var {var}");
        }
        let mut constant = GaussMarkov::new(1.0, f64::INFINITY);
        assert_eq!(constant.step(0.25, 4000, &mut rng::stream(1, 0)), 0.25);
    }

    #[test]
    fn adc_rounds_and_saturates() {
        let adc = Adc::new(0.1, 1.0);
        assert_eq!(adc.read(0.26), 3.0 * 0.1);
        assert_eq!(adc.read(-0.34), -3.0 * 0.1);
        assert_eq!(adc.read(-7.0), -1.0);
        assert_eq!(Adc::new(0.0, 1.0).read(0.123), 0.123);
        // Matches f64::round away from exact ties.
        let adc = Adc::new(4000.0 / 65_536.0, 2000.0);
        for k in 0..10_000 {
            let x = (k as f64 * 0.7371).sin() * 2100.0;
            let expect =
                ((x.clamp(-2000.0, 2000.0) / adc.lsb).round() * adc.lsb - adc.read(x)).abs();
            assert!(expect < 1e-9, "{x}");
        }
    }
}
