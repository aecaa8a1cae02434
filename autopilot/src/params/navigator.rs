//! The navigator's parameters (`NavigatorParams`): all PX4's. MPC_XY_VEL_MAX is declared
//! once, with the controllers' (`control.rs`), and writes both fields.

use super::def::{ParamDef, param};

#[rustfmt::skip]
pub(super) static DEFS: &[ParamDef] = &[
    param!(Float, "MIS_TAKEOFF_ALT",  "m",     0.0, 500.0,  navigator.mis_takeoff_alt, "Default take-off altitude above the start point"),
    param!(Int32, "MIS_YAWMODE",      "",      0.0, 1.0,    navigator.mis_yawmode, "Mission heading: 0 as the item says, 1 towards the waypoint"),
    param!(Float, "NAV_ACC_RAD",      "m",     0.05, 200.0, navigator.nav_acc_rad, "Acceptance radius"),
    param!(Float, "NAV_MC_ALT_RAD",   "m",     0.05, 200.0, navigator.nav_mc_alt_rad, "Altitude acceptance radius"),
    param!(Float, "MPC_XY_CRUISE",    "m/s",   3.0, 20.0,   navigator.mpc_xy_cruise, "Default horizontal velocity in autonomous modes"),
    param!(Float, "MPC_Z_V_AUTO_UP",  "m/s",   0.5, 8.0,    navigator.mpc_z_v_auto_up, "Ascent velocity in autonomous modes"),
    param!(Float, "MPC_Z_V_AUTO_DN",  "m/s",   0.5, 4.0,    navigator.mpc_z_v_auto_dn, "Descent velocity in autonomous modes"),
    param!(Float, "MPC_TKO_SPEED",    "m/s",   1.0, 5.0,    navigator.mpc_tko_speed, "Takeoff climb rate"),
    param!(Float, "MPC_LAND_SPEED",   "m/s",   0.6, 4.0,    navigator.mpc_land_speed, "Landing descend rate"),
    param!(Float, "MPC_LAND_ALT1",    "m",     0.0, 122.0,  navigator.mpc_land_alt1, "Altitude for 1. step of slow landing (descend)"),
    param!(Float, "MPC_LAND_ALT2",    "m",     0.0, 122.0,  navigator.mpc_land_alt2, "Altitude for 2. step of slow landing (landing)"),
    param!(Float, "MPC_ACC_HOR",      "m/s^2", 2.0, 15.0,   navigator.mpc_acc_hor, "Acceleration in autonomous modes"),
    param!(Float, "MPC_ACC_UP_MAX",   "m/s^2", 2.0, 15.0,   navigator.mpc_acc_up_max, "Maximum upwards acceleration in climb rate controlled modes"),
    param!(Float, "MPC_ACC_DOWN_MAX", "m/s^2", 2.0, 15.0,   navigator.mpc_acc_down_max, "Maximum downwards acceleration in climb rate controlled modes"),
    param!(Float, "MPC_JERK_AUTO",    "m/s^3", 1.0, 80.0,   navigator.mpc_jerk_auto, "Jerk limit in autonomous modes"),
    param!(Float, "MPC_YAWRAUTO_MAX", "deg/s", 5.0, 360.0,  navigator.mpc_yawrauto_max, "Maximum yaw rate in autonomous modes"),
    param!(Float, "MPC_YAWRAUTO_ACC", "deg/s^2", 5.0, 360.0, navigator.mpc_yawrauto_acc, "Maximum yaw acceleration in autonomous modes"),
    param!(Float, "RTL_RETURN_ALT",   "m",     0.0, 1000.0, navigator.rtl_return_alt, "Return mode return altitude above home"),
    param!(Float, "RTL_DESCEND_ALT",  "m",     0.0, 1000.0, navigator.rtl_descend_alt, "Return mode loiter altitude above home"),
    param!(Float, "RTL_LAND_DELAY",   "s",    -1.0, 3600.0, navigator.rtl_land_delay, "Return mode delay before landing (-1: stay)"),
    // PX4's 2 and up (mission paths, battery-aware choices) are not built: out of range.
    param!(Int32, "RTL_TYPE",         "",      0.0, 1.0,    navigator.rtl_type, "Return type: 0 closest of home and rally points, 1 closest rally point (home if none)"),
];
