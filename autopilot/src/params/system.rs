//! System parameters (`SystemParams`) that ground stations read.

use super::def::{ParamDef, param};

#[rustfmt::skip]
pub(super) static DEFS: &[ParamDef] = &[
    param!(Int32, "SYS_AUTOSTART",    "",      0.0, 9_999_999.0, system.sys_autostart, "Airframe id (4001: generic quadcopter)"),
    param!(Int32, "MAV_SYS_ID",       "",      1.0, 250.0,  system.mav_sys_id, "MAVLink system id (informational; --instance sets it)"),
];
