//! The gains and limits of the cascaded controllers, under PX4's names and in PX4's units.
//!
//! Angles and angular rates are stored in degrees and deg/s, as PX4 declares them, so a PX4
//! parameter file or a GCS page carries over unchanged; the methods at the bottom are the one
//! place they become radians. Rate gains act on normalized torque (−1..1 of the airframe's
//! full-scale torque, see `effectiveness`), thrusts are fractions of the maximum total thrust.
//!
//! Defaults are tuned for the built-in quad-x (motor lag 25 ms, rate loop at 250 Hz) and are
//! PX4's own where that met the flight-quality targets; each departure says why. An airframe
//! file's `[params]` sets its own over them, as PX4's airframe files do (hexa-x: its rate P
//! and D, for its slower motors).

use nalgebra::Vector3;

/// Every gain and limit of the rate, attitude and position/velocity loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlParams {
    /// `MC_ROLLRATE_P`: roll-rate P gain, normalized torque per rad/s.
    pub mc_rollrate_p: f64,
    /// `MC_ROLLRATE_I`: roll-rate I gain, normalized torque per rad.
    pub mc_rollrate_i: f64,
    /// `MC_ROLLRATE_D`: roll-rate D gain, normalized torque per rad/s².
    pub mc_rollrate_d: f64,
    /// `MC_ROLLRATE_FF`: roll-rate feed-forward, normalized torque per rad/s.
    pub mc_rollrate_ff: f64,
    /// `MC_ROLLRATE_K`: roll-rate overall gain, multiplies P, I and D (not FF), unitless.
    pub mc_rollrate_k: f64,
    /// `MC_RR_INT_LIM`: roll-rate integrator limit, normalized torque.
    pub mc_rr_int_lim: f64,
    /// `MC_PITCHRATE_P`: pitch-rate P gain, normalized torque per rad/s.
    pub mc_pitchrate_p: f64,
    /// `MC_PITCHRATE_I`: pitch-rate I gain, normalized torque per rad.
    pub mc_pitchrate_i: f64,
    /// `MC_PITCHRATE_D`: pitch-rate D gain, normalized torque per rad/s².
    pub mc_pitchrate_d: f64,
    /// `MC_PITCHRATE_FF`: pitch-rate feed-forward, normalized torque per rad/s.
    pub mc_pitchrate_ff: f64,
    /// `MC_PITCHRATE_K`: pitch-rate overall gain, multiplies P, I and D, unitless.
    pub mc_pitchrate_k: f64,
    /// `MC_PR_INT_LIM`: pitch-rate integrator limit, normalized torque.
    pub mc_pr_int_lim: f64,
    /// `MC_YAWRATE_P`: yaw-rate P gain, normalized torque per rad/s.
    pub mc_yawrate_p: f64,
    /// `MC_YAWRATE_I`: yaw-rate I gain, normalized torque per rad.
    pub mc_yawrate_i: f64,
    /// `MC_YAWRATE_D`: yaw-rate D gain, normalized torque per rad/s².
    pub mc_yawrate_d: f64,
    /// `MC_YAWRATE_FF`: yaw-rate feed-forward, normalized torque per rad/s.
    pub mc_yawrate_ff: f64,
    /// `MC_YAWRATE_K`: yaw-rate overall gain, multiplies P, I and D, unitless.
    pub mc_yawrate_k: f64,
    /// `MC_YR_INT_LIM`: yaw-rate integrator limit, normalized torque.
    pub mc_yr_int_lim: f64,
    /// `MC_DTERM_CUTOFF`: low-pass cutoff of the rate derivative, Hz (0 = unfiltered).
    pub mc_dterm_cutoff: f64,
    /// `MC_ROLL_P`: roll attitude P gain, (rad/s) per rad.
    pub mc_roll_p: f64,
    /// `MC_PITCH_P`: pitch attitude P gain, (rad/s) per rad.
    pub mc_pitch_p: f64,
    /// `MC_YAW_P`: yaw attitude P gain, (rad/s) per rad.
    pub mc_yaw_p: f64,
    /// `MC_YAW_WEIGHT`: weight of yaw against tilt in the attitude error, 0..1 (PX4's
    /// replacement for the old MC_YAW_P / MC_ROLL_P ratio).
    pub mc_yaw_weight: f64,
    /// `MC_ROLLRATE_MAX`: roll-rate setpoint limit, deg/s.
    pub mc_rollrate_max: f64,
    /// `MC_PITCHRATE_MAX`: pitch-rate setpoint limit, deg/s.
    pub mc_pitchrate_max: f64,
    /// `MC_YAWRATE_MAX`: yaw-rate setpoint limit, deg/s.
    pub mc_yawrate_max: f64,
    /// `MPC_XY_P`: horizontal position P gain, (m/s) per m.
    pub mpc_xy_p: f64,
    /// `MPC_Z_P`: vertical position P gain, (m/s) per m.
    pub mpc_z_p: f64,
    /// `MPC_XY_VEL_P_ACC`: horizontal velocity P gain, (m/s²) per (m/s).
    pub mpc_xy_vel_p_acc: f64,
    /// `MPC_XY_VEL_I_ACC`: horizontal velocity I gain, (m/s²) per m.
    pub mpc_xy_vel_i_acc: f64,
    /// `MPC_XY_VEL_D_ACC`: horizontal velocity D gain, (m/s²) per (m/s²).
    pub mpc_xy_vel_d_acc: f64,
    /// `MPC_XY_VEL_FF`: horizontal velocity feed-forward, (m/s²) per (m/s) of velocity
    /// setpoint: the acceleration that holds that speed against drag. Not PX4's (PX4 leaves
    /// drag to the integrator); the velocity loop's MC_ROLLRATE_FF, ArduPilot's PSC_VELXY_FF.
    pub mpc_xy_vel_ff: f64,
    /// `MPC_Z_VEL_P_ACC`: vertical velocity P gain, (m/s²) per (m/s).
    pub mpc_z_vel_p_acc: f64,
    /// `MPC_Z_VEL_I_ACC`: vertical velocity I gain, (m/s²) per m.
    pub mpc_z_vel_i_acc: f64,
    /// `MPC_Z_VEL_D_ACC`: vertical velocity D gain, (m/s²) per (m/s²).
    pub mpc_z_vel_d_acc: f64,
    /// `MPC_VELD_LP`: low-pass cutoff of the velocity derivative for the D terms, Hz.
    pub mpc_veld_lp: f64,
    /// `MPC_XY_VEL_MAX`: horizontal velocity setpoint limit, m/s.
    pub mpc_xy_vel_max: f64,
    /// `MPC_Z_VEL_MAX_UP`: climb-rate setpoint limit, m/s.
    pub mpc_z_vel_max_up: f64,
    /// `MPC_Z_VEL_MAX_DN`: descent-rate setpoint limit, m/s.
    pub mpc_z_vel_max_dn: f64,
    /// `MPC_ACC_HOR_MAX`: horizontal acceleration setpoint limit, m/s² (PX4 applies it in
    /// its setpoint smoothing; here the velocity loop's output, as setpoints may be steps).
    pub mpc_acc_hor_max: f64,
    /// `MPC_TILTMAX_AIR`: maximum tilt of the thrust vector in flight, deg.
    pub mpc_tiltmax_air: f64,
    /// `MPC_THR_HOVER`: collective thrust that holds hover, fraction of maximum thrust.
    pub mpc_thr_hover: f64,
    /// `MPC_THR_MIN`: minimum collective thrust in flight, fraction of maximum thrust.
    pub mpc_thr_min: f64,
    /// `MPC_THR_MAX`: maximum collective thrust, fraction of maximum thrust.
    pub mpc_thr_max: f64,
    /// `MPC_THR_XY_MARG`: thrust kept for horizontal control when vertical saturates, fraction.
    pub mpc_thr_xy_marg: f64,
}

impl Default for ControlParams {
    fn default() -> Self {
        Self {
            // Rate loop. quad-x has 380 rad/s² of roll authority per unit normalized torque;
            // PX4's P = 0.15 rose in 48 ms here, at the 50 ms limit; 0.2 with PX4's D rises in
            // 28 ms with 2 % overshoot, and under 5 % at ±2σ of inertia and kT.
            mc_rollrate_p: 0.2,
            mc_rollrate_i: 0.2,
            mc_rollrate_d: 0.003,
            mc_rollrate_ff: 0.0,
            mc_rollrate_k: 1.0,
            mc_rr_int_lim: 0.3,
            mc_pitchrate_p: 0.2,
            mc_pitchrate_i: 0.2,
            mc_pitchrate_d: 0.003,
            mc_pitchrate_ff: 0.0,
            mc_pitchrate_k: 1.0,
            mc_pr_int_lim: 0.3,
            // Yaw: the rotors' spin-up torque answers the P term almost at once but only
            // lends momentum (it returns when the rotors settle); the drag torque that really
            // builds yaw rate must be held, which the integrator does. With PX4's I = 0.1 a
            // 60 °/s step took 0.6 s to come within 5 %; 1.5 takes 0.12 s. A larger P is no
            // cure: 0.5 is already unstable through the spin-up path.
            mc_yawrate_p: 0.2,
            mc_yawrate_i: 1.5,
            mc_yawrate_d: 0.0,
            mc_yawrate_ff: 0.0,
            mc_yawrate_k: 1.0,
            mc_yr_int_lim: 0.3,
            mc_dterm_cutoff: 30.0,
            // Attitude loop: PX4's 6.5 settles a 20° step to 2 % in 0.52 s, close to the 0.6 s
            // target; 8 takes 0.39 s and stays ~7× below the rate loop's bandwidth.
            mc_roll_p: 8.0,
            mc_pitch_p: 8.0,
            mc_yaw_p: 2.8,
            mc_yaw_weight: 0.4,
            mc_rollrate_max: 220.0,
            mc_pitchrate_max: 220.0,
            mc_yawrate_max: 200.0,
            // Position/velocity loops: PX4's. A raw 10 m step overshoots 7 % without the
            // acceleration limit below and 3 % with it.
            mpc_xy_p: 0.95,
            mpc_z_p: 1.0,
            mpc_xy_vel_p_acc: 1.8,
            mpc_xy_vel_i_acc: 0.4,
            mpc_xy_vel_d_acc: 0.2,
            // Drag: quad-x loses 0.10 N/(m/s) / 0.68 kg to body drag plus about 0.30
            // (m/s²)/(m/s) to rotor drag (hexa-x 0.13 + 0.30); in level flight at 1 to 8 m/s
            // it takes 0.455. Left to the integrator alone (PX4's I = 0.4 against P = 1.8),
            // the drag of a 5 m/s leg took seconds to learn and as long to unlearn after a
            // turn or a stop: a 2 m/s setpoint made 1.80 m/s after 3 s, and a stop overshot
            // by half a metre and crept back for 10 s. An airframe's parameter store sets it
            // from that airframe's model, as EKF2_MCOEF (`ParamStore::for_airframe`).
            mpc_xy_vel_ff: 0.45,
            mpc_z_vel_p_acc: 4.0,
            mpc_z_vel_i_acc: 2.0,
            mpc_z_vel_d_acc: 0.0,
            mpc_veld_lp: 5.0,
            mpc_xy_vel_max: 12.0,
            mpc_z_vel_max_up: 3.0,
            mpc_z_vel_max_dn: 1.5,
            mpc_acc_hor_max: 5.0,
            mpc_tiltmax_air: 45.0,
            // quad-x hovers at 0.215 of its maximum thrust (hexa-x at 0.221); PX4's default
            // 0.5 would start every flight with the integrator fighting a 2× thrust error.
            mpc_thr_hover: 0.22,
            mpc_thr_min: 0.12,
            mpc_thr_max: 1.0,
            mpc_thr_xy_marg: 0.3,
        }
    }
}

impl ControlParams {
    /// Rate-setpoint limits (roll, pitch, yaw), rad/s.
    pub fn rate_max_radps(&self) -> Vector3<f64> {
        Vector3::new(
            self.mc_rollrate_max,
            self.mc_pitchrate_max,
            self.mc_yawrate_max,
        )
        .map(f64::to_radians)
    }

    /// Tilt limit of the thrust vector, rad.
    pub fn tilt_max_rad(&self) -> f64 {
        self.mpc_tiltmax_air.to_radians()
    }
}
