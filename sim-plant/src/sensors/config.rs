//! Sensor error figures and the three presets.
//!
//! White noise is given as a density ND (unit/√Hz) and sampled as σ = ND·√f = ND/√dt per
//! sample: the discrete equivalent of continuous white noise of that density (the
//! convention of IMU datasheets and of Kalibr's noise model), so integrating the samples
//! gives the random walk ND·√t whatever the sensor rate.

use std::str::FromStr;

/// Radians per degree.
const RAD_PER_DEG: f64 = std::f64::consts::PI / 180.0;
/// Accelerometer unit: m/s² per g.
const G_MPS2: f64 = airframe::frames::GRAVITY_MPS2;

/// One IMU triad's error model, in the sensor's own unit U (rad/s for the gyro, m/s² for the
/// accelerometer), the same on each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuConfig {
    /// White-noise density, U/√Hz.
    pub noise_density: f64,
    /// Bias: first-order Gauss–Markov stationary σ, U (the turn-on bias is a draw from it).
    pub bias_sigma: f64,
    /// Bias Gauss–Markov correlation time, s (infinite: a constant turn-on bias).
    pub bias_tau_s: f64,
    /// Full scale ±, U: outputs saturate here and Garbage spans it.
    pub range: f64,
    /// Quantization step, U (0: none).
    pub lsb: f64,
}

/// Barometer error model; errors are in altitude, converted to pressure through ISA.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaroConfig {
    /// Output rate, Hz.
    pub rate_hz: u32,
    /// White altitude noise per sample, m RMS.
    pub noise_m: f64,
    /// Altitude drift: a random walk whose σ after one hour is this, m (σ(t) = this·√(t/1 h)).
    pub drift_m_per_sqrt_h: f64,
}

/// Magnetometer error model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagConfig {
    /// Output rate, Hz.
    pub rate_hz: u32,
    /// White noise per sample and axis, gauss RMS.
    pub noise_gauss: f64,
}

/// GPS error model: per axis a Gauss–Markov wander plus white noise on position, white
/// noise on velocity, and a fixed latency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsConfig {
    /// Fix rate, Hz.
    pub rate_hz: u32,
    /// Age of the truth a fix describes when it is sent, µs.
    pub latency_us: u64,
    /// Horizontal (north and east, each) Gauss–Markov σ, m, and correlation time, s.
    pub horiz_gm_sigma_m: f64,
    pub horiz_gm_tau_s: f64,
    /// Horizontal white noise per axis, m RMS.
    pub horiz_white_m: f64,
    /// Vertical Gauss–Markov σ, m, and correlation time, s.
    pub vert_gm_sigma_m: f64,
    pub vert_gm_tau_s: f64,
    /// Vertical white noise, m RMS.
    pub vert_white_m: f64,
    /// Velocity white noise per axis, m/s RMS.
    pub vel_white_mps: f64,
    /// Satellites reported.
    pub satellites: u8,
}

/// Every sensor's error figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorConfig {
    pub gyro: ImuConfig,
    pub accel: ImuConfig,
    pub baro: BaroConfig,
    pub mag: MagConfig,
    pub gps: GpsConfig,
}

/// The named sets of figures behind `--sensors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SensorPreset {
    /// No noise, bias, drift, latency or quantization: outputs are the truth at each rate.
    Ideal,
    #[default]
    Default,
    /// Three times the default noise, bias and drift (a cheap, poorly mounted sensor set);
    /// same rates, latency and quantization.
    Noisy,
}

/// A sensor preset name other than ideal, default or noisy.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown sensor preset {0:?} (expected ideal, default or noisy)")]
pub struct ParsePresetError(pub String);

impl FromStr for SensorPreset {
    type Err = ParsePresetError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "ideal" => Ok(SensorPreset::Ideal),
            "default" => Ok(SensorPreset::Default),
            "noisy" => Ok(SensorPreset::Noisy),
            _ => Err(ParsePresetError(s.to_owned())),
        }
    }
}

impl SensorConfig {
    /// The figures of a preset.
    pub fn preset(preset: SensorPreset) -> SensorConfig {
        match preset {
            SensorPreset::Ideal => Self::ideal(),
            SensorPreset::Default => Self::default_figures(),
            SensorPreset::Noisy => Self::default_figures().scaled(3.0),
        }
    }

    /// The figures: an MPU-6000/ICM-20602-class IMU, an MS5611-class barometer, a
    /// u-blox M8-class GPS.
    fn default_figures() -> SensorConfig {
        SensorConfig {
            gyro: ImuConfig {
                noise_density: 0.005 * RAD_PER_DEG,
                // 10 °/h bias stability as a first-order Gauss–Markov (the usual reading of
                // a datasheet's bias instability), τ = 1000 s.
                bias_sigma: 10.0 / 3600.0 * RAD_PER_DEG,
                bias_tau_s: 1000.0,
                range: 2000.0 * RAD_PER_DEG,
                // 16 bits over ±2000 °/s.
                lsb: 4000.0 / 65_536.0 * RAD_PER_DEG,
            },
            accel: ImuConfig {
                noise_density: 100e-6 * G_MPS2,
                bias_sigma: 0.05e-3 * G_MPS2,
                bias_tau_s: 1000.0,
                range: 16.0 * G_MPS2,
                lsb: 32.0 / 65_536.0 * G_MPS2,
            },
            baro: BaroConfig {
                rate_hz: 50,
                noise_m: 0.1,
                drift_m_per_sqrt_h: 0.5,
            },
            mag: MagConfig {
                rate_hz: 50,
                noise_gauss: 0.005,
            },
            gps: GpsConfig {
                rate_hz: 10,
                latency_us: 100_000,
                // A receiver's navigation filter smooths its output: the error is almost
                // all slow wander, and fixes step by centimetres to decimetres. Metre-level
                // white noise at 10 Hz fails PX4's on-ground drift checks (a 10 s low-pass
                // of the fix-to-fix rate against EKF2_REQ_HDRIFT 0.1 m/s and EKF2_REQ_VDRIFT
                // 0.2 m/s), and PX4 would never start fusing GPS.
                horiz_gm_sigma_m: 1.0,
                horiz_gm_tau_s: 100.0,
                horiz_white_m: 0.1,
                vert_gm_sigma_m: 2.0,
                vert_gm_tau_s: 100.0,
                vert_white_m: 0.2,
                vel_white_mps: 0.1,
                satellites: 12,
            },
        }
    }

    fn ideal() -> SensorConfig {
        let d = Self::default_figures().scaled(0.0);
        let exact = |imu: ImuConfig| ImuConfig { lsb: 0.0, ..imu };
        SensorConfig {
            gyro: exact(d.gyro),
            accel: exact(d.accel),
            gps: GpsConfig {
                latency_us: 0,
                ..d.gps
            },
            ..d
        }
    }

    /// These figures with every noise, bias and drift multiplied by `k`.
    fn scaled(self, k: f64) -> SensorConfig {
        let imu = |c: ImuConfig| ImuConfig {
            noise_density: k * c.noise_density,
            bias_sigma: k * c.bias_sigma,
            ..c
        };
        let g = self.gps;
        SensorConfig {
            gyro: imu(self.gyro),
            accel: imu(self.accel),
            baro: BaroConfig {
                noise_m: k * self.baro.noise_m,
                drift_m_per_sqrt_h: k * self.baro.drift_m_per_sqrt_h,
                ..self.baro
            },
            mag: MagConfig {
                noise_gauss: k * self.mag.noise_gauss,
                ..self.mag
            },
            gps: GpsConfig {
                horiz_gm_sigma_m: k * g.horiz_gm_sigma_m,
                horiz_white_m: k * g.horiz_white_m,
                vert_gm_sigma_m: k * g.vert_gm_sigma_m,
                vert_white_m: k * g.vert_white_m,
                vel_white_mps: k * g.vel_white_mps,
                ..g
            },
        }
    }
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self::preset(SensorPreset::Default)
    }
}

/// The Earth's field at home (from a model such as WMM, looked up once by the launcher).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagField {
    /// Magnetic north's angle east of true north, degrees.
    pub declination_deg: f64,
    /// The field's dip below horizontal, degrees (positive in the northern hemisphere).
    pub inclination_deg: f64,
    /// Total intensity, gauss.
    pub strength_gauss: f64,
}

impl Default for MagField {
    /// WMM values at the default home (Zurich).
    fn default() -> Self {
        Self {
            declination_deg: 3.0,
            inclination_deg: 63.3,
            strength_gauss: 0.48,
        }
    }
}

impl MagField {
    /// The field as a NED vector, gauss.
    pub fn ned_gauss(&self) -> nalgebra::Vector3<f64> {
        let (sin_i, cos_i) = self.inclination_deg.to_radians().sin_cos();
        let (sin_d, cos_d) = self.declination_deg.to_radians().sin_cos();
        let horizontal = self.strength_gauss * cos_i;
        nalgebra::Vector3::new(
            horizontal * cos_d,
            horizontal * sin_d,
            self.strength_gauss * sin_i,
        )
    }
}
