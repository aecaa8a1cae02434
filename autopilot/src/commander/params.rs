//! The commander's parameters, under PX4's names and in PX4's units (seconds, fractions,
//! enums as PX4 numbers them).

/// What to do when a link or a battery gives out (PX4's NAV_DLL_ACT numbering; the
/// low-battery action maps onto it too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum FailsafeAction {
    /// Nothing (warn only).
    None,
    /// Hold position (AUTO.LOITER).
    Hold,
    /// Return (AUTO.RTL).
    Return,
    /// Land where the vehicle is (AUTO.LAND).
    Land,
    /// Stop the motors where the vehicle is (PX4's flight termination).
    Terminate,
}

/// Every commander parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommanderParams {
    /// `COM_DISARM_LAND`: disarm this long after landing, s (≤ 0: never).
    pub com_disarm_land: f64,
    /// `COM_DISARM_PRFLT`: disarm this long after arming without taking off, s (wall clock;
    /// ≤ 0: never).
    pub com_disarm_prflt: f64,
    /// `COM_DL_LOSS_T`: data link counted lost after this long without a GCS heartbeat, s
    /// (wall clock).
    pub com_dl_loss_t: f64,
    /// `NAV_DLL_ACT`: action on data-link loss: 0 disabled, 1 hold, 2 return, 3 land.
    pub nav_dll_act: i32,
    /// `COM_OF_LOSS_T`: offboard setpoints counted lost after this long, s (wall clock).
    pub com_of_loss_t: f64,
    /// `COM_OBL_RC_ACT`: action on offboard loss: 0 position, 1 altitude, 2 stabilized (all
    /// three hold: PX4's fallback when no pilot flies the manual mode), 3 return, 4 land,
    /// 5 hold.
    pub com_obl_rc_act: i32,
    /// `COM_POS_FS_DELAY`: position counted lost after this long invalid, s.
    pub com_pos_fs_delay: f64,
    /// `BAT_LOW_THR`: low-battery warning at this remaining fraction.
    pub bat_low_thr: f64,
    /// `BAT_CRIT_THR`: critical battery at this remaining fraction.
    pub bat_crit_thr: f64,
    /// `BAT_EMERGEN_THR`: emergency battery at this remaining fraction.
    pub bat_emergen_thr: f64,
    /// `COM_LOW_BAT_ACT`: 0 warning, 2 land at critical, 3 return at critical and land at
    /// emergency (PX4's retired 1 is refused by the parameter table).
    pub com_low_bat_act: i32,
    /// `SYS_FAILURE_EN`: 1 lets INJECT_FAILURE through.
    pub sys_failure_en: i32,
    /// `COM_ARM_WO_GPS`: 1 allows arming without a GPS fix (position modes still need one).
    pub com_arm_wo_gps: i32,
    /// `COM_ACT_FAIL_ACT`: what a vehicle that can fly on without a lost motor does then: 0
    /// warn, 1 hold, 2 land, 3 return, 4 terminate (PX4's default is 0; here 3: a hexa with
    /// five rotors comes home). A quad always lands, unless this says terminate.
    pub com_act_fail_act: i32,
    /// `COM_FAIL_ACT_T`: how long a vehicle that flies on without a lost motor holds before
    /// COM_ACT_FAIL_ACT's land or return, s (PX4's delayed hold; PX4 applies it to every
    /// failsafe, here it serves the motor loss only, the others act at once as before).
    pub com_fail_act_t: f64,
    /// `COM_HOME_MAX_D`: DO_SET_HOME to a place farther than this from the vehicle is
    /// refused, m (not PX4's; ArduPilot refuses far homes too): a bad command must not move
    /// home to the other side of the planet.
    pub com_home_max_d: f64,
    /// `GF_ACTION`: what a geofence breach does, PX4's numbering: 0 none (not even
    /// checked), 1 warn, 2 hold, 3 return, 4 terminate, 5 land.
    pub gf_action: i32,
    /// `GF_MAX_HOR_DIST`: the vehicle may be at most this far from home horizontally, m
    /// (0: no limit).
    pub gf_max_hor_dist: f64,
    /// `GF_MAX_VER_DIST`: the vehicle may be at most this high above home, m (0: no limit).
    pub gf_max_ver_dist: f64,
}

impl Default for CommanderParams {
    fn default() -> Self {
        Self {
            com_disarm_land: 2.0,
            com_disarm_prflt: 10.0,
            com_dl_loss_t: 10.0,
            nav_dll_act: 0,
            com_of_loss_t: 1.0,
            com_obl_rc_act: 5,
            com_pos_fs_delay: 1.0,
            bat_low_thr: 0.15,
            bat_crit_thr: 0.07,
            bat_emergen_thr: 0.05,
            com_low_bat_act: 3,
            sys_failure_en: 0,
            com_arm_wo_gps: 0,
            com_act_fail_act: 3,
            com_fail_act_t: 5.0,
            com_home_max_d: 50_000.0,
            // PX4's defaults: hold on a breach; no cylinder around home.
            gf_action: 2,
            gf_max_hor_dist: 0.0,
            gf_max_ver_dist: 0.0,
        }
    }
}

impl FailsafeAction {
    /// COM_ACT_FAIL_ACT's numbering (unknown numbers: none).
    pub fn from_com_act_fail_act(v: i32) -> FailsafeAction {
        match v {
            1 => FailsafeAction::Hold,
            2 => FailsafeAction::Land,
            3 => FailsafeAction::Return,
            4 => FailsafeAction::Terminate,
            _ => FailsafeAction::None,
        }
    }

    /// GF_ACTION's numbering: `None` for 0 (the fence is not watched), `Some(None)` for 1
    /// (warn only), else the action.
    pub fn from_gf_action(v: i32) -> Option<FailsafeAction> {
        match v {
            0 => None,
            2 => Some(FailsafeAction::Hold),
            3 => Some(FailsafeAction::Return),
            4 => Some(FailsafeAction::Terminate),
            5 => Some(FailsafeAction::Land),
            _ => Some(FailsafeAction::None),
        }
    }

    /// NAV_DLL_ACT's numbering (unknown numbers: none).
    pub fn from_nav_dll_act(v: i32) -> FailsafeAction {
        match v {
            1 => FailsafeAction::Hold,
            2 => FailsafeAction::Return,
            3 => FailsafeAction::Land,
            _ => FailsafeAction::None,
        }
    }
}
