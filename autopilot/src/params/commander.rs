//! The commander's parameters (`CommanderParams`): all PX4's (GF_* are the navigator's
//! geofence parameters in PX4; here the commander watches the fence). COM_DL_LOSS_T and
//! COM_POS_FS_DELAY are integers in PX4, so they are here, though the fields hold seconds as
//! f64. Enum ranges stop at the last value this build implements; a value inside one that PX4
//! has retired is refused by name (`only`).

use super::def::{ParamDef, param};

#[rustfmt::skip]
pub(super) static DEFS: &[ParamDef] = &[
    param!(Float, "COM_DISARM_LAND",  "s",    -1.0, 600.0, commander.com_disarm_land, "Auto-disarm this long after landing (<= 0: never)"),
    param!(Float, "COM_DISARM_PRFLT", "s",    -1.0, 600.0, commander.com_disarm_prflt, "Auto-disarm if not taking off this long after arming (<= 0: never)"),
    // PX4's minimum is 5 s; 1 s lets a test exercise the failsafe quickly.
    param!(Int32, "COM_DL_LOSS_T",    "s",     1.0, 300.0, commander.com_dl_loss_t, "GCS connection loss time threshold"),
    param!(Int32, "NAV_DLL_ACT",      "",      0.0, 3.0,   commander.nav_dll_act, "GCS connection loss action: 0 none, 1 hold, 2 return, 3 land"),
    param!(Float, "COM_OF_LOSS_T",    "s",     0.0, 60.0,  commander.com_of_loss_t, "Offboard connection loss timeout"),
    param!(Int32, "COM_OBL_RC_ACT",   "",      0.0, 5.0,   commander.com_obl_rc_act, "Offboard loss action: 0 position, 1 altitude, 2 stabilized (0-2 hold), 3 return, 4 land, 5 hold"),
    param!(Int32, "COM_POS_FS_DELAY", "s",     1.0, 100.0, commander.com_pos_fs_delay, "Loss of position failsafe activation delay"),
    param!(Float, "BAT_LOW_THR",      "norm",  0.12, 0.5,  commander.bat_low_thr, "Low battery threshold"),
    param!(Float, "BAT_CRIT_THR",     "norm",  0.05, 0.5,  commander.bat_crit_thr, "Critical battery threshold"),
    param!(Float, "BAT_EMERGEN_THR",  "norm",  0.03, 0.5,  commander.bat_emergen_thr, "Emergency battery threshold"),
    // PX4 retired its 1 (return mode); its numbering keeps the gap, so 1 is refused.
    param!(Int32, "COM_LOW_BAT_ACT",  "",      0.0, 3.0,   only [0.0, 2.0, 3.0], commander.com_low_bat_act, "Battery failsafe: 0 warn, 2 land, 3 return then land at emergency"),
    param!(Int32, "SYS_FAILURE_EN",   "",      0.0, 1.0,   commander.sys_failure_en, "Enable failure injection (MAV_CMD_INJECT_FAILURE)"),
    param!(Int32, "COM_ARM_WO_GPS",   "",      0.0, 1.0,   commander.com_arm_wo_gps, "Allow arming without GPS: 0 deny, 1 allow"),
    param!(Int32, "COM_ACT_FAIL_ACT", "",      0.0, 4.0,   commander.com_act_fail_act, "Motor failure action: 0 warn, 1 hold, 2 land, 3 return, 4 terminate"),
    param!(Float, "COM_FAIL_ACT_T",   "s",     0.0, 25.0,  commander.com_fail_act_t, "Hold this long after a motor loss before its land or return"),
    param!(Float, "COM_HOME_MAX_D",   "m",     1.0, 1.0e7, commander.com_home_max_d, "A home set by command farther than this from the vehicle is refused"),
    param!(Int32, "GF_ACTION",        "",      0.0, 5.0,   commander.gf_action, "Geofence violation action: 0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land"),
    param!(Float, "GF_MAX_HOR_DIST",  "m",     0.0, 10000.0, commander.gf_max_hor_dist, "Max horizontal distance from home (0: disabled)"),
    // The return climbs no higher than this either (navigator.gf_max_ver_dist).
    param!(Float, "GF_MAX_VER_DIST",  "m",     0.0, 10000.0,
        get |p| p.commander.gf_max_ver_dist,
        set |p, v| {
            p.commander.gf_max_ver_dist = v;
            p.navigator.gf_max_ver_dist = v;
        },
        "Max vertical distance above home (0: disabled)"),
];
