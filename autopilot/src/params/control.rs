//! The controllers' parameters (`ControlParams`): PX4's, in PX4's units (angles in degrees,
//! rate gains on normalized torque, thrusts as fractions of the maximum), plus one PX4 lacks
//! (MPC_XY_VEL_FF, the drag feed-forward). Ranges are PX4's; where PX4 gives no bound, one
//! that keeps the loop meaningful.

use super::def::{ParamDef, param};

#[rustfmt::skip]
pub(super) static DEFS: &[ParamDef] = &[
    param!(Float, "MC_ROLLRATE_P",    "",      0.01, 0.5,  flight.control.mc_rollrate_p, "Roll rate P gain"),
    param!(Float, "MC_ROLLRATE_I",    "",      0.0, 10.0,  flight.control.mc_rollrate_i, "Roll rate I gain"),
    param!(Float, "MC_ROLLRATE_D",    "",      0.0, 0.01,  flight.control.mc_rollrate_d, "Roll rate D gain"),
    param!(Float, "MC_ROLLRATE_FF",   "",      0.0, 1.0,   flight.control.mc_rollrate_ff, "Roll rate feedforward"),
    param!(Float, "MC_ROLLRATE_K",    "",      0.01, 5.0,  flight.control.mc_rollrate_k, "Roll rate controller gain (scales P, I and D)"),
    param!(Float, "MC_RR_INT_LIM",    "norm",  0.0, 1.0,   flight.control.mc_rr_int_lim, "Roll rate integrator limit"),
    param!(Float, "MC_PITCHRATE_P",   "",      0.01, 0.6,  flight.control.mc_pitchrate_p, "Pitch rate P gain"),
    param!(Float, "MC_PITCHRATE_I",   "",      0.0, 10.0,  flight.control.mc_pitchrate_i, "Pitch rate I gain"),
    param!(Float, "MC_PITCHRATE_D",   "",      0.0, 0.05,  flight.control.mc_pitchrate_d, "Pitch rate D gain"),
    param!(Float, "MC_PITCHRATE_FF",  "",      0.0, 1.0,   flight.control.mc_pitchrate_ff, "Pitch rate feedforward"),
    param!(Float, "MC_PITCHRATE_K",   "",      0.01, 5.0,  flight.control.mc_pitchrate_k, "Pitch rate controller gain (scales P, I and D)"),
    param!(Float, "MC_PR_INT_LIM",    "norm",  0.0, 1.0,   flight.control.mc_pr_int_lim, "Pitch rate integrator limit"),
    param!(Float, "MC_YAWRATE_P",     "",      0.0, 0.6,   flight.control.mc_yawrate_p, "Yaw rate P gain"),
    param!(Float, "MC_YAWRATE_I",     "",      0.0, 10.0,  flight.control.mc_yawrate_i, "Yaw rate I gain"),
    param!(Float, "MC_YAWRATE_D",     "",      0.0, 0.05,  flight.control.mc_yawrate_d, "Yaw rate D gain"),
    param!(Float, "MC_YAWRATE_FF",    "",      0.0, 1.0,   flight.control.mc_yawrate_ff, "Yaw rate feedforward"),
    param!(Float, "MC_YAWRATE_K",     "",      0.01, 5.0,  flight.control.mc_yawrate_k, "Yaw rate controller gain (scales P, I and D)"),
    param!(Float, "MC_YR_INT_LIM",    "norm",  0.0, 1.0,   flight.control.mc_yr_int_lim, "Yaw rate integrator limit"),
    param!(Float, "MC_DTERM_CUTOFF",  "Hz",    0.0, 1000.0, flight.control.mc_dterm_cutoff, "Low-pass cutoff of the rate derivative (0: unfiltered)"),
    param!(Float, "MC_ROLL_P",        "",      0.0, 12.0,  flight.control.mc_roll_p, "Roll P gain"),
    param!(Float, "MC_PITCH_P",       "",      0.0, 12.0,  flight.control.mc_pitch_p, "Pitch P gain"),
    param!(Float, "MC_YAW_P",         "",      0.0, 5.0,   flight.control.mc_yaw_p, "Yaw P gain"),
    param!(Float, "MC_YAW_WEIGHT",    "",      0.0, 1.0,   flight.control.mc_yaw_weight, "Yaw weight against roll and pitch in attitude control"),
    param!(Float, "MC_ROLLRATE_MAX",  "deg/s", 0.0, 1800.0, flight.control.mc_rollrate_max, "Max roll rate"),
    param!(Float, "MC_PITCHRATE_MAX", "deg/s", 0.0, 1800.0, flight.control.mc_pitchrate_max, "Max pitch rate"),
    param!(Float, "MC_YAWRATE_MAX",   "deg/s", 0.0, 1800.0, flight.control.mc_yawrate_max, "Max yaw rate"),
    param!(Float, "MPC_XY_P",         "",      0.0, 2.0,   flight.control.mpc_xy_p, "Proportional gain for horizontal position error"),
    param!(Float, "MPC_Z_P",          "",      0.1, 1.5,   flight.control.mpc_z_p, "Proportional gain for vertical position error"),
    param!(Float, "MPC_XY_VEL_P_ACC", "",      1.2, 5.0,   flight.control.mpc_xy_vel_p_acc, "Proportional gain for horizontal velocity error"),
    param!(Float, "MPC_XY_VEL_I_ACC", "",      0.0, 60.0,  flight.control.mpc_xy_vel_i_acc, "Integral gain for horizontal velocity error"),
    param!(Float, "MPC_XY_VEL_D_ACC", "",      0.1, 2.0,   flight.control.mpc_xy_vel_d_acc, "Differential gain for horizontal velocity error"),
    param!(Float, "MPC_XY_VEL_FF",    "",      0.0, 2.0,   flight.control.mpc_xy_vel_ff, "Horizontal velocity feed-forward (drag compensation)"),
    param!(Float, "MPC_Z_VEL_P_ACC",  "",      2.0, 15.0,  flight.control.mpc_z_vel_p_acc, "Proportional gain for vertical velocity error"),
    param!(Float, "MPC_Z_VEL_I_ACC",  "",      0.2, 3.0,   flight.control.mpc_z_vel_i_acc, "Integral gain for vertical velocity error"),
    param!(Float, "MPC_Z_VEL_D_ACC",  "",      0.0, 2.0,   flight.control.mpc_z_vel_d_acc, "Differential gain for vertical velocity error"),
    param!(Float, "MPC_VELD_LP",      "Hz",    0.0, 10.0,  flight.control.mpc_veld_lp, "Low-pass cutoff of the velocity derivative"),
    // One parameter for both the velocity loop's limit and the navigator's: PX4 has one.
    param!(Float, "MPC_XY_VEL_MAX",   "m/s",   0.0, 20.0,
        get |p| p.flight.control.mpc_xy_vel_max,
        set |p, v| {
            p.flight.control.mpc_xy_vel_max = v;
            p.navigator.mpc_xy_vel_max = v;
        },
        "Maximum horizontal velocity"),
    param!(Float, "MPC_Z_VEL_MAX_UP", "m/s",   0.5, 8.0,   flight.control.mpc_z_vel_max_up, "Maximum ascent velocity"),
    param!(Float, "MPC_Z_VEL_MAX_DN", "m/s",   0.5, 4.0,   flight.control.mpc_z_vel_max_dn, "Maximum descent velocity"),
    param!(Float, "MPC_ACC_HOR_MAX",  "m/s^2", 2.0, 15.0,  flight.control.mpc_acc_hor_max, "Maximum horizontal acceleration"),
    param!(Float, "MPC_TILTMAX_AIR",  "deg",   20.0, 89.0, flight.control.mpc_tiltmax_air, "Maximum tilt angle in air"),
    param!(Float, "MPC_THR_HOVER",    "norm",  0.1, 0.8,   flight.control.mpc_thr_hover, "Hover thrust"),
    param!(Float, "MPC_THR_MIN",      "norm",  0.05, 0.5,  flight.control.mpc_thr_min, "Minimum collective thrust in flight"),
    param!(Float, "MPC_THR_MAX",      "norm",  0.0, 1.0,   flight.control.mpc_thr_max, "Maximum collective thrust"),
    param!(Float, "MPC_THR_XY_MARG",  "norm",  0.0, 0.5,   flight.control.mpc_thr_xy_marg, "Thrust kept for horizontal control when vertical saturates"),
];
