//! The navigator's parameters, under PX4's names and in PX4's units.

/// Every navigator (auto-mode trajectory and mission) parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavigatorParams {
    /// `MIS_TAKEOFF_ALT`: takeoff altitude above the start point, m.
    pub mis_takeoff_alt: f64,
    /// `MIS_YAWMODE`: 0 heading as the mission item says, 1 toward the next waypoint.
    pub mis_yawmode: i32,
    /// `NAV_ACC_RAD`: default horizontal acceptance radius of a waypoint, m.
    pub nav_acc_rad: f64,
    /// `NAV_MC_ALT_RAD`: vertical acceptance radius, m.
    pub nav_mc_alt_rad: f64,
    /// `MPC_XY_CRUISE`: horizontal cruise speed in auto modes, m/s.
    pub mpc_xy_cruise: f64,
    /// `MPC_XY_VEL_MAX`: horizontal speed limit, m/s.
    pub mpc_xy_vel_max: f64,
    /// `MPC_Z_V_AUTO_UP`: climb speed in auto modes, m/s.
    pub mpc_z_v_auto_up: f64,
    /// `MPC_Z_V_AUTO_DN`: descent speed in auto modes, m/s.
    pub mpc_z_v_auto_dn: f64,
    /// `MPC_TKO_SPEED`: takeoff climb speed, m/s.
    pub mpc_tko_speed: f64,
    /// `MPC_LAND_SPEED`: final landing descent speed, m/s.
    pub mpc_land_speed: f64,
    /// `MPC_LAND_ALT1`: below this height above home the descent slows toward
    /// MPC_LAND_SPEED, m.
    pub mpc_land_alt1: f64,
    /// `MPC_LAND_ALT2`: below this height the descent is MPC_LAND_SPEED, m.
    pub mpc_land_alt2: f64,
    /// `MPC_ACC_HOR`: horizontal acceleration limit in auto modes, m/s².
    pub mpc_acc_hor: f64,
    /// `MPC_ACC_UP_MAX`: upward acceleration limit, m/s².
    pub mpc_acc_up_max: f64,
    /// `MPC_ACC_DOWN_MAX`: downward acceleration limit, m/s².
    pub mpc_acc_down_max: f64,
    /// `MPC_JERK_AUTO`: jerk limit in auto modes, m/s³.
    pub mpc_jerk_auto: f64,
    /// `MPC_YAWRAUTO_MAX`: heading rate limit in auto modes, deg/s.
    pub mpc_yawrauto_max: f64,
    /// `MPC_YAWRAUTO_ACC`: heading acceleration limit in auto modes, deg/s².
    pub mpc_yawrauto_acc: f64,
    /// `RTL_RETURN_ALT`: return at least this high above home, m.
    pub rtl_return_alt: f64,
    /// `RTL_DESCEND_ALT`: descend to this height above home before landing, m.
    pub rtl_descend_alt: f64,
    /// `RTL_LAND_DELAY`: hover this long at RTL_DESCEND_ALT before landing, s (< 0: stay).
    pub rtl_land_delay: f64,
    /// `RTL_TYPE`: where a return goes: 0 the closest of home and the rally points, 1 the
    /// closest rally point (home when there is none). PX4's 1 also counts a mission's
    /// landing; its 2 and up fly mission paths: not built here, so out of range.
    pub rtl_type: i32,
    /// `GF_MAX_VER_DIST` (declared with the commander's): a return climbs no higher above
    /// home, less [`RTL_BELOW_FENCE_M`], so it does not breach the fence it returns inside
    /// (0: no limit).
    pub gf_max_ver_dist: f64,
}

/// How far below GF_MAX_VER_DIST a return's climb stops, m.
pub const RTL_BELOW_FENCE_M: f64 = 1.0;

impl Default for NavigatorParams {
    fn default() -> Self {
        // PX4's defaults except NAV_ACC_RAD (PX4: 10 m, which a multicopter only uses as an
        // upper bound; 2 m makes a mission fly through its waypoints).
        Self {
            mis_takeoff_alt: 2.5,
            mis_yawmode: 1,
            nav_acc_rad: 2.0,
            nav_mc_alt_rad: 0.8,
            mpc_xy_cruise: 5.0,
            mpc_xy_vel_max: 12.0,
            mpc_z_v_auto_up: 3.0,
            mpc_z_v_auto_dn: 1.5,
            mpc_tko_speed: 1.5,
            mpc_land_speed: 0.7,
            mpc_land_alt1: 10.0,
            mpc_land_alt2: 5.0,
            mpc_acc_hor: 3.0,
            mpc_acc_up_max: 4.0,
            mpc_acc_down_max: 3.0,
            mpc_jerk_auto: 4.0,
            mpc_yawrauto_max: 45.0,
            mpc_yawrauto_acc: 60.0,
            rtl_return_alt: 60.0,
            rtl_descend_alt: 30.0,
            rtl_land_delay: 0.0,
            rtl_type: 0,
            gf_max_ver_dist: 0.0,
        }
    }
}

impl NavigatorParams {
    /// These parameters with every unusable value (NaN, or ≤ 0 where a positive one is
    /// needed) replaced by its default, so no limit can make a trajectory undefined.
    pub(crate) fn sanitized(self) -> Self {
        let d = Self::default();
        let pos = |v: f64, dv: f64| if v.is_finite() && v > 0.0 { v } else { dv };
        let non_neg = |v: f64, dv: f64| if v.is_finite() && v >= 0.0 { v } else { dv };
        let finite = |v: f64, dv: f64| if v.is_finite() { v } else { dv };
        Self {
            mis_takeoff_alt: pos(self.mis_takeoff_alt, d.mis_takeoff_alt),
            mis_yawmode: self.mis_yawmode,
            nav_acc_rad: pos(self.nav_acc_rad, d.nav_acc_rad),
            nav_mc_alt_rad: pos(self.nav_mc_alt_rad, d.nav_mc_alt_rad),
            mpc_xy_cruise: pos(self.mpc_xy_cruise, d.mpc_xy_cruise),
            mpc_xy_vel_max: pos(self.mpc_xy_vel_max, d.mpc_xy_vel_max),
            mpc_z_v_auto_up: pos(self.mpc_z_v_auto_up, d.mpc_z_v_auto_up),
            mpc_z_v_auto_dn: pos(self.mpc_z_v_auto_dn, d.mpc_z_v_auto_dn),
            mpc_tko_speed: pos(self.mpc_tko_speed, d.mpc_tko_speed),
            mpc_land_speed: pos(self.mpc_land_speed, d.mpc_land_speed),
            mpc_land_alt1: non_neg(self.mpc_land_alt1, d.mpc_land_alt1),
            mpc_land_alt2: non_neg(self.mpc_land_alt2, d.mpc_land_alt2),
            mpc_acc_hor: pos(self.mpc_acc_hor, d.mpc_acc_hor),
            mpc_acc_up_max: pos(self.mpc_acc_up_max, d.mpc_acc_up_max),
            mpc_acc_down_max: pos(self.mpc_acc_down_max, d.mpc_acc_down_max),
            mpc_jerk_auto: pos(self.mpc_jerk_auto, d.mpc_jerk_auto),
            mpc_yawrauto_max: pos(self.mpc_yawrauto_max, d.mpc_yawrauto_max),
            mpc_yawrauto_acc: pos(self.mpc_yawrauto_acc, d.mpc_yawrauto_acc),
            rtl_return_alt: finite(self.rtl_return_alt, d.rtl_return_alt),
            rtl_descend_alt: finite(self.rtl_descend_alt, d.rtl_descend_alt),
            rtl_land_delay: finite(self.rtl_land_delay, d.rtl_land_delay),
            rtl_type: self.rtl_type,
            gf_max_ver_dist: non_neg(self.gf_max_ver_dist, d.gf_max_ver_dist),
        }
    }
}
