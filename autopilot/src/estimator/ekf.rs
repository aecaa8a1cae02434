//! The error-state EKF: alignment, strapdown on every IMU sample, covariance prediction on
//! accumulated increments, and the estimate with its validity flags. The measurement
//! models are in `fusion.rs`.

use airframe::frames::Geodetic;
use nalgebra::{UnitQuaternion, Vector3};

use super::align::{Aligner, Alignment};
use super::baro_watch::BaroWatch;
use super::covariance::{self, BA, BB, BG, Cov, N, POS, PredictStep, ProcessNoise, TH, VEL, WIND};
use super::delay::DelayBuffer;
use super::estimate::{Estimate, EstimatorFlags, RejectCounts, Resets, TestRatios};
use super::fusion::Rejoin;
use super::gps_check::FrozenFix;
use super::heading::HeadingSearch;
use super::monitor::AttitudeMonitor;
use super::params::{EkfParams, PX4_PREDICT_S};
use super::state::Nominal;
use super::turbulence::Turbulence;
use crate::hysteresis::Sustained;
use crate::sensors::{ImuSample, SensorInput};

/// Covariance prediction period, µs: every 2nd frame at 250 Hz, 4th at 500 Hz, 8th at
/// 1 kHz, so at least 100 Hz at every HIL rate (PX4 predicts at 100 Hz).
const PREDICT_US: u64 = 8000;
/// IMU steps are clamped to PX4's 0.125–20 ms: a longer gap is a lost link, not motion.
const DT_MIN_US: u64 = 125;
/// See [`DT_MIN_US`].
const DT_MAX_US: u64 = 20_000;
/// Heading variance when alignment found no magnetometer: heading unknown, rad².
const YAW_VAR_UNKNOWN: f64 = 3.0;

/// Increments summed between covariance predictions.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Accum {
    /// Time covered, µs.
    pub dt_us: u64,
    /// Specific-force velocity increment, NED, m/s.
    pub dv_ned: Vector3<f64>,
}

/// Each sensor's current run of rejections (EKF2_RESET_TOUT resets the states to it).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Streaks {
    /// GPS horizontal position.
    pub gps_pos: Sustained,
    /// GPS velocity.
    pub gps_vel: Sustained,
    /// Barometer.
    pub baro: Sustained,
    /// Magnetometer heading.
    pub mag: Sustained,
}

/// The extended Kalman filter.
#[derive(Debug, Clone)]
pub struct Ekf {
    pub(super) params: EkfParams,
    pub(super) nom: Nominal,
    pub(super) p: Cov,
    aligner: Aligner,
    pub(super) aligned: bool,
    pub(super) time_us: u64,
    last_imu_us: Option<u64>,
    gyro: Option<Vector3<f64>>,
    accel: Option<Vector3<f64>>,
    rate: Vector3<f64>,
    pub(super) accum: Accum,
    pub(super) buffer: DelayBuffer,
    pub(super) origin: Option<Geodetic>,
    /// AMSL altitude of z = 0: the first baro reading until there is an origin, then the
    /// origin's altitude.
    pub(super) alt_ref_m: Option<f64>,
    pub(super) baro_init: bool,
    /// Last time a GPS position or velocity was fused, µs.
    pub(super) last_aid_us: Option<u64>,
    pub(super) streaks: Streaks,
    pub(super) rejected: RejectCounts,
    /// The steps the state took by itself.
    pub(super) resets: Resets,
    /// Repeated GPS fixes.
    pub(super) frozen: FrozenFix,
    /// The fixes since GPS came back, until they are reset to.
    pub(super) rejoin: Rejoin,
    /// The barometer's health.
    pub(super) baro_watch: BaroWatch,
    /// Looking for the heading (none while it is known).
    pub(super) heading_search: Option<Box<HeadingSearch>>,
    /// Bias variances set aside while bias learning is inhibited.
    bias_var_saved: Option<[f64; 6]>,
    /// Gross attitude errors the gyro never saw.
    pub(super) monitor: AttitudeMonitor,
    /// How gusty the air has been (the wind's process noise).
    turbulence: Turbulence,
    /// Airborne, as the commander's land detector last said (PX4's EKF2 takes
    /// vehicle_land_detected alike): drag and gravity fusion depend on it.
    pub(super) in_air: bool,
}

impl Ekf {
    /// A filter waiting to align.
    pub fn new(params: EkfParams) -> Ekf {
        Ekf {
            params,
            nom: Nominal::at_rest(UnitQuaternion::identity()),
            p: Cov::identity(),
            aligner: Aligner::default(),
            aligned: false,
            time_us: 0,
            last_imu_us: None,
            gyro: None,
            accel: None,
            rate: Vector3::zeros(),
            accum: Accum::default(),
            buffer: DelayBuffer::default(),
            origin: None,
            alt_ref_m: None,
            baro_init: false,
            last_aid_us: None,
            streaks: Streaks::default(),
            rejected: RejectCounts::default(),
            resets: Resets::default(),
            frozen: FrozenFix::default(),
            rejoin: Rejoin::default(),
            baro_watch: BaroWatch::default(),
            heading_search: None,
            bias_var_saved: None,
            monitor: AttitudeMonitor::default(),
            turbulence: Turbulence::default(),
            in_air: false,
        }
    }

    /// Whether the vehicle is airborne (from the commander's land detector).
    pub fn set_in_air(&mut self, in_air: bool) {
        self.in_air = in_air;
    }

    /// Back to the state of [`Ekf::new`] with the same parameters.
    pub fn reset(&mut self) {
        *self = Ekf::new(self.params);
    }

    /// New noise figures, gates and delays from the next frame on (the state is kept).
    pub fn set_params(&mut self, params: EkfParams) {
        self.params = params;
    }

    /// The parameters in use.
    pub fn params(&self) -> &EkfParams {
        &self.params
    }

    /// Advance by one HIL_SENSOR frame: propagate with its IMU sample, then fuse what else
    /// it carries.
    pub fn update(&mut self, input: &SensorInput) {
        self.update_on(&input.imu, input);
    }

    /// [`Ekf::update`] flying on `imu` (the voted sample) in place of the frame's own, the
    /// rest of `input` as it came: the caller need not copy the frame to swap its IMU.
    pub fn update_on(&mut self, imu: &ImuSample, input: &SensorInput) {
        let now = imu.time_us;
        // A non-finite sample is dropped (the previous one held), never integrated.
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        self.gyro = imu.gyro_radps.filter(finite).or(self.gyro);
        self.accel = imu.accel_mps2.filter(finite).or(self.accel);
        if !self.aligned {
            let decl = self.params.mag_decl_deg.to_radians();
            let mut input = SensorInput {
                imu: *imu,
                ..*input
            };
            if !self.params.has_mag {
                input.mag = None;
            }
            if let Some(al) = self.aligner.update(&input, self.params.align_s, decl) {
                self.initialize(&al);
            }
            self.time_us = now;
            self.last_imu_us = Some(now);
            return;
        }
        // A repeated or older frame carries nothing new (SPEC §3 lockstep).
        let Some(dt_us) = self.last_imu_us.and_then(|t| now.checked_sub(t)) else {
            return;
        };
        if dt_us == 0 {
            return;
        }
        self.last_imu_us = Some(now);
        self.time_us = now;
        let dt_us = dt_us.clamp(DT_MIN_US, DT_MAX_US);
        if let (Some(g), Some(a)) = (self.gyro, self.accel) {
            let inc = self.nom.propagate(&g, &a, dt_us as f64 * 1e-6);
            self.rate = inc.rate;
            self.accum.dt_us += dt_us;
            self.accum.dv_ned += inc.dv_ned;
        }
        if self.accum.dt_us >= PREDICT_US {
            self.predict_covariance();
        }
        if let Some(b) = input.baro {
            self.fuse_baro(b.pressure_alt_m);
        }
        self.baro_watch.on_frame(now);
        if let Some(m) = input.mag.filter(|_| self.params.has_mag) {
            self.fuse_mag(&m.field_gauss);
        }
        if let Some(g) = input.gps {
            self.fuse_gps(&g);
        }
    }

    /// Put the attitude at `attitude` with an error of `sigma_rad` (1 σ per axis), forgetting
    /// its correlations: for a known large error (a test's 30° start, an external reset).
    /// Before alignment this is the alignment.
    pub fn reset_attitude(&mut self, attitude: UnitQuaternion<f64>, sigma_rad: f64) {
        if !self.aligned {
            self.initialize(&Alignment {
                att: attitude,
                heading_from_mag: true,
                field_ned: None,
            });
        }
        self.nom.att = attitude;
        self.reset_block(TH, 3, sigma_rad * sigma_rad);
    }

    /// The current estimate.
    pub fn estimate(&self) -> Estimate {
        let sigma = |i: usize| {
            Vector3::new(
                self.p[(i, i)],
                self.p[(i + 1, i + 1)],
                self.p[(i + 2, i + 2)],
            )
            .map(f64::sqrt)
        };
        let att_sigma_rad = sigma(TH);
        let vel_sigma_mps = sigma(VEL);
        let pos_sigma_m = sigma(POS);
        let pr = &self.params;
        // Horizontal accuracies as PX4 reports them (eph, evh): the DRMS, √(σ_N² + σ_E²).
        let eph = pos_sigma_m.x.hypot(pos_sigma_m.y);
        let evh = vel_sigma_mps.x.hypot(vel_sigma_mps.y);
        let ratios = TestRatios {
            vel: evh / pr.vel_valid_sigma,
            pos_horiz: eph / pr.hpos_valid_sigma,
            pos_vert: pos_sigma_m.z / pr.alt_valid_sigma,
            heading: att_sigma_rad.z / pr.yaw_valid_sigma,
        };
        let tilt_valid = self.aligned && att_sigma_rad.x.max(att_sigma_rad.y) < pr.tilt_valid_sigma;
        // Nothing horizontal is estimated in the air before the heading is known.
        let horizontal = self.aligned && (self.heading_aligned() || !self.in_air);
        let flags = EstimatorFlags {
            attitude_valid: tilt_valid && att_sigma_rad.z < pr.yaw_valid_sigma,
            tilt_valid,
            velocity_valid: horizontal && evh < pr.vel_valid_sigma,
            horiz_pos_valid: horizontal && self.origin.is_some() && eph < pr.hpos_valid_sigma,
            alt_valid: self.aligned
                && self.alt_ref_m.is_some()
                && pos_sigma_m.z < pr.alt_valid_sigma,
        };
        Estimate {
            time_us: self.time_us,
            attitude: self.nom.att,
            rate_body_radps: self.rate,
            vel_ned_mps: self.nom.vel,
            pos_ned_m: self.nom.pos,
            origin: self.origin,
            gyro_bias: self.nom.gyro_bias,
            accel_bias: self.nom.accel_bias,
            baro_offset_m: self.nom.baro_offset,
            wind_ne_mps: self.nom.wind_ne,
            flags,
            ratios,
            att_sigma_rad,
            vel_sigma_mps,
            pos_sigma_m,
            rejected: self.rejected,
            attitude_faults: self.monitor.faults,
            attitude_fault: self.monitor.in_fault(),
            resets: self.resets,
            gps_stuck: self.frozen.stuck(),
            baro_failed: self.baro_watch.failed(),
            heading_aligned: self.aligned && self.heading_aligned(),
            gps_aided: self.gps_aiding(),
        }
    }

    /// The error-state covariance (for tests and logs).
    pub fn covariance(&self) -> &Cov {
        &self.p
    }

    /// Start from an alignment: at rest at the alignment point, biases zero.
    fn initialize(&mut self, al: &Alignment) {
        let pr = self.params;
        self.nom = Nominal::at_rest(al.att);
        self.p = Cov::zeros();
        let yaw_var = if al.heading_from_mag {
            pr.yawerr_init * pr.yawerr_init
        } else {
            YAW_VAR_UNKNOWN
        };
        let diag = [
            (TH, pr.angerr_init * pr.angerr_init),
            (VEL, pr.vel_init * pr.vel_init),
            // Position is relative to where the vehicle aligned: known, until an origin.
            (POS, 1e-4),
            (BG, pr.gbias_init * pr.gbias_init),
            (BA, pr.abias_init * pr.abias_init),
        ];
        for (first, var) in diag {
            for i in first..first + 3 {
                self.p[(i, i)] = var;
            }
        }
        self.p[(TH + 2, TH + 2)] = yaw_var;
        self.p[(BB, BB)] = pr.baro_noise * pr.baro_noise;
        for i in WIND..WIND + 2 {
            self.p[(i, i)] = pr.wind_init * pr.wind_init;
        }
        self.monitor.field_ned = al.field_ned;
        self.heading_search = (!al.heading_from_mag).then(|| HeadingSearch::new(&al.att));
        self.aligned = true;
    }

    /// Propagate P over the accumulated increments, record the state for delayed fusion,
    /// and hold tilt with gravity when nothing else observes it.
    fn predict_covariance(&mut self) {
        let pr = &self.params;
        let dt = self.accum.dt_us as f64 * 1e-6;
        let q = ProcessNoise {
            angle: pr.gyr_noise * pr.gyr_noise * PX4_PREDICT_S,
            vel: pr.acc_noise * pr.acc_noise * PX4_PREDICT_S,
            gyro_bias: pr.gyr_b_noise * pr.gyr_b_noise * PX4_PREDICT_S,
            accel_bias: pr.acc_b_noise * pr.acc_b_noise * PX4_PREDICT_S,
            baro_bias: pr.baro_b_nsd * pr.baro_b_nsd,
            wind: self.turbulence.q2(pr.wind_nsd * pr.wind_nsd),
        };
        let step = PredictStep {
            dt,
            rot: *self.nom.att.to_rotation_matrix().matrix(),
            dv_ned: self.accum.dv_ned,
        };
        covariance::predict(&mut self.p, &step, &q);
        self.inhibit_bias_learning();
        self.buffer.push(self.time_us, &self.nom.pos, &self.nom.vel);
        self.predict_heading(&self.accum.dv_ned.clone(), dt);
        let f_ned = self.accum.dv_ned / dt;
        if self.fuses_gravity() {
            self.fuse_gravity(&f_ned, &step.rot);
        }
        if self.in_air
            && self.params.drag_ctrl
            && !self.monitor.in_fault()
            && self.heading_aligned()
        {
            let f_body = step.rot.transpose() * f_ned;
            self.fuse_drag(&f_body, &step.rot);
            if self.gps_aiding() {
                if let Some(w) = self.air_data_wind(&f_body, &step.rot) {
                    self.turbulence.sample(self.time_us, w);
                }
            } else {
                self.turbulence.interrupt();
            }
        }
        self.accum = Accum::default();
    }

    /// Whether to take the specific force as gravity now. On the ground, without GPS or
    /// while the tilt is unsettled: at rest it is gravity. In flight only while GPS aids and
    /// the tilt is unsettled (alignment, a reset): a multirotor's accelerometer reads its
    /// thrust along −z_B at any tilt, so without GPS the fusion takes every acceleration
    /// for a level error and, through the tilt's correlations, drags the velocity along
    /// with a shrinking σ — the hold then chases a velocity that is not there. Never in an
    /// attitude fault, where the vehicle may truly be tilted and accelerating.
    fn fuses_gravity(&self) -> bool {
        if self.monitor.in_fault() {
            return false;
        }
        if self.in_air {
            self.gps_aiding() && !self.tilt_settled()
        } else {
            !self.gps_aiding() || !self.tilt_settled()
        }
    }

    /// While the attitude is uncertain, velocity errors must go to the attitude: learning the
    /// biases then (with R̂ itself wrong) stores a tilt error as a bias, which at rest is
    /// unobservable ever after. So, like PX4's accel-bias inhibition, the bias states are
    /// frozen — rows and columns zeroed, variances set aside — while the attitude σ exceeds
    /// twice `settled_att_sigma`, and restored uncorrelated once it is below it.
    fn inhibit_bias_learning(&mut self) {
        let att_var = (0..3).map(|i| self.p[(TH + i, TH + i)]).fold(0.0, f64::max);
        // Stop above twice the bound, resume below it: no flicker at the bound.
        let bound = self.params.settled_att_sigma;
        let stop = if self.bias_var_saved.is_some() {
            bound
        } else {
            2.0 * bound
        };
        let inhibit = att_var > stop * stop;
        match (inhibit, self.bias_var_saved) {
            (true, saved) => {
                let var: [f64; 6] = std::array::from_fn(|k| self.p[(BG + k, BG + k)]);
                let keep = saved.unwrap_or(var);
                self.reset_block(BG, 6, 0.0);
                self.bias_var_saved = Some(keep);
            }
            (false, Some(saved)) => {
                for (k, var) in saved.iter().enumerate() {
                    self.p[(BG + k, BG + k)] = *var;
                }
                self.bias_var_saved = None;
            }
            (false, None) => {}
        }
    }

    /// Whether the tilt σ is within `settled_att_sigma`.
    pub(super) fn tilt_settled(&self) -> bool {
        let var = self.p[(TH, TH)].max(self.p[(TH + 1, TH + 1)]);
        var <= self.params.settled_att_sigma.powi(2)
    }

    /// Whether GPS was fused within EKF2_NOAID_TOUT.
    pub(super) fn gps_aiding(&self) -> bool {
        let tout_us = (self.params.noaid_tout_s * 1e6) as u64;
        self.last_aid_us
            .is_some_and(|t| self.time_us.saturating_sub(t) <= tout_us)
    }

    /// Set the variance of states `first..first + len` to `var` and forget their
    /// correlations (after a reset of those states).
    pub(super) fn reset_block(&mut self, first: usize, len: usize, var: f64) {
        for i in first..first + len {
            for j in 0..N {
                self.p[(i, j)] = 0.0;
                self.p[(j, i)] = 0.0;
            }
            self.p[(i, i)] = var;
        }
    }
}
