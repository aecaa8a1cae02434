//! Gyroscope and accelerometer: truth + Gauss–Markov bias + white noise, quantized and
//! saturated like a 16-bit MEMS part. Both sample on every frame; an IMU is one of each,
//! with streams of its own.

use nalgebra::Vector3;

use super::config::ImuConfig;
use super::noise::{Adc, GaussMarkov};
use crate::rng::{self, Rng};

/// Longest bias update interval, µs. The bias is advanced at most every τ/1000 and at least
/// at 10 Hz rather than every frame: with τ = 1000 s the exact Gauss–Markov step makes this
/// indistinguishable from per-frame updates, and it saves six normal draws per frame.
const MAX_BIAS_STEP_US: u64 = 100_000;

/// One triad (gyro or accelerometer) with its own random stream.
#[derive(Debug, Clone)]
pub(crate) struct Triad {
    noise_density: f64,
    adc: Adc,
    rng: Rng,
    bias: Vector3<f64>,
    bias_gm: GaussMarkov,
    bias_step_us: u64,
    bias_pending_us: u64,
    /// A constant offset on top of the bias process (a Monte Carlo draw of a mounting or
    /// calibration error): the Gauss–Markov bias decays toward zero, this does not.
    offset: Vector3<f64>,
    /// White σ per sample for the step length `dt_us` (ND/√dt), cached.
    dt_us: u64,
    white_sigma: f64,
}

impl Triad {
    /// A triad whose turn-on bias is a draw from the bias process's stationary law.
    pub(crate) fn new(config: ImuConfig, mut rng: Rng) -> Self {
        let bias_gm = GaussMarkov::new(config.bias_sigma, config.bias_tau_s);
        let bias = bias_gm.stationary3(&mut rng);
        Self {
            noise_density: config.noise_density,
            adc: Adc::new(config.lsb, config.range),
            rng,
            bias,
            bias_gm,
            bias_step_us: ((config.bias_tau_s * 1e3) as u64).min(MAX_BIAS_STEP_US),
            bias_pending_us: 0,
            offset: Vector3::zeros(),
            dt_us: 0,
            white_sigma: 0.0,
        }
    }

    /// The reading of `truth` after `dt_us` since the previous sample.
    pub(crate) fn sample(&mut self, truth: &Vector3<f64>, dt_us: u64) -> Vector3<f64> {
        if dt_us != self.dt_us {
            self.dt_us = dt_us;
            self.white_sigma = self.noise_density / (dt_us as f64 * 1e-6).sqrt();
        }
        self.bias_pending_us += dt_us;
        if self.bias_pending_us >= self.bias_step_us {
            self.bias = self
                .bias_gm
                .step3(&self.bias, self.bias_pending_us, &mut self.rng);
            self.bias_pending_us = 0;
        }
        let mut reading = truth + self.bias + self.offset;
        if self.white_sigma > 0.0 {
            reading += self.white_sigma * rng::normal3(&mut self.rng);
        }
        self.adc.read3(&reading)
    }

    /// Adds `offset` (the triad's unit, body FRD) to the constant part of its error.
    pub(crate) fn offset_bias(&mut self, offset: &Vector3<f64>) {
        self.offset += offset;
    }

    /// The full scale ±, in the triad's unit (for Garbage).
    pub(crate) fn range(&self) -> f64 {
        self.adc.range()
    }
}

/// One IMU: a gyro and an accelerometer, each with its own random stream.
#[derive(Debug, Clone)]
pub(crate) struct Imu {
    pub gyro: Triad,
    pub accel: Triad,
}

impl Imu {
    /// IMU `index` (0-based) of the run seeded with `seed`: its own turn-on biases and noise.
    pub(crate) fn new(gyro: ImuConfig, accel: ImuConfig, seed: u64, index: usize) -> Self {
        let (gyro_stream, accel_stream) = rng::imu_streams(index);
        Self {
            gyro: Triad::new(gyro, rng::stream(seed, gyro_stream)),
            accel: Triad::new(accel, rng::stream(seed, accel_stream)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::config::{SensorConfig, SensorPreset};
    use super::*;

    /// Per-axis standard deviation about the mean over `n` samples of zero truth at 250 Hz.
    fn measured_sigma(config: ImuConfig, n: usize) -> f64 {
        let mut triad = Triad::new(config, rng::stream(11, rng::STREAM_GYRO));
        let (mut s1, mut s2) = (Vector3::zeros(), Vector3::zeros());
        for _ in 0..n {
            let r = triad.sample(&Vector3::zeros(), 4000);
            s1 += r;
            s2 += r.component_mul(&r);
        }
        let var = s2 / n as f64 - (s1 / n as f64).map(|m| m * m);
        (var.sum() / 3.0).sqrt()
    }

    #[test]
    fn white_sigma_is_density_times_root_rate() {
        // Quantization adds LSB²/12: +2.5 % on the gyro's σ (LSB ≈ 0.8 σ), +0.4 % on the
        // accelerometer's, inside the 5 % allowed.
        let config = SensorConfig::preset(SensorPreset::Default);
        for (name, c) in [("gyro", config.gyro), ("accel", config.accel)] {
            let expect = c.noise_density * 250f64.sqrt();
            let sigma = measured_sigma(c, 100_000);
            assert!(
                (sigma / expect - 1.0).abs() < 0.05,
                "{name}: σ {sigma} vs {expect}"
            );
        }
    }

    #[test]
    fn quantizes_saturates_and_holds_bias() {
        let config = SensorConfig::preset(SensorPreset::Default).gyro;
        let mut triad = Triad::new(config, rng::stream(3, rng::STREAM_GYRO));
        let r = triad.sample(&Vector3::new(0.1, -100.0, 0.0), 4000);
        assert!(((r.x / config.lsb) - (r.x / config.lsb).round()).abs() < 1e-6);
        assert_eq!(r.y, -config.range);
        // The bias is an honest 10 °/h-scale draw, not zero.
        assert!(triad.bias.norm() > 0.0 && triad.bias.amax() < 5.0 * config.bias_sigma);
    }
}
