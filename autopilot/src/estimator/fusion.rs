//! The measurement models: GPS position and velocity at the delayed horizon, baro height,
//! magnetometer heading (the field's direction during an attitude fault) and (without GPS)
//! the gravity vector. Each is a few scalar updates with sparse rows of H, gated together
//! per sensor.
//!
//! Delayed GPS: the innovation is taken against the state of the fix's own instant (from
//! [`DelayBuffer`](super::delay::DelayBuffer)) and the correction applied to the current
//! state, with the current covariance. Over 100 ms the error state barely moves (a 5 cm/s
//! velocity error shifts position by 5 mm), so the correction due at the fix's instant is
//! the one due now to well under the GPS noise. This costs one ring lookup, where PX4's
//! EKF2 runs the whole filter at the delayed horizon and predicts forward with a second
//! observer.

use airframe::frames::{GRAVITY_MPS2, Geodetic};
use nalgebra::{Matrix3, Vector3};

use super::align::earth_field;
use super::align::mag_heading_error;
use super::covariance::{self, BA, BB, ErrState, POS, Row, TH, VEL};
use super::ekf::Ekf;
use super::monitor::{FaultFix, GpsVerdict, Verdict};
use super::params::HeightRef;
use super::state::rotate_yaw;
use crate::sensors::GpsSample;

/// Gravity fusion skips epochs whose mean specific force is further than this fraction
/// from g: the vehicle is accelerating and the accelerometer does not point down.
const GRAV_TOLERANCE: f64 = 0.1;

/// Fixes averaged before position and velocity are reset to the GPS after a time without
/// it. One fix (PX4 takes one) carries its white noise into where the vehicle holds, and
/// the fixes after it pull the estimate, and the vehicle, by as much again: an M8-class
/// receiver's 0.5 m per axis. Ten, a second at 10 Hz, bring that to a third; the receiver's
/// slow wander is common to them all and moves nothing.
const REJOIN_FIXES: u32 = 10;
/// A gap between fixes longer than this starts the average over, µs.
const REJOIN_GAP_US: u64 = 500_000;

/// The innovations of the fixes since GPS came back, NED, summed.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Rejoin {
    n: u32,
    last_us: u64,
    dpos: Vector3<f64>,
    dvel: Vector3<f64>,
}

impl Rejoin {
    /// Add a fix's innovations (against the state of its own instant); the means and their
    /// count once there are [`REJOIN_FIXES`].
    fn add(
        &mut self,
        time_us: u64,
        dpos: &Vector3<f64>,
        dvel: &Vector3<f64>,
    ) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        if self.n > 0 && time_us.saturating_sub(self.last_us) > REJOIN_GAP_US {
            *self = Rejoin::default();
        }
        self.n += 1;
        self.last_us = time_us;
        self.dpos += dpos;
        self.dvel += dvel;
        if self.n < REJOIN_FIXES {
            return None;
        }
        let n = f64::from(self.n);
        let means = (self.dpos / n, self.dvel / n, n);
        *self = Rejoin::default();
        Some(means)
    }
}

/// One scalar observation: H row, innovation against the nominal state, noise variance.
pub(super) struct Obs {
    pub row: Row,
    pub innov: f64,
    pub r: f64,
}

fn sq(x: f64) -> f64 {
    x * x
}

impl Ekf {
    /// Gate a group of scalars together (the group is rejected if any one fails, so a
    /// fix is used whole or not at all) and fuse them in sequence if it passes.
    pub(super) fn fuse_group(&mut self, dx: &mut ErrState, obs: &[Obs], gate: f64) -> bool {
        let Some((head, tail)) = obs.split_first() else {
            return true;
        };
        let passes = |o: &Obs, var: f64| {
            let y = o.innov - o.row.dot(dx);
            let ratio = y * y / var;
            !(ratio.is_nan() || ratio > gate * gate)
        };
        // All are gated against this P; the first is fused through it too, so its
        // projection serves both.
        let head_proj = head.row.project(&self.p, head.r);
        if !passes(head, head_proj.var)
            || !tail
                .iter()
                .all(|o| passes(o, o.row.project(&self.p, o.r).var))
        {
            return false;
        }
        covariance::fuse_scalar(&mut self.p, dx, &head.row, &head_proj, head.innov);
        for o in tail {
            let proj = o.row.project(&self.p, o.r);
            covariance::fuse_scalar(&mut self.p, dx, &o.row, &proj, o.innov);
        }
        true
    }

    /// Inject a correction into the nominal state and owe it to the stored past too.
    pub(super) fn apply(&mut self, dx: &ErrState) {
        self.nom.inject(dx);
        self.buffer.shift(
            &dx.fixed_rows::<3>(POS).into_owned(),
            &dx.fixed_rows::<3>(VEL).into_owned(),
        );
    }

    /// Move position and velocity by these steps (a reset), the stored past with them, and
    /// count them for whatever holds a position in this frame.
    pub(super) fn step_state(&mut self, dpos: &Vector3<f64>, dvel: &Vector3<f64>) {
        self.nom.pos += dpos;
        self.nom.vel += dvel;
        self.buffer.shift(dpos, dvel);
        let r = &mut self.resets;
        if *dpos != Vector3::zeros() {
            r.pos_count += 1;
            r.pos_sum_ned_m += dpos;
        }
        if *dvel != Vector3::zeros() {
            r.vel_count += 1;
            r.vel_sum_ned_mps += dvel;
        }
    }

    fn reset_tout_us(&self) -> u64 {
        (self.params.reset_tout_s * 1e6) as u64
    }

    /// Whether a fix passes the quality checks (EKF2_REQ_*).
    fn gps_usable(&self, g: &GpsSample) -> bool {
        let pr = &self.params;
        g.fix_type >= 3
            && g.satellites >= pr.req_nsats
            && g.eph_m <= pr.req_eph
            && g.epv_m <= pr.req_epv
            && g.lat_deg.is_finite()
            && g.lon_deg.is_finite()
            && g.alt_amsl_m.is_finite()
            && g.vel_ned_mps.iter().all(|v| v.is_finite())
    }

    /// Fuse a GPS fix against the state of the instant it describes.
    pub(super) fn fuse_gps(&mut self, g: &GpsSample) {
        let speed = self.nom.vel.x.hypot(self.nom.vel.y);
        if !self.frozen.check(g, speed) || !self.gps_usable(g) || !self.gps_for_heading(g) {
            return;
        }
        let pr = self.params;
        let fix = Geodetic {
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
            alt_amsl_m: g.alt_amsl_m,
        };
        let t_fix = g.time_us.saturating_sub((pr.gps_delay_ms * 1e3) as u64);
        let past = self.buffer.at(t_fix);
        let (pos_d, vel_d) = past.unwrap_or((self.nom.pos, self.nom.vel));
        // During an attitude fault: the specific-force velocity increment since the fix's
        // instant, NED (the stored past carries every correction since, so only the
        // strapdown's increments remain). See `vel_obs`.
        let dv_since = match past {
            Some(_) if self.monitor.in_fault() => {
                let span_s = self.time_us.saturating_sub(t_fix) as f64 * 1e-6;
                self.nom.vel - vel_d - Vector3::new(0.0, 0.0, GRAVITY_MPS2 * span_s)
            }
            _ => Vector3::zeros(),
        };
        let r_h = sq(g.eph_m.max(pr.gps_p_noise));
        let r_hgt = sq(pr.gps_hgt_scale * g.epv_m.max(pr.gps_p_noise));
        let r_vel = sq(pr.gps_v_noise);
        let mut dvel = g.vel_ned_mps - vel_d;
        let Some(origin) = self.origin else {
            self.set_origin(fix, &pos_d, &dvel, r_h, r_vel);
            return;
        };
        let dpos = origin.ned_to(&fix) - pos_d;
        if !self.gps_aiding() {
            // Starting again after EKF2_NOAID_TOUT: reset to the fixes, averaged.
            if let Some((dpos, dvel, n)) = self.rejoin.add(g.time_us, &dpos, &dvel) {
                self.step_state(&Vector3::new(dpos.x, dpos.y, 0.0), &dvel);
                self.reset_block(POS, 2, r_h / n);
                self.reset_block(VEL, 3, r_vel / n);
                self.last_aid_us = Some(self.time_us);
            }
            return;
        }
        match self.fault_velocity_reset(t_fix, &dvel, r_vel) {
            FaultFix::Skip => return,
            FaultFix::VelocityReset => dvel = Vector3::zeros(),
            FaultFix::Fuse => {}
        }
        let scale = if self.monitor.in_fault() {
            pr.fault_gate_scale
        } else {
            1.0
        };
        let mut dx = ErrState::zeros();
        // The fix observes the velocity error of its own instant: δv(t_fix) = δv +
        // [Δv]×·δθ, Δv = dv_since, since δv̇ = −[R̂f]×·δθ in between. After an upset the
        // velocity error grows by metres per second within the delay, and a fix taken as
        // the present would be blamed on the wrong tilt. Otherwise the term is nothing
        // (100 ms × g couples 1 mrad to 1 mm/s) and left out: with process noises far above
        // this build's sensors the filter held hover tilt to 0.07° RMS without it, 0.13°
        // with it.
        let skew = dv_since.cross_matrix();
        let vel_obs = [0, 1, 2].map(|i| Obs {
            row: Row::new(&[
                (VEL + i, 1.0),
                (TH, skew[(i, 0)]),
                (TH + 1, skew[(i, 1)]),
                (TH + 2, skew[(i, 2)]),
            ]),
            innov: dvel[i],
            r: r_vel,
        });
        // Normalized innovation of the whole vector (√ of a χ² with 3 degrees of freedom,
        // the covariances between axes neglected), for the attitude monitor.
        let sigmas = vel_obs
            .iter()
            .map(|o| o.innov * o.innov / o.row.project(&self.p, o.r).var)
            .sum::<f64>()
            .sqrt();
        let vel_ok = self.fuse_group(&mut dx, &vel_obs, scale * pr.gps_v_gate);
        // A fault found by this fix: without delay it is also the fix to reset to.
        if self.monitor_gps_velocity(sigmas, vel_ok)
            && self.fault_velocity_reset(t_fix, &dvel, r_vel) == FaultFix::VelocityReset
        {
            dvel = Vector3::zeros();
        }
        let pos_obs = [0, 1].map(|i| Obs {
            row: Row::unit(POS + i),
            innov: dpos[i],
            r: r_h,
        });
        let pos_ok = self.fuse_group(&mut dx, &pos_obs, scale * pr.gps_p_gate);
        let hgt_obs = [Obs {
            row: Row::unit(POS + 2),
            innov: dpos.z,
            r: r_hgt,
        }];
        let hgt_ok = pr.hgt_ref != HeightRef::Gps
            || self.fuse_group(&mut dx, &hgt_obs, scale * pr.gps_p_gate);
        self.apply(&dx);
        self.rejected.gps_vel += u32::from(!vel_ok);
        self.rejected.gps_pos += u32::from(!pos_ok);
        self.rejected.gps_hgt += u32::from(!hgt_ok);
        if vel_ok || pos_ok {
            self.last_aid_us = Some(self.time_us);
        }
        let (now, tout) = (self.time_us, self.reset_tout_us());
        if self.streaks.gps_vel.fire_every(!vel_ok, now, tout) {
            self.step_state(&Vector3::zeros(), &(dvel - dx.fixed_rows::<3>(VEL)));
            self.reset_block(VEL, 3, r_vel);
        }
        if self.streaks.gps_pos.fire_every(!pos_ok, now, tout) {
            let left = dpos - dx.fixed_rows::<3>(POS);
            self.step_state(&Vector3::new(left.x, left.y, 0.0), &Vector3::zeros());
            self.reset_block(POS, 2, r_h);
            self.resets.pos_to_rejected_gps += 1;
        }
    }

    /// Make the first good fix the local origin: the position of the fix's instant becomes
    /// zero, the height datum the fix's altitude (the baro offset keeps the baro consistent
    /// with it), and velocity is reset to the fix's.
    fn set_origin(
        &mut self,
        fix: Geodetic,
        pos_d: &Vector3<f64>,
        dvel: &Vector3<f64>,
        r_h: f64,
        r_vel: f64,
    ) {
        self.step_state(&-pos_d, dvel);
        if let Some(old) = self.alt_ref_m {
            self.nom.baro_offset += old - fix.alt_amsl_m - pos_d.z;
        }
        self.alt_ref_m = Some(fix.alt_amsl_m);
        self.origin = Some(fix);
        self.reset_block(POS, 2, r_h);
        self.reset_block(VEL, 3, r_vel);
        self.last_aid_us = Some(self.time_us);
    }

    /// Fuse a baro pressure altitude: pressure_alt = alt_ref − z + offset.
    pub(super) fn fuse_baro(&mut self, pressure_alt_m: f64) {
        if !pressure_alt_m.is_finite() {
            self.baro_watch.on_sample(self.time_us, false);
            return;
        }
        let z = self.nom.pos.z;
        let alt_ref = *self.alt_ref_m.get_or_insert(pressure_alt_m + z);
        let predicted = alt_ref - z + self.nom.baro_offset;
        if !self.baro_init {
            self.nom.baro_offset += pressure_alt_m - predicted;
            self.baro_init = true;
            return;
        }
        let r = sq(self.params.baro_noise);
        let obs = [Obs {
            row: Row::new(&[(POS + 2, -1.0), (BB, 1.0)]),
            innov: pressure_alt_m - predicted,
            r,
        }];
        let mut dx = ErrState::zeros();
        let ok = self.fuse_group(&mut dx, &obs, self.params.baro_gate);
        self.apply(&dx);
        self.rejected.baro += u32::from(!ok);
        self.baro_watch.on_sample(self.time_us, ok);
        let (now, tout) = (self.time_us, self.reset_tout_us());
        if self.streaks.baro.fire_every(!ok, now, tout) {
            self.nom.baro_offset += pressure_alt_m - predicted;
            self.reset_block(BB, 1, r);
        }
    }

    /// Check the sample against the attitude (`monitor.rs`); then, during an attitude
    /// fault, fuse the field's direction, and otherwise the magnetic heading as a rotation
    /// about NED down only (H = [0 0 1] on δθ): the tilt is left to gravity and GPS, and the
    /// field's inclination never enters.
    pub(super) fn fuse_mag(&mut self, field_gauss: &Vector3<f64>) {
        if !self.heading_aligned() {
            self.mag_for_heading(field_gauss);
            return;
        }
        if self.monitor_attitude(field_gauss) {
            if !self.monitor.field_doubted {
                self.fuse_mag_vector(field_gauss);
            }
            return;
        }
        if !self.tilt_settled() {
            return;
        }
        let decl = self.params.mag_decl_deg.to_radians();
        let Some(err) = mag_heading_error(&self.nom.att, field_gauss, decl) else {
            return;
        };
        // The heading is measured through the estimated tilt: a tilt error ε about the
        // field's horizontal direction u leaks tan(inclination)·ε of the vertical field
        // into it. Counting that as noise keeps a badly tilted filter from locking onto a
        // wrong heading while H stays free of tilt.
        let m = self.nom.att.transform_vector(field_gauss);
        let h2 = m.x * m.x + m.y * m.y;
        let (ux, uy) = (m.x / h2.sqrt(), m.y / h2.sqrt());
        let p = &self.p;
        let tilt_var =
            ux * ux * p[(TH, TH)] + 2.0 * ux * uy * p[(TH, TH + 1)] + uy * uy * p[(TH + 1, TH + 1)];
        let r = sq(self.params.head_noise) + m.z * m.z / h2 * tilt_var;
        let obs = [Obs {
            row: Row::unit(TH + 2),
            innov: err,
            r,
        }];
        let mut dx = ErrState::zeros();
        let ok = self.fuse_group(&mut dx, &obs, self.params.hdg_gate);
        self.apply(&dx);
        self.rejected.mag += u32::from(!ok);
        let (now, tout) = (self.time_us, self.reset_tout_us());
        if self.streaks.mag.fire_every(!ok, now, tout) {
            self.nom.att = rotate_yaw(&self.nom.att, err);
            self.resets.yaw_count += 1;
            self.resets.yaw_sum_rad += err;
            self.reset_block(TH + 2, 1, sq(self.params.head_noise));
        }
    }

    /// During an attitude fault, fuse the field's direction: the rotation φ that turns the
    /// measured field (rotated to NED with R̂) onto the learned one is δθ's part across the
    /// field, so two scalars e·φ with H = eᵀ on δθ, e ⊥ b̂, observe it exactly at any angle
    /// (the rotation about b̂ is left to GPS velocity). The direction alone: a strength
    /// error cannot enter.
    fn fuse_mag_vector(&mut self, field_gauss: &Vector3<f64>) {
        let Some(reference) = self.monitor.field_ned else {
            return;
        };
        let u = self.nom.att.transform_vector(field_gauss).normalize();
        let b = reference.normalize();
        let axis = u.cross(&b);
        let s = axis.norm();
        let phi = if s > 1e-12 {
            axis * (s.atan2(u.dot(&b)) / s)
        } else {
            Vector3::zeros()
        };
        let helper = if b.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = b.cross(&helper).normalize();
        let e2 = b.cross(&e1);
        let r = sq(self.params.mag_noise / reference.norm());
        let obs = [e1, e2].map(|e| Obs {
            row: Row::new(&[(TH, e.x), (TH + 1, e.y), (TH + 2, e.z)]),
            innov: e.dot(&phi),
            r,
        });
        let mut dx = ErrState::zeros();
        let gate = self.params.fault_gate_scale * self.params.mag_gate;
        let ok = self.fuse_group(&mut dx, &obs, gate);
        self.apply(&dx);
        self.rejected.mag += u32::from(!ok);
    }

    /// Without GPS, or while the tilt is unsettled, the mean specific force over a prediction
    /// step is taken as gravity
    /// (PX4's gravity-vector fusion, EKF2_GRAV_NOISE): R̂(f − b̂_a) ≈ −g·e_z + g·(δθ × e_z)
    /// + R̂·δb_a, whose north and east components observe tilt and accelerometer bias.
    pub(super) fn fuse_gravity(&mut self, f_ned: &Vector3<f64>, rot: &Matrix3<f64>) {
        let g = GRAVITY_MPS2;
        if (f_ned.norm() / g - 1.0).abs() > GRAV_TOLERANCE {
            return;
        }
        let r = sq(self.params.grav_noise);
        let row = |th: (usize, f64), k: usize| {
            Row::new(&[
                th,
                (BA, rot[(k, 0)]),
                (BA + 1, rot[(k, 1)]),
                (BA + 2, rot[(k, 2)]),
            ])
        };
        let obs = [
            Obs {
                row: row((TH + 1, g), 0),
                innov: f_ned.x,
                r,
            },
            Obs {
                row: row((TH, -g), 1),
                innov: f_ned.y,
                r,
            },
        ];
        let mut dx = ErrState::zeros();
        self.fuse_group(&mut dx, &obs, self.params.grav_gate);
        self.apply(&dx);
    }
}

// The EKF's side of the attitude monitor (`monitor.rs` detects; this responds).
impl Ekf {
    /// Check a magnetometer sample against the attitude (learning the reference from it if
    /// there is none yet and the tilt is trusted); true while in an attitude fault.
    pub(super) fn monitor_attitude(&mut self, field_gauss: &Vector3<f64>) -> bool {
        if !field_gauss.iter().all(|x| x.is_finite()) {
            return self.monitor.in_fault();
        }
        let field_est = self.nom.att.transform_vector(field_gauss);
        let decl = self.params.mag_decl_deg.to_radians();
        if self.monitor.field_ned.is_none() && self.tilt_settled() {
            self.monitor.field_ned = earth_field(&self.nom.att, field_gauss, decl);
        }
        let settled =
            (0..3).all(|i| self.p[(TH + i, TH + i)] <= self.params.settled_att_sigma.powi(2));
        let verdict = self.monitor.observe_field(
            self.time_us,
            &field_est,
            self.tilt_settled(),
            settled,
            &self.params,
        );
        match verdict {
            Verdict::Entered => self.open_attitude(),
            // GPS velocity has held the attitude while the field disagreed (a reference
            // learned beside steel, a disturbance of the same strength): keep the attitude,
            // take the field as it now is, rather than fault again and again.
            Verdict::Relearn if self.tilt_settled() => {
                self.monitor.field_ned = earth_field(&self.nom.att, field_gauss, decl);
            }
            _ => {}
        }
        matches!(verdict, Verdict::Entered | Verdict::InFault)
    }

    /// After a GPS velocity fusion whose normalized innovation was `sigmas`: true if an
    /// attitude fault began.
    pub(super) fn monitor_gps_velocity(&mut self, sigmas: f64, accepted: bool) -> bool {
        let verdict =
            self.monitor
                .observe_gps_velocity(self.time_us, sigmas, !accepted, self.tilt_settled());
        match verdict {
            GpsVerdict::Entered => self.open_attitude(),
            // A doubted field has pulled the attitude to itself: open the tilt again for GPS
            // alone (the heading waits for the heading fusion: without the field nothing in
            // hover observes it, and opened it would wander with the tilt's corrections).
            GpsVerdict::FieldDoubted => {
                let var = self.params.fault_att_sigma.powi(2);
                self.reset_block(TH, 2, var);
            }
            GpsVerdict::Nothing => {}
        }
        verdict == GpsVerdict::Entered
    }

    /// Forget what the attitude was believed to be: its correlations with velocity and
    /// biases were built on a wrong rotation.
    fn open_attitude(&mut self) {
        let var = self.params.fault_att_sigma.powi(2);
        self.reset_block(TH, 3, var);
        self.streaks.mag.reset();
    }

    /// In a fault, apply what the monitor makes of a GPS fix of the instant `t_fix_us`
    /// (`AttitudeMonitor::fix_use`): on a velocity reset the velocity takes the fix's
    /// innovation `dvel` and its variance the fix's noise `r_vel`.
    pub(super) fn fault_velocity_reset(
        &mut self,
        t_fix_us: u64,
        dvel: &Vector3<f64>,
        r_vel: f64,
    ) -> FaultFix {
        let use_of_fix = self.monitor.fix_use(t_fix_us);
        if use_of_fix == FaultFix::VelocityReset {
            self.step_state(&Vector3::zeros(), dvel);
            self.reset_block(VEL, 3, r_vel);
        }
        use_of_fix
    }
}
