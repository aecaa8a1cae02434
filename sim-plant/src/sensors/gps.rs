//! GPS: per-axis Gauss–Markov wander plus white noise on position, white noise on
//! velocity, and a fixed latency. The fix sent at t describes the truth at t − latency: the
//! truth is captured at exactly those instants into a fixed ring, so nothing allocates.

use airframe::frames::Geodetic;
use nalgebra::{Vector2, Vector3};

use super::config::GpsConfig;
use super::noise::GaussMarkov;
use super::schedule::Schedule;
use super::{GpsFix, SensorTruth};
use crate::rng::{self, Rng};

/// Captured truths held: enough for a latency of `RING - 2` fix periods (3 s at 10 Hz).
const RING: usize = 32;
/// 3D fix, as u-blox and MAVLink number it.
const FIX_3D: u8 = 3;
/// Smallest accuracy reported, m: the wire's resolution (cm), so an ideal GPS is not
/// claimed to be perfect.
const MIN_ACCURACY_M: f64 = 0.01;
/// Garbage altitude and speed limits, m and m/s: a u-blox M8's operational limits.
const GARBAGE_ALT_M: (f64, f64) = (-500.0, 50_000.0);
const GARBAGE_SPEED_MPS: f64 = 500.0;

/// The truth a future fix will report, tagged with that fix's index.
#[derive(Debug, Clone, Copy, Default)]
struct Capture {
    fix_index: u64,
    pos_ned_m: Vector3<f64>,
    vel_ned_mps: Vector3<f64>,
}

/// The receiver: schedule, latency ring and error state.
#[derive(Debug, Clone)]
pub(crate) struct Gps {
    config: GpsConfig,
    home: Geodetic,
    rng: Rng,
    fixes: Schedule,
    latency_us: u64,
    /// Index of the next fix whose truth is still to be captured, and that capture's time.
    next_capture: u64,
    next_capture_us: u64,
    ring: [Capture; RING],
    ring_head: usize,
    ring_len: usize,
    horiz_gm: GaussMarkov,
    vert_gm: GaussMarkov,
    gm_error_ned_m: Vector3<f64>,
    last_fix_us: Option<u64>,
    eph_m: f64,
    epv_m: f64,
}

impl Gps {
    /// A receiver at `home`, its wander drawn stationary so the error is stationary at t = 0.
    pub(crate) fn new(config: GpsConfig, home: Geodetic, mut rng: Rng) -> Self {
        let fixes = Schedule::new(config.rate_hz);
        let max_latency_us = fixes.due_us(RING as u64 - 2);
        let latency_us = if config.rate_hz == 0 {
            0
        } else {
            config.latency_us.min(max_latency_us)
        };
        let horiz_gm = GaussMarkov::new(config.horiz_gm_sigma_m, config.horiz_gm_tau_s);
        let vert_gm = GaussMarkov::new(config.vert_gm_sigma_m, config.vert_gm_tau_s);
        let gm_error_ned_m = Vector3::new(
            horiz_gm.stationary(&mut rng),
            horiz_gm.stationary(&mut rng),
            vert_gm.stationary(&mut rng),
        );
        // Fixes sent before t = latency have no truth to describe.
        let next_capture = if latency_us == 0 {
            0
        } else {
            fixes.first_after(latency_us - 1)
        };
        let accuracy = |gm: f64, white: f64| gm.hypot(white).max(MIN_ACCURACY_M);
        let mut gps = Self {
            config,
            home,
            rng,
            fixes,
            latency_us,
            next_capture,
            next_capture_us: 0,
            ring: [Capture::default(); RING],
            ring_head: 0,
            ring_len: 0,
            horiz_gm,
            vert_gm,
            gm_error_ned_m,
            last_fix_us: None,
            eph_m: accuracy(config.horiz_gm_sigma_m, config.horiz_white_m),
            epv_m: accuracy(config.vert_gm_sigma_m, config.vert_white_m),
        };
        gps.next_capture_us = gps.capture_time_us(next_capture);
        gps
    }

    /// The latency in effect (the configured one, capped at what the ring holds).
    pub(crate) fn latency_us(&self) -> u64 {
        self.latency_us
    }

    fn capture_time_us(&self, fix_index: u64) -> u64 {
        self.fixes.due_us(fix_index).saturating_sub(self.latency_us)
    }

    /// Called every frame: captures truth when a future fix needs it, and returns a fix
    /// when one is due and its delayed truth exists, its position moved by `offset_ne_m`
    /// (the GPS-offset fault, applied as the fix is sent).
    pub(crate) fn sample(
        &mut self,
        truth: &SensorTruth,
        offset_ne_m: &Vector2<f64>,
    ) -> Option<GpsFix> {
        self.capture(truth);
        let index = self.fixes.poll_index(truth.time_us)?;
        while self.ring_len > 0 && self.ring[self.ring_head].fix_index < index {
            self.ring_head = (self.ring_head + 1) % RING;
            self.ring_len -= 1;
        }
        if self.ring_len == 0 || self.ring[self.ring_head].fix_index != index {
            return None;
        }
        let capture = self.ring[self.ring_head];
        let dt_us = self
            .last_fix_us
            .map_or(self.fixes.due_us(1), |t| truth.time_us.saturating_sub(t));
        self.last_fix_us = Some(truth.time_us);
        Some(self.fix(&capture, dt_us, offset_ne_m))
    }

    fn capture(&mut self, truth: &SensorTruth) {
        let mut pushed = 0;
        while truth.time_us >= self.next_capture_us {
            if pushed == RING {
                // Time jumped far ahead: resume with the first fix still in the future.
                self.next_capture = self
                    .fixes
                    .first_after(truth.time_us.saturating_add(self.latency_us));
                self.next_capture_us = self.capture_time_us(self.next_capture);
                break;
            }
            let slot = (self.ring_head + self.ring_len) % RING;
            if self.ring_len == RING {
                self.ring_head = (self.ring_head + 1) % RING;
            } else {
                self.ring_len += 1;
            }
            self.ring[slot] = Capture {
                fix_index: self.next_capture,
                pos_ned_m: truth.pos_ned_m,
                vel_ned_mps: truth.vel_ned_mps,
            };
            pushed += 1;
            self.next_capture += 1;
            self.next_capture_us = self.capture_time_us(self.next_capture);
        }
    }

    fn fix(&mut self, capture: &Capture, dt_us: u64, offset_ne_m: &Vector2<f64>) -> GpsFix {
        let c = self.config;
        let e = self.gm_error_ned_m;
        self.gm_error_ned_m = Vector3::new(
            self.horiz_gm.step(e.x, dt_us, &mut self.rng),
            self.horiz_gm.step(e.y, dt_us, &mut self.rng),
            self.vert_gm.step(e.z, dt_us, &mut self.rng),
        );
        let white = |rng: &mut Rng, sigma: f64| {
            if sigma > 0.0 {
                sigma * rng::normal(rng)
            } else {
                0.0
            }
        };
        let error_ned_m = self.gm_error_ned_m
            + Vector3::new(
                white(&mut self.rng, c.horiz_white_m),
                white(&mut self.rng, c.horiz_white_m),
                white(&mut self.rng, c.vert_white_m),
            );
        let vel_error = Vector3::new(
            white(&mut self.rng, c.vel_white_mps),
            white(&mut self.rng, c.vel_white_mps),
            white(&mut self.rng, c.vel_white_mps),
        );
        let offset_ned_m = Vector3::new(offset_ne_m.x, offset_ne_m.y, 0.0);
        let at = self
            .home
            .offset_ned(&(capture.pos_ned_m + error_ned_m + offset_ned_m));
        GpsFix {
            lat_deg: at.lat_deg,
            lon_deg: at.lon_deg,
            alt_amsl_m: at.alt_amsl_m,
            vel_ned_mps: capture.vel_ned_mps + vel_error,
            fix_type: FIX_3D,
            satellites: c.satellites,
            eph_m: self.eph_m,
            epv_m: self.epv_m,
        }
    }

    /// A Garbage-fault fix: a confident 3D fix anywhere on Earth, at any altitude and speed
    /// the receiver could report.
    pub(crate) fn garbage(&self, rng: &mut Rng) -> GpsFix {
        let speed = |rng: &mut Rng| rng::uniform(rng, -GARBAGE_SPEED_MPS, GARBAGE_SPEED_MPS);
        GpsFix {
            lat_deg: rng::uniform(rng, -90.0, 90.0),
            lon_deg: rng::uniform(rng, -180.0, 180.0),
            alt_amsl_m: rng::uniform(rng, GARBAGE_ALT_M.0, GARBAGE_ALT_M.1),
            vel_ned_mps: Vector3::new(speed(rng), speed(rng), speed(rng)),
            fix_type: FIX_3D,
            satellites: self.config.satellites,
            eph_m: self.eph_m,
            epv_m: self.epv_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use airframe::frames::DEFAULT_HOME;

    use super::super::config::{SensorConfig, SensorPreset};
    use super::super::tests::at_rest;
    use super::*;

    /// The fix due at `time_us` (if one is) of a receiver at rest at home, and where it
    /// puts it: its error, NED, m.
    fn fix_at_rest(gps: &mut Gps, time_us: u64) -> Option<(GpsFix, Vector3<f64>)> {
        let fix = gps.sample(&at_rest(time_us), &Vector2::zeros())?;
        let at = DEFAULT_HOME.ned_to(&Geodetic {
            lat_deg: fix.lat_deg,
            lon_deg: fix.lon_deg,
            alt_amsl_m: fix.alt_amsl_m,
        });
        Some((fix, at))
    }

    #[test]
    fn error_statistics_match_gauss_markov_plus_white() {
        // 40 000 s at 10 Hz (400 GM time constants), truth at home.
        let config = SensorConfig::preset(SensorPreset::Default).gps;
        let mut gps = Gps::new(config, DEFAULT_HOME, rng::stream(21, rng::STREAM_GPS));
        let (mut sum2, mut diff2, mut vel2, mut n) = (Vector3::zeros(), 0.0, 0.0, 0.0);
        let mut previous: Option<Vector3<f64>> = None;
        for k in 0..400_001u64 {
            let Some((fix, e)) = fix_at_rest(&mut gps, k * 100_000) else {
                continue;
            };
            sum2 += e.component_mul(&e);
            if let Some(p) = previous {
                diff2 += (e.x - p.x).powi(2) + (e.y - p.y).powi(2);
            }
            vel2 += fix.vel_ned_mps.norm_squared();
            previous = Some(e);
            n += 1.0;
        }
        let horiz = ((sum2.x + sum2.y) / (2.0 * n)).sqrt();
        let vert = (sum2.z / n).sqrt();
        let diff = (diff2 / (2.0 * (n - 1.0))).sqrt();
        let vel = (vel2 / (3.0 * n)).sqrt();
        let expect = |v: f64, e: f64| (v / e - 1.0).abs() < 0.15;
        let c = config;
        assert!(
            expect(horiz, c.horiz_gm_sigma_m.hypot(c.horiz_white_m)),
            "horizontal σ {horiz}"
        );
        assert!(
            expect(vert, c.vert_gm_sigma_m.hypot(c.vert_white_m)),
            "vertical σ {vert}"
        );
        // Fix-to-fix steps: the white part's √2·σ and the wander's one-step change,
        // 2σ²(1 − e^(−dt/τ)) in variance: decimetres, as a receiver's are, not metres.
        let gm_step2 = 2.0 * c.horiz_gm_sigma_m.powi(2) * (1.0 - (-0.1 / c.horiz_gm_tau_s).exp());
        let step = (2.0 * c.horiz_white_m.powi(2) + gm_step2).sqrt();
        assert!(
            expect(diff, step) && diff < 0.2,
            "lag-1 difference σ {diff}, expected {step}"
        );
        assert!(expect(vel, 0.1), "velocity σ {vel}");
        assert!((gps.eph_m - 1.005).abs() < 1e-3 && (gps.epv_m - 2.010).abs() < 1e-3);
    }

    /// PX4's EKF2 fuses GPS only once its on-ground checks have passed for EKF2_REQ_GPS_H
    /// (10 s) without a break. Two of them, on by default, low-pass the fix-to-fix position
    /// rate over 10 s (EKF2's gps_checks.cpp, which clamps the filter's state at ten times
    /// the limit) and fail above EKF2_REQ_HDRIFT (0.1 m/s) and EKF2_REQ_VDRIFT (0.2 m/s). A
    /// vehicle standing at home with the default receiver passes them within PX4's 10 s.
    #[test]
    fn a_px4_at_rest_passes_its_gps_drift_checks_in_ten_seconds() {
        const HDRIFT_MPS: f64 = 0.1;
        const VDRIFT_MPS: f64 = 0.2;
        let config = SensorConfig::preset(SensorPreset::Default).gps;
        let (mut passed_by, mut failed, mut fixes) = (Vec::new(), 0, 0);
        for seed in 0..8 {
            let mut gps = Gps::new(config, DEFAULT_HOME, rng::stream(seed, rng::STREAM_GPS));
            let (mut filt, mut previous, mut passing_s, mut first_pass) =
                (Vector3::zeros(), None::<Vector3<f64>>, 0.0, None);
            // 600 s at 10 Hz.
            for k in 0..6001u64 {
                let Some((_, e)) = fix_at_rest(&mut gps, k * 100_000) else {
                    continue;
                };
                let Some(p) = previous.replace(e) else {
                    continue;
                };
                let (dt, tau) = (0.1, 10.0);
                let limit = Vector3::new(HDRIFT_MPS, HDRIFT_MPS, VDRIFT_MPS) * 10.0;
                filt = ((e - p) / dt * (dt / tau) + filt * (1.0 - dt / tau))
                    .zip_map(&limit, |v, l| v.clamp(-l, l));
                let fail = filt.xy().norm() > HDRIFT_MPS || filt.z.abs() > VDRIFT_MPS;
                (failed, fixes) = (failed + fail as u32, fixes + 1);
                passing_s = if fail { 0.0 } else { passing_s + dt };
                if passing_s >= 10.0 - 1e-9 && first_pass.is_none() {
                    first_pass = Some(k as f64 * 0.1);
                }
            }
            passed_by.push(first_pass.unwrap_or(f64::INFINITY));
        }
        let median = {
            let mut p = passed_by.clone();
            p.sort_by(f64::total_cmp);
            p[p.len() / 2]
        };
        assert!(
            median <= 11.0 && passed_by.iter().all(|&t| t <= 60.0),
            "passed at {passed_by:?} s"
        );
        assert!(
            f64::from(failed) < 0.02 * f64::from(fixes),
            "{failed} of {fixes} fixes failed"
        );
    }

    /// (fix time, north reported) with truth moving north at 1 m/s and exact sensors.
    fn ramp(latency_us: u64, frame_us: u64) -> Vec<(u64, f64)> {
        let ideal = SensorConfig::preset(SensorPreset::Ideal).gps;
        let mut gps = Gps::new(
            GpsConfig {
                latency_us,
                ..ideal
            },
            DEFAULT_HOME,
            rng::stream(1, 6),
        );
        assert_eq!(gps.latency_us(), latency_us);
        (0..=2_000_000 / frame_us)
            .filter_map(|k| {
                let t = k * frame_us;
                let truth = SensorTruth {
                    pos_ned_m: Vector3::new(t as f64 * 1e-6, 0.0, 0.0),
                    ..at_rest(t)
                };
                let fix = gps.sample(&truth, &Vector2::zeros())?;
                let at = Geodetic {
                    lat_deg: fix.lat_deg,
                    lon_deg: fix.lon_deg,
                    alt_amsl_m: 0.0,
                };
                Some((t, DEFAULT_HOME.ned_to(&at).x))
            })
            .collect()
    }

    #[test]
    fn fix_describes_the_truth_one_latency_ago() {
        for (latency_us, frame_us) in [(100_000, 4000), (300_000, 4000), (100_000, 1000), (0, 2000)]
        {
            let fixes = ramp(latency_us, frame_us);
            // Fixes every 100 ms from the latency on, none before.
            let first = latency_us.div_ceil(100_000) * 100_000;
            assert_eq!(fixes[0].0, first, "latency {latency_us}");
            assert_eq!(fixes.len() as u64, (2_000_000 - first) / 100_000 + 1);
            for (t, north) in fixes {
                let expect = (t - latency_us) as f64 * 1e-6;
                assert!(
                    (north - expect).abs() < 1e-6,
                    "fix at {t}: {north} vs {expect}"
                );
            }
        }
        // Beyond what the ring holds, the latency is capped (and reported so).
        let long = GpsConfig {
            latency_us: 10_000_000,
            ..SensorConfig::default().gps
        };
        assert_eq!(
            Gps::new(long, DEFAULT_HOME, rng::stream(1, 6)).latency_us(),
            3_000_000
        );
    }
}
