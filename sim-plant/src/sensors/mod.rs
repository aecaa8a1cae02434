//! Sensor models: point samples of the truth, each sensor at its own rate with its own
//! noise, bias and quantization, under the sensor faults of SPEC §5 (their vocabulary lives
//! in [`crate::faults`]).
//!
//! Every model advances its random stream whatever the fault, so injecting a fault never
//! shifts the noise the other sensors (or the same sensor after recovery) see.

mod baro;
mod config;
mod gps;
mod imu;
mod mag;
mod noise;
mod schedule;

use airframe::frames::Geodetic;
use nalgebra::{UnitQuaternion, Vector3};

pub use config::{
    BaroConfig, GpsConfig, ImuConfig, MagConfig, MagField, ParsePresetError, SensorConfig,
    SensorPreset,
};

use crate::faults::{MAX_IMUS, SensorFaults};
use crate::rng::{self, Rng};
use schedule::Schedule;

/// Step length assumed for the first frame, µs: PX4's 250 Hz HIL_SENSOR rate. Later frames
/// use the actual time since the previous call.
const FIRST_FRAME_DT_US: u64 = 4000;

/// Ground truth at the sample instant, from the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorTruth {
    /// Simulated time of the sample, µs.
    pub time_us: u64,
    /// Centre of mass relative to home (on the ground, the NED origin), m.
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_mps: Vector3<f64>,
    /// Body → NED.
    pub attitude: UnitQuaternion<f64>,
    pub rate_body_radps: Vector3<f64>,
    /// What an ideal accelerometer reads: −g on z at rest and level, zero in free fall.
    pub specific_force_body_mps2: Vector3<f64>,
}

/// One barometer reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaroSample {
    pub abs_pressure_hpa: f64,
    /// ISA altitude of that pressure, m AMSL.
    pub pressure_alt_m: f64,
    pub temperature_c: f64,
}

/// One GPS fix, describing the truth one latency ago.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_amsl_m: f64,
    pub vel_ned_mps: Vector3<f64>,
    /// 3 = 3D fix.
    pub fix_type: u8,
    pub satellites: u8,
    /// Horizontal and vertical 1-σ accuracy, m.
    pub eph_m: f64,
    pub epv_m: f64,
}

/// One IMU's samples on a frame; None = no sample (the sensor is off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuReading {
    /// Specific force, body FRD.
    pub accel_mps2: Option<Vector3<f64>>,
    /// Angular rate, body FRD.
    pub gyro_radps: Option<Vector3<f64>>,
}

/// One frame's worth of samples (one HIL_SENSOR per IMU); None = no new sample of that group
/// this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFrame {
    pub time_us: u64,
    /// Each IMU's samples, index i = HIL_SENSOR id i; the first `imu_count` are the vehicle's.
    pub imus: [ImuReading; MAX_IMUS],
    pub imu_count: usize,
    /// Magnetic field, body FRD.
    pub mag_gauss: Option<Vector3<f64>>,
    pub baro: Option<BaroSample>,
    pub gps: Option<GpsFix>,
}

impl SensorFrame {
    /// The vehicle's IMUs' samples, HIL_SENSOR id order.
    pub fn imus(&self) -> &[ImuReading] {
        &self.imus[..self.imu_count]
    }
}

/// The last output of each group, for Stuck.
#[derive(Debug, Clone, Copy, Default)]
struct LastOutputs {
    imus: [ImuReading; MAX_IMUS],
    mag: Option<Vector3<f64>>,
    baro: Option<BaroSample>,
    gps: Option<GpsFix>,
}

/// Every sensor of the vehicle, sampled once per HIL_SENSOR frame.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    /// The vehicle's IMUs, 1..=MAX_IMUS.
    imus: Vec<imu::Imu>,
    baro: baro::Baro,
    mag: mag::Mag,
    gps: gps::Gps,
    baro_due: Schedule,
    mag_due: Schedule,
    garbage_rng: Rng,
    last_time_us: Option<u64>,
    last_baro_us: Option<u64>,
    last: LastOutputs,
    home_alt_amsl_m: f64,
}

/// A vector uniform on ±`range` per axis.
fn garbage3(rng: &mut Rng, range: f64) -> Vector3<f64> {
    Vector3::new(
        rng::uniform(rng, -range, range),
        rng::uniform(rng, -range, range),
        rng::uniform(rng, -range, range),
    )
}

/// Microseconds from `last` to `now`, or `fallback` before the first call or if time did
/// not advance (a repeated frame must not divide white noise by zero).
fn step_us(last: Option<u64>, now: u64, fallback: u64) -> u64 {
    match last {
        Some(t) if now > t => now - t,
        _ => fallback,
    }
}

impl SensorSuite {
    /// The sensors of a vehicle with `imu_count` IMUs (clamped to 1..=MAX_IMUS; the airframe
    /// validates it) whose home is `home` in the field `mag`, every stream drawn from `seed`.
    /// Every IMU has the same error figures and draws of its own.
    pub fn new(
        config: SensorConfig,
        imu_count: usize,
        home: Geodetic,
        mag: MagField,
        seed: u64,
    ) -> Self {
        Self {
            imus: (0..imu_count.clamp(1, MAX_IMUS))
                .map(|i| imu::Imu::new(config.gyro, config.accel, seed, i))
                .collect(),
            baro: baro::Baro::new(config.baro, rng::stream(seed, rng::STREAM_BARO)),
            mag: mag::Mag::new(config.mag, mag, rng::stream(seed, rng::STREAM_MAG)),
            gps: gps::Gps::new(config.gps, home, rng::stream(seed, rng::STREAM_GPS)),
            baro_due: Schedule::new(config.baro.rate_hz),
            mag_due: Schedule::new(config.mag.rate_hz),
            garbage_rng: rng::stream(seed, rng::STREAM_GARBAGE),
            last_time_us: None,
            last_baro_us: None,
            last: LastOutputs::default(),
            home_alt_amsl_m: home.alt_amsl_m,
        }
    }

    /// Adds a constant `gyro_radps` and `accel_mps2` (body FRD) to every IMU's bias.
    pub fn offset_imu_biases(&mut self, gyro_radps: &Vector3<f64>, accel_mps2: &Vector3<f64>) {
        for unit in &mut self.imus {
            unit.gyro.offset_bias(gyro_radps);
            unit.accel.offset_bias(accel_mps2);
        }
    }

    /// The GPS latency in effect, µs (for the autopilot's EKF2_GPS_DELAY).
    pub fn gps_latency_us(&self) -> u64 {
        self.gps.latency_us()
    }

    /// This frame's samples of `truth` under `faults`.
    pub fn sample(&mut self, truth: &SensorTruth, faults: &SensorFaults) -> SensorFrame {
        let t = truth.time_us;
        let imu_dt_us = step_us(self.last_time_us, t, FIRST_FRAME_DT_US);
        self.last_time_us = Some(t);
        let baro = self.baro_due.poll(t).then(|| {
            let dt_us = step_us(self.last_baro_us, t, self.baro_due.due_us(1));
            self.last_baro_us = Some(t);
            self.baro
                .sample(self.home_alt_amsl_m - truth.pos_ned_m.z, dt_us)
        });
        let mag = self
            .mag_due
            .poll(t)
            .then(|| self.mag.sample(&truth.attitude));
        let gps = self.gps.sample(truth, &faults.gps_offset_ne_m);

        let g = &mut self.garbage_rng;
        let mut imus = [ImuReading::default(); MAX_IMUS];
        for (i, unit) in self.imus.iter_mut().enumerate() {
            let gyro = unit.gyro.sample(&truth.rate_body_radps, imu_dt_us);
            let accel = unit
                .accel
                .sample(&truth.specific_force_body_mps2, imu_dt_us);
            let (gyro_range, accel_range) = (unit.gyro.range(), unit.accel.range());
            let last = &mut self.last.imus[i];
            imus[i] = ImuReading {
                gyro_radps: faults.gyro[i]
                    .apply(Some(gyro), &mut last.gyro_radps, || garbage3(g, gyro_range)),
                accel_mps2: faults.accel[i].apply(Some(accel), &mut last.accel_mps2, || {
                    garbage3(g, accel_range)
                }),
            };
        }
        SensorFrame {
            time_us: t,
            imus,
            imu_count: self.imus.len(),
            mag_gauss: faults.mag.apply(mag, &mut self.last.mag, || {
                garbage3(g, mag::GARBAGE_RANGE_GAUSS)
            }),
            baro: faults
                .baro
                .apply(baro, &mut self.last.baro, || baro::garbage(g)),
            gps: faults
                .gps
                .apply(gps, &mut self.last.gps, || self.gps.garbage(g)),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use airframe::frames::{DEFAULT_HOME, Euler, GRAVITY_MPS2};

    use super::*;
    use crate::environment::atmosphere::isa;
    use crate::faults::{MAX_IMUS, SensorFault};

    /// Truth of a vehicle at rest, level, at home.
    pub(crate) fn at_rest(time_us: u64) -> SensorTruth {
        SensorTruth {
            time_us,
            pos_ned_m: Vector3::zeros(),
            vel_ned_mps: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            rate_body_radps: Vector3::zeros(),
            specific_force_body_mps2: Vector3::new(0.0, 0.0, -GRAVITY_MPS2),
        }
    }

    /// A moving, rotating truth at frame `k` of 250 Hz.
    fn moving(k: u64) -> SensorTruth {
        let s = k as f64 * 0.004;
        let attitude = Euler {
            roll_rad: 0.2 * s.sin(),
            pitch_rad: -0.1,
            yaw_rad: 0.3 * s,
        }
        .to_quaternion();
        SensorTruth {
            time_us: k * 4000,
            pos_ned_m: Vector3::new(3.0 * s, -2.0 * s, -10.0 - s),
            vel_ned_mps: Vector3::new(3.0, -2.0, -1.0),
            attitude,
            rate_body_radps: Vector3::new(0.2 * s.cos(), 0.01, 0.3),
            specific_force_body_mps2: Vector3::new(0.1, -0.2, -GRAVITY_MPS2 + 0.3 * s.sin()),
        }
    }

    fn suite(preset: SensorPreset, seed: u64) -> SensorSuite {
        SensorSuite::new(
            SensorConfig::preset(preset),
            1,
            DEFAULT_HOME,
            MagField::default(),
            seed,
        )
    }

    #[test]
    fn ideal_preset_returns_exact_truth() {
        let mut s = suite(SensorPreset::Ideal, 1);
        assert_eq!(s.gps_latency_us(), 0);
        let field = MagField::default().ned_gauss();
        for k in 0..1000 {
            let truth = moving(k);
            let f = s.sample(&truth, &SensorFaults::default());
            assert_eq!(f.imus()[0].gyro_radps, Some(truth.rate_body_radps));
            assert_eq!(f.imus()[0].accel_mps2, Some(truth.specific_force_body_mps2));
            if let Some(m) = f.mag_gauss {
                assert!((m - truth.attitude.inverse_transform_vector(&field)).norm() < 1e-15);
            }
            let alt_m = DEFAULT_HOME.alt_amsl_m - truth.pos_ned_m.z;
            if let Some(b) = f.baro {
                assert_eq!(b.abs_pressure_hpa, isa(alt_m).pressure_pa * 0.01);
                assert!((b.pressure_alt_m - alt_m).abs() < 1e-6);
                assert_eq!(b.temperature_c, isa(alt_m).temperature_k - 273.15);
            }
            if let Some(g) = f.gps {
                let at = Geodetic {
                    lat_deg: g.lat_deg,
                    lon_deg: g.lon_deg,
                    alt_amsl_m: g.alt_amsl_m,
                };
                assert!((DEFAULT_HOME.ned_to(&at) - truth.pos_ned_m).norm() < 1e-6);
                assert_eq!(g.vel_ned_mps, truth.vel_ned_mps);
                assert_eq!((g.fix_type, g.satellites), (3, 12));
            }
        }
    }

    #[test]
    fn magnetometer_level_north_reads_the_home_field() {
        let mut s = suite(SensorPreset::Ideal, 1);
        let m = s
            .sample(&at_rest(0), &SensorFaults::default())
            .mag_gauss
            .unwrap();
        let (i, d) = (63.3f64.to_radians(), 3.0f64.to_radians());
        let expect = Vector3::new(
            0.48 * i.cos() * d.cos(),
            0.48 * i.cos() * d.sin(),
            0.48 * i.sin(),
        );
        assert!((m - expect).norm() < 1e-12, "{m:?} vs {expect:?}");
    }

    /// Samples per group over [0, 1 s) of calls at `frame_hz`.
    fn counts(preset: SensorPreset, frame_hz: u64) -> [usize; 5] {
        let mut s = suite(preset, 2);
        let mut n = [0; 5];
        for k in 0..frame_hz {
            let f = s.sample(&at_rest(k * 1_000_000 / frame_hz), &SensorFaults::default());
            let got = [
                f.imus[0].gyro_radps.is_some(),
                f.imus[0].accel_mps2.is_some(),
                f.baro.is_some(),
                f.mag_gauss.is_some(),
                f.gps.is_some(),
            ];
            for (c, g) in n.iter_mut().zip(got) {
                *c += usize::from(g);
            }
        }
        n
    }

    #[test]
    fn each_sensor_keeps_its_rate() {
        assert_eq!(counts(SensorPreset::Ideal, 250), [250, 250, 50, 50, 10]);
        assert_eq!(counts(SensorPreset::Ideal, 1000), [1000, 1000, 50, 50, 10]);
        // With 100 ms latency the first fix comes at 100 ms.
        assert_eq!(counts(SensorPreset::Default, 500), [500, 500, 50, 50, 9]);
    }

    #[test]
    fn position_step_reaches_the_fix_exactly_one_latency_later() {
        let ideal = SensorConfig::preset(SensorPreset::Ideal);
        let config = SensorConfig {
            gps: GpsConfig {
                latency_us: 100_000,
                ..ideal.gps
            },
            ..ideal
        };
        let mut s = SensorSuite::new(config, 1, DEFAULT_HOME, MagField::default(), 3);
        assert_eq!(s.gps_latency_us(), 100_000);
        let mut first_moved = None;
        for k in 0..500 {
            let t = k * 4000;
            let north_m = if t >= 1_000_000 { 10.0 } else { 0.0 };
            let truth = SensorTruth {
                pos_ned_m: Vector3::new(north_m, 0.0, 0.0),
                ..at_rest(t)
            };
            if let Some(g) = s.sample(&truth, &SensorFaults::default()).gps {
                let at = Geodetic {
                    lat_deg: g.lat_deg,
                    lon_deg: g.lon_deg,
                    alt_amsl_m: 0.0,
                };
                if DEFAULT_HOME.ned_to(&at).x > 5.0 && first_moved.is_none() {
                    first_moved = Some(t);
                }
            }
        }
        assert_eq!(first_moved, Some(1_100_000));
    }

    #[test]
    fn faults_behave_and_never_panic() {
        let ok = SensorFaults::default();
        let all = |fault| SensorFaults {
            gyro: [fault; MAX_IMUS],
            accel: [fault; MAX_IMUS],
            mag: fault,
            baro: fault,
            gps: fault,
            ..SensorFaults::default()
        };
        let mut s = suite(SensorPreset::Default, 4);
        let mut k = 0;
        let mut frame = |s: &mut SensorSuite, faults: &SensorFaults| {
            k += 25; // 100 ms per call: every group is due on every call.
            s.sample(&moving(k), faults)
        };
        let before = frame(&mut s, &ok);
        let off = frame(&mut s, &all(SensorFault::Off));
        assert_eq!(
            (
                off.imus[0].gyro_radps,
                off.imus[0].accel_mps2,
                off.mag_gauss
            ),
            (None, None, None)
        );
        assert_eq!((off.baro, off.gps), (None, None));
        let stuck = [
            frame(&mut s, &all(SensorFault::Stuck)),
            frame(&mut s, &all(SensorFault::Stuck)),
        ];
        for f in stuck {
            assert_eq!(f.imus[0], before.imus[0]);
            assert_eq!(f.mag_gauss, before.mag_gauss);
            assert_eq!(f.baro, before.baro);
            assert_eq!(f.gps, before.gps);
        }
        for _ in 0..100 {
            let g = frame(&mut s, &all(SensorFault::Garbage));
            assert!(g.imus[0].gyro_radps.unwrap().amax() <= 2000f64.to_radians());
            assert!(g.imus[0].accel_mps2.unwrap().amax() <= 16.0 * GRAVITY_MPS2);
            assert!(g.mag_gauss.unwrap().amax() <= 4.0);
            assert!((10.0..=1200.0).contains(&g.baro.unwrap().abs_pressure_hpa));
            assert!(g.gps.unwrap().lat_deg.abs() <= 90.0);
        }
        let garbage = frame(&mut s, &all(SensorFault::Garbage));
        assert_ne!(
            garbage.imus[0].gyro_radps,
            frame(&mut s, &all(SensorFault::Garbage)).imus[0].gyro_radps
        );
        // GPS returns when the fault clears.
        let back = frame(&mut s, &ok);
        assert!(back.gps.is_some() && back.imus[0].gyro_radps != garbage.imus[0].gyro_radps);
        // Nonsense truth and time going backwards give output, not a panic.
        let nan = SensorTruth {
            pos_ned_m: Vector3::repeat(f64::NAN),
            ..at_rest(0)
        };
        let f = s.sample(&nan, &ok);
        assert!(f.imus[0].gyro_radps.is_some());
        assert_eq!("Stuck".parse::<SensorFault>(), Ok(SensorFault::Stuck));
        assert_eq!("noisy".parse::<SensorPreset>(), Ok(SensorPreset::Noisy));
        assert!("broken".parse::<SensorFault>().is_err() && "x".parse::<SensorPreset>().is_err());
    }

    #[test]
    fn each_imu_has_its_own_noise_and_its_own_faults() {
        let config = SensorConfig::preset(SensorPreset::Default);
        let mut one = SensorSuite::new(config, 1, DEFAULT_HOME, MagField::default(), 5);
        let mut three = SensorSuite::new(config, 3, DEFAULT_HOME, MagField::default(), 5);
        let mut faults = SensorFaults::default();
        let mut gyro_sum = [Vector3::zeros(); 3];
        let (mut stuck_at, mut wild_count) = (None, 0);
        for k in 0..500 {
            // IMU 2's gyro stuck from frame 100, IMU 3's accelerometer garbage from 200.
            if k == 100 {
                faults.gyro[1] = SensorFault::Stuck;
            }
            if k == 200 {
                faults.accel[2] = SensorFault::Garbage;
            }
            let a = one.sample(&moving(k), &faults);
            let b = three.sample(&moving(k), &faults);
            assert_eq!((a.imu_count, b.imu_count), (1, 3));
            assert_eq!((a.imus().len(), b.imus().len()), (1, 3));
            // IMU 1 is the one IMU a one-IMU vehicle has, draw for draw.
            assert_eq!(a.imus[0], b.imus[0]);
            assert_eq!((a.mag_gauss, a.baro, a.gps), (b.mag_gauss, b.baro, b.gps));
            for (sum, imu) in gyro_sum.iter_mut().zip(b.imus()) {
                *sum += imu.gyro_radps.unwrap() - moving(k).rate_body_radps;
            }
            if k == 99 {
                stuck_at = b.imus[1].gyro_radps;
            }
            if k >= 100 {
                assert_eq!(
                    b.imus[1].gyro_radps, stuck_at,
                    "IMU 2's gyro repeats itself"
                );
            }
            let wild = b.imus[2].accel_mps2.unwrap().amax() > 3.0 * GRAVITY_MPS2;
            assert!(k >= 200 || !wild);
            wild_count += usize::from(wild);
        }
        assert!(
            wild_count > 250,
            "garbage on IMU 3's accelerometer: {wild_count}"
        );
        // Each gyro's error is its own (bias and noise drawn apart).
        assert!(gyro_sum[0] != gyro_sum[2]);
    }

    #[test]
    fn same_seed_same_frames_other_seed_differs() {
        let run = |seed| {
            let mut s = suite(SensorPreset::Noisy, seed);
            (0..300)
                .map(|k| s.sample(&moving(k), &SensorFaults::default()))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(8), run(8));
        assert_ne!(run(8), run(9));
    }
}
