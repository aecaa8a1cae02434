//! The EKF's parameters. Where PX4's EKF2 has a parameter for the same thing the field is
//! named after it and keeps its meaning and unit (EKF2_GYR_NOISE → `gyr_noise`).
//!
//! PX4 applies its process noises as a variance of (noise·dt)² per 10 ms filter step
//! (EKF2_PREDICT_US). We predict at our own period, so we apply the equivalent variance
//! rate noise²·[`PX4_PREDICT_S`] per second: identical to PX4 at its rate, independent of
//! ours.

/// PX4 EKF2's filter step (EKF2_PREDICT_US = 10 ms), s: the time base of its process noises.
pub const PX4_PREDICT_S: f64 = 0.01;

/// Tuning, validity bounds and timeouts of [`super::Ekf`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfParams {
    /// EKF2_GPS_DELAY: age of a GPS fix when it arrives, ms (0–300).
    pub gps_delay_ms: f64,
    /// EKF2_MAG_DECL: magnetic declination, degrees east of true north.
    pub mag_decl_deg: f64,
    /// EKF2_GYR_NOISE: rate gyro noise for covariance prediction, rad/s.
    pub gyr_noise: f64,
    /// EKF2_ACC_NOISE: accelerometer noise for covariance prediction, m/s².
    pub acc_noise: f64,
    /// EKF2_GYR_B_NOISE: gyro bias process noise, rad/s².
    pub gyr_b_noise: f64,
    /// EKF2_ACC_B_NOISE: accelerometer bias process noise, m/s³.
    pub acc_b_noise: f64,
    /// Baro offset random walk, m/√s (the baro's drift: 0.5 m/√h ≈ 0.0083 m/√s).
    pub baro_b_nsd: f64,
    /// EKF2_GPS_P_NOISE: floor of the GPS position noise (the fix's eph/epv if larger), m.
    pub gps_p_noise: f64,
    /// EKF2_GPS_V_NOISE: GPS velocity noise, m/s.
    pub gps_v_noise: f64,
    /// EKF2_HGT_REF: the height reference, baro (0, the default here) or GPS (1).
    pub hgt_ref: HeightRef,
    /// GPS height noise as a multiple of max(epv, gps_p_noise): PX4's 1.5, raised because
    /// GPS height errors are correlated over minutes and fused at 10 Hz as if white.
    pub gps_hgt_scale: f64,
    /// EKF2_BARO_NOISE: barometric height noise, m.
    pub baro_noise: f64,
    /// EKF2_HEAD_NOISE: magnetic heading noise, rad.
    pub head_noise: f64,
    /// EKF2_GRAV_NOISE: accelerometer noise for gravity-vector (tilt) fusion, m/s².
    pub grav_noise: f64,
    /// EKF2_MAG_NOISE: magnetometer noise for fusing the field's direction (only during an
    /// attitude fault), gauss.
    pub mag_noise: f64,
    /// EKF2_GPS_P_GATE: GPS position innovation gate, σ.
    pub gps_p_gate: f64,
    /// EKF2_GPS_V_GATE: GPS velocity innovation gate, σ.
    pub gps_v_gate: f64,
    /// EKF2_BARO_GATE: baro height innovation gate, σ.
    pub baro_gate: f64,
    /// EKF2_HDG_GATE: heading innovation gate, σ.
    pub hdg_gate: f64,
    /// Gravity-vector innovation gate, σ.
    pub grav_gate: f64,
    /// EKF2_MAG_GATE: field-direction innovation gate, σ.
    pub mag_gate: f64,
    /// EKF2_REQ_EPH: largest eph for a usable fix, m (PX4: 3; raised so the noisy sensor
    /// preset's 3.4 m fixes are still used).
    pub req_eph: f64,
    /// EKF2_REQ_EPV: largest epv for a usable fix, m (PX4: 5; raised likewise for 6.7 m).
    pub req_epv: f64,
    /// EKF2_REQ_NSATS: fewest satellites for a usable fix.
    pub req_nsats: u8,
    /// EKF2_NOAID_TOUT: time without GPS aiding after which tilt is held by gravity-vector
    /// fusion and velocity/position count as dead reckoning, s.
    pub noaid_tout_s: f64,
    /// Continuous rejection after which a sensor's states are reset to it, s (PX4's
    /// reset_timeout_max, 7 s).
    pub reset_tout_s: f64,
    /// Alignment window: accelerometer and magnetometer averaged this long before the
    /// attitude is initialized, s.
    pub align_s: f64,
    /// EKF2_ANGERR_INIT: tilt error after alignment, 1 σ, rad.
    pub angerr_init: f64,
    /// Heading error after magnetometer alignment, 1 σ, rad.
    pub yawerr_init: f64,
    /// EKF2_GBIAS_INIT: initial gyro bias uncertainty, rad/s (PX4's 0.1 is for uncalibrated
    /// parts; this build's gyro is a 10 °/h class one).
    pub gbias_init: f64,
    /// EKF2_ABIAS_INIT: initial accelerometer bias uncertainty, m/s² (PX4: 0.2). At rest a
    /// horizontal bias is indistinguishable from tilt, so this also bounds the tilt σ there.
    pub abias_init: f64,
    /// Initial velocity uncertainty (the vehicle is assumed at rest while aligning), m/s.
    pub vel_init: f64,
    /// Attitude σ that counts as settled, rad. While the tilt σ exceeds it the heading is
    /// not fused (a wrong tilt turns the field's vertical part into a wrong heading) and
    /// gravity is fused even with GPS; biases are learned only once every axis is below
    /// it, and stop being learned above twice it.
    pub settled_att_sigma: f64,
    /// Attitude valid while the tilt error σ is below this, rad.
    pub tilt_valid_sigma: f64,
    /// … and the heading error σ below this, rad.
    pub yaw_valid_sigma: f64,
    /// Velocity valid while its horizontal accuracy √(σ_N² + σ_E²) is below this, m/s
    /// (PX4's COM_VEL_FS_EVH).
    pub vel_valid_sigma: f64,
    /// Attitude fault: the measured field, rotated to NED with the estimated attitude, is
    /// further than this from the learned Earth field, degrees (noise: ~1° RMS with the
    /// default sensors, ~2.5° with the noisy preset) …
    pub fault_angle_deg: f64,
    /// … for this long, s.
    pub fault_time_s: f64,
    /// Attitude σ a fault opens the covariance to, rad.
    pub fault_att_sigma: f64,
    /// GPS and field-direction gates are this many times wider during a fault: the errors
    /// the linear model sees at tens of degrees are off by their second-order terms.
    pub fault_gate_scale: f64,
    /// A fault that has not cleared after this long is ended (gravity fusion resumes; if
    /// the tilt is settled the field, not the attitude, is taken to be what was wrong and
    /// is learned again), s.
    pub fault_tout_s: f64,
    /// Horizontal position valid while its accuracy √(σ_N² + σ_E²) is below this, m (PX4's
    /// COM_POS_FS_EPH, 5 m, on the EKF's own uncertainty: what ESTIMATOR_STATUS reports as
    /// pos_horiz_accuracy).
    pub hpos_valid_sigma: f64,
    /// Altitude valid while its σ is below this, m.
    pub alt_valid_sigma: f64,
    /// SYS_HAS_MAG: the vehicle has a magnetometer. Without one (0) the heading is unknown
    /// until the vehicle has flown: it is found from GPS velocity (`yaw_gsf.rs`), and until
    /// then nothing horizontal is estimated in the air.
    pub has_mag: bool,
    /// EKF2_DRAG_CTRL: fuse the drag specific force in flight (the multirotor's airspeed
    /// sensor, which keeps the velocity relative to the wind observable without GPS).
    pub drag_ctrl: bool,
    /// EKF2_MCOEF: drag deceleration per unit airspeed, 1/s — body and rotor drag together,
    /// (linear drag + rotor-drag coefficient·Σω_hover) / mass; quad-x: (0.10 + 5e-5·4084)
    /// / 0.68 ≈ 0.45 (PX4's parameter is the rotor-momentum part alone; this build's body
    /// drag is linear too, so one coefficient carries both). An airframe's parameter store
    /// sets it from that airframe's model (`ParamStore::for_airframe`).
    pub mcoef: f64,
    /// EKF2_DRAG_NOISE: drag specific-force noise, m/s² (what the linear model misses:
    /// turbulence, thrust changes).
    pub drag_noise: f64,
    /// EKF2_WIND_NSD: wind process noise, m/s²/√Hz — the floor: in flight with GPS the
    /// filter learns how gusty the air is and uses that when it is more (PX4's default 0.05
    /// budgets for turbulence it does not measure; calm air is calmer).
    pub wind_nsd: f64,
    /// Initial wind uncertainty, 1 σ per axis, m/s (PX4 starts it at its wind limit).
    pub wind_init: f64,
}

impl Default for EkfParams {
    /// PX4's defaults where they suit this build's sensor set, tighter where PX4 budgets for
    /// vibration this simulation does not have.
    fn default() -> Self {
        Self {
            gps_delay_ms: 100.0,
            mag_decl_deg: 3.0,
            gyr_noise: 0.015,
            acc_noise: 0.35,
            gyr_b_noise: 1e-3,
            acc_b_noise: 3e-3,
            baro_b_nsd: 0.0083,
            gps_p_noise: 0.5,
            gps_v_noise: 0.3,
            hgt_ref: HeightRef::Baro,
            gps_hgt_scale: 3.0,
            baro_noise: 0.3,
            head_noise: 0.3,
            grav_noise: 1.0,
            mag_noise: 0.05,
            gps_p_gate: 5.0,
            gps_v_gate: 5.0,
            baro_gate: 5.0,
            hdg_gate: 2.6,
            grav_gate: 3.0,
            mag_gate: 3.0,
            req_eph: 5.0,
            req_epv: 8.0,
            req_nsats: 6,
            noaid_tout_s: 5.0,
            reset_tout_s: 7.0,
            align_s: 0.3,
            angerr_init: 0.1,
            yawerr_init: 0.2,
            gbias_init: 0.02,
            abias_init: 0.05,
            vel_init: 0.5,
            settled_att_sigma: 0.05,
            tilt_valid_sigma: 0.1,
            yaw_valid_sigma: 0.3,
            vel_valid_sigma: 1.0,
            fault_angle_deg: 20.0,
            fault_time_s: 0.1,
            fault_att_sigma: 1.0,
            fault_gate_scale: 3.0,
            fault_tout_s: 5.0,
            hpos_valid_sigma: 5.0,
            alt_valid_sigma: 3.0,
            has_mag: true,
            drag_ctrl: true,
            mcoef: 0.45,
            drag_noise: 0.5,
            wind_nsd: 0.01,
            wind_init: 5.0,
        }
    }
}

/// Which sensor the height estimate follows (PX4's EKF2_HGT_REF).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeightRef {
    /// Barometric height; GPS height is not fused. Baro drift (0.5 m/h here) shows as
    /// altitude error, GPS's slowly varying vertical error (2 m σ, τ 100 s) does not: a hold
    /// stays where it was set.
    Baro,
    /// GPS height, with the baro offset learnt against it (PX4's default on real vehicles,
    /// where GPS height is trusted over long flights).
    Gps,
}
