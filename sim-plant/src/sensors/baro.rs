//! Barometer: the ISA pressure at the measured altitude, where the measured altitude is the
//! truth plus white noise plus a random-walk drift (errors are specified in metres; ISA
//! turns them into pressure, as a real sensor's thermal drift looks to an estimator).

use super::BaroSample;
use super::config::BaroConfig;
use super::noise::RandomWalk;
use crate::environment::atmosphere::{isa, pressure_altitude_m};
use crate::rng::{self, Rng};

/// Kelvin at 0 °C.
const ZERO_C_K: f64 = 273.15;
/// Garbage spans an MS5611's pressure range, hPa, and its temperature range, °C.
pub(crate) const GARBAGE_HPA: (f64, f64) = (10.0, 1200.0);
pub(crate) const GARBAGE_C: (f64, f64) = (-40.0, 85.0);

/// The barometer's error state.
#[derive(Debug, Clone)]
pub(crate) struct Baro {
    noise_m: f64,
    rng: Rng,
    drift_m: f64,
    drift: RandomWalk,
}

impl Baro {
    /// A barometer with zero drift at turn-on (it is calibrated at boot, as PX4 does).
    pub(crate) fn new(config: BaroConfig, rng: Rng) -> Self {
        // σ after 1 h = D ⇒ σ per √s = D/√3600 = D/60.
        let drift = RandomWalk::new(config.drift_m_per_sqrt_h / 60.0);
        Self {
            noise_m: config.noise_m,
            rng,
            drift_m: 0.0,
            drift,
        }
    }

    /// The reading at true altitude `alt_amsl_m`, `dt_us` after the previous reading.
    pub(crate) fn sample(&mut self, alt_amsl_m: f64, dt_us: u64) -> BaroSample {
        self.drift_m = self.drift.step(self.drift_m, dt_us, &mut self.rng);
        let white_m = if self.noise_m > 0.0 {
            self.noise_m * rng::normal(&mut self.rng)
        } else {
            0.0
        };
        let pressure_pa = isa(alt_amsl_m + self.drift_m + white_m).pressure_pa;
        BaroSample {
            abs_pressure_hpa: pressure_pa * 0.01,
            pressure_alt_m: pressure_altitude_m(pressure_pa),
            // Temperature is the air's at the true altitude: altitude noise is not thermal.
            temperature_c: isa(alt_amsl_m).temperature_k - ZERO_C_K,
        }
    }
}

/// A Garbage-fault reading: pressure and temperature uniform over the sensor's ranges.
pub(crate) fn garbage(rng: &mut Rng) -> BaroSample {
    let abs_pressure_hpa = rng::uniform(rng, GARBAGE_HPA.0, GARBAGE_HPA.1);
    BaroSample {
        abs_pressure_hpa,
        pressure_alt_m: pressure_altitude_m(abs_pressure_hpa * 100.0),
        temperature_c: rng::uniform(rng, GARBAGE_C.0, GARBAGE_C.1),
    }
}

#[cfg(test)]
mod tests {
    use super::super::config::{SensorConfig, SensorPreset};
    use super::*;

    #[test]
    fn white_noise_and_drift_have_their_sigmas() {
        let config = SensorConfig::preset(SensorPreset::Default).baro;
        // Many independent one-hour runs sampled once a second (the walk is discretized
        // exactly, so the step does not matter), drift read at the end.
        let (mut white2, mut drift2, mut n_white) = (0.0, 0.0, 0usize);
        let runs = 1000;
        for run in 0..runs {
            let mut baro = Baro::new(config, rng::stream(run, rng::STREAM_BARO));
            for k in 0..3600 {
                let s = baro.sample(500.0, 1_000_000);
                if k < 50 {
                    white2 += (s.pressure_alt_m - 500.0 - baro.drift_m).powi(2);
                    n_white += 1;
                }
            }
            drift2 += baro.drift_m * baro.drift_m;
        }
        let white = (white2 / n_white as f64).sqrt();
        let drift = (drift2 / runs as f64).sqrt();
        assert!((white / 0.1 - 1.0).abs() < 0.05, "white {white} m");
        assert!((drift / 0.5 - 1.0).abs() < 0.1, "1 h drift {drift} m");
    }
}
