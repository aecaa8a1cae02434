//! MAVLink's numbers for the commands and frames that missions carry, as common.xml defines
//! them (MAV_CMD, MAV_FRAME), and their names. The mission protocol, `.plan` and WPL files
//! all number items this way; this crate does not depend on a MAVLink implementation, so the
//! few numbers it needs are here, each checked against the `mavlink` crate's enums by the
//! protocol's tests.

/// MAV_CMD numbers.
pub mod cmd {
    pub const NAV_WAYPOINT: u16 = 16;
    pub const NAV_LOITER_UNLIM: u16 = 17;
    pub const NAV_LOITER_TURNS: u16 = 18;
    pub const NAV_LOITER_TIME: u16 = 19;
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    pub const NAV_LAND: u16 = 21;
    pub const NAV_TAKEOFF: u16 = 22;
    pub const NAV_LOITER_TO_ALT: u16 = 31;
    pub const NAV_ROI: u16 = 80;
    pub const NAV_SPLINE_WAYPOINT: u16 = 82;
    pub const NAV_VTOL_TAKEOFF: u16 = 84;
    pub const NAV_VTOL_LAND: u16 = 85;
    pub const NAV_DELAY: u16 = 93;
    pub const CONDITION_DELAY: u16 = 112;
    pub const CONDITION_YAW: u16 = 115;
    pub const DO_SET_MODE: u16 = 176;
    pub const DO_JUMP: u16 = 177;
    pub const DO_CHANGE_SPEED: u16 = 178;
    pub const DO_SET_HOME: u16 = 179;
    pub const DO_SET_SERVO: u16 = 183;
    pub const DO_LAND_START: u16 = 189;
    pub const DO_SET_ROI_LOCATION: u16 = 195;
    pub const DO_SET_ROI_NONE: u16 = 197;
    pub const DO_DIGICAM_CONTROL: u16 = 203;
    pub const DO_MOUNT_CONFIGURE: u16 = 204;
    pub const DO_MOUNT_CONTROL: u16 = 205;
    pub const DO_SET_CAM_TRIGG_DIST: u16 = 206;
    pub const DO_SET_CAM_TRIGG_INTERVAL: u16 = 214;
    pub const SET_CAMERA_MODE: u16 = 530;
    pub const DO_GIMBAL_MANAGER_PITCHYAW: u16 = 1000;
    pub const DO_GIMBAL_MANAGER_CONFIGURE: u16 = 1001;
    pub const IMAGE_START_CAPTURE: u16 = 2000;
    pub const IMAGE_STOP_CAPTURE: u16 = 2001;
    pub const VIDEO_START_CAPTURE: u16 = 2500;
    pub const VIDEO_STOP_CAPTURE: u16 = 2501;
    pub const DO_VTOL_TRANSITION: u16 = 3000;
}

/// MAV_FRAME numbers.
pub mod frame {
    /// Altitude above mean sea level.
    pub const GLOBAL: u8 = 0;
    pub const LOCAL_NED: u8 = 1;
    /// No position: the item's parameters only.
    pub const MISSION: u8 = 2;
    /// Altitude above home.
    pub const GLOBAL_RELATIVE_ALT: u8 = 3;
    pub const GLOBAL_INT: u8 = 5;
    pub const GLOBAL_RELATIVE_ALT_INT: u8 = 6;
    pub const GLOBAL_TERRAIN_ALT: u8 = 10;
    pub const GLOBAL_TERRAIN_ALT_INT: u8 = 11;
}

/// Every command named here, by number: the ones SPEC §4 flies, the payload commands a
/// mission may carry, and the common ones a file or a ground station may hold.
pub const COMMANDS: [(u16, &str); 36] = [
    (cmd::NAV_WAYPOINT, "NAV_WAYPOINT"),
    (cmd::NAV_LOITER_UNLIM, "NAV_LOITER_UNLIM"),
    (cmd::NAV_LOITER_TURNS, "NAV_LOITER_TURNS"),
    (cmd::NAV_LOITER_TIME, "NAV_LOITER_TIME"),
    (cmd::NAV_RETURN_TO_LAUNCH, "NAV_RETURN_TO_LAUNCH"),
    (cmd::NAV_LAND, "NAV_LAND"),
    (cmd::NAV_TAKEOFF, "NAV_TAKEOFF"),
    (cmd::NAV_LOITER_TO_ALT, "NAV_LOITER_TO_ALT"),
    (cmd::NAV_ROI, "NAV_ROI"),
    (cmd::NAV_SPLINE_WAYPOINT, "NAV_SPLINE_WAYPOINT"),
    (cmd::NAV_VTOL_TAKEOFF, "NAV_VTOL_TAKEOFF"),
    (cmd::NAV_VTOL_LAND, "NAV_VTOL_LAND"),
    (cmd::NAV_DELAY, "NAV_DELAY"),
    (cmd::CONDITION_DELAY, "CONDITION_DELAY"),
    (cmd::CONDITION_YAW, "CONDITION_YAW"),
    (cmd::DO_SET_MODE, "DO_SET_MODE"),
    (cmd::DO_JUMP, "DO_JUMP"),
    (cmd::DO_CHANGE_SPEED, "DO_CHANGE_SPEED"),
    (cmd::DO_SET_HOME, "DO_SET_HOME"),
    (cmd::DO_SET_SERVO, "DO_SET_SERVO"),
    (cmd::DO_LAND_START, "DO_LAND_START"),
    (cmd::DO_SET_ROI_LOCATION, "DO_SET_ROI_LOCATION"),
    (cmd::DO_SET_ROI_NONE, "DO_SET_ROI_NONE"),
    (cmd::DO_DIGICAM_CONTROL, "DO_DIGICAM_CONTROL"),
    (cmd::DO_MOUNT_CONFIGURE, "DO_MOUNT_CONFIGURE"),
    (cmd::DO_MOUNT_CONTROL, "DO_MOUNT_CONTROL"),
    (cmd::DO_SET_CAM_TRIGG_DIST, "DO_SET_CAM_TRIGG_DIST"),
    (cmd::DO_SET_CAM_TRIGG_INTERVAL, "DO_SET_CAM_TRIGG_INTERVAL"),
    (cmd::SET_CAMERA_MODE, "SET_CAMERA_MODE"),
    (
        cmd::DO_GIMBAL_MANAGER_PITCHYAW,
        "DO_GIMBAL_MANAGER_PITCHYAW",
    ),
    (
        cmd::DO_GIMBAL_MANAGER_CONFIGURE,
        "DO_GIMBAL_MANAGER_CONFIGURE",
    ),
    (cmd::IMAGE_START_CAPTURE, "IMAGE_START_CAPTURE"),
    (cmd::IMAGE_STOP_CAPTURE, "IMAGE_STOP_CAPTURE"),
    (cmd::VIDEO_START_CAPTURE, "VIDEO_START_CAPTURE"),
    (cmd::VIDEO_STOP_CAPTURE, "VIDEO_STOP_CAPTURE"),
    (cmd::DO_VTOL_TRANSITION, "DO_VTOL_TRANSITION"),
];

/// Every frame named here, by number.
pub const FRAMES: [(u8, &str); 8] = [
    (frame::GLOBAL, "GLOBAL"),
    (frame::LOCAL_NED, "LOCAL_NED"),
    (frame::MISSION, "MISSION"),
    (frame::GLOBAL_RELATIVE_ALT, "GLOBAL_RELATIVE_ALT"),
    (frame::GLOBAL_INT, "GLOBAL_INT"),
    (frame::GLOBAL_RELATIVE_ALT_INT, "GLOBAL_RELATIVE_ALT_INT"),
    (frame::GLOBAL_TERRAIN_ALT, "GLOBAL_TERRAIN_ALT"),
    (frame::GLOBAL_TERRAIN_ALT_INT, "GLOBAL_TERRAIN_ALT_INT"),
];

/// A command's name without MAVLink's `MAV_CMD_` prefix (`NAV_WAYPOINT`), or `command N` for
/// one not in [`COMMANDS`].
pub fn command_name(command: u16) -> String {
    match COMMANDS.iter().find(|(n, _)| *n == command) {
        Some((_, name)) => (*name).to_string(),
        None => format!("command {command}"),
    }
}

/// A frame's number and name without the `MAV_FRAME_` prefix (`10 (GLOBAL_TERRAIN_ALT)`), or
/// the number alone for one not in [`FRAMES`].
pub fn frame_name(frame: u8) -> String {
    match FRAMES.iter().find(|(n, _)| *n == frame) {
        Some((_, name)) => format!("{frame} ({name})"),
        None => frame.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_unknown_numbers_fall_back_to_the_number() {
        for (i, (n, name)) in COMMANDS.iter().enumerate() {
            assert!(
                COMMANDS[..i]
                    .iter()
                    .all(|(m, other)| m != n && other != name),
                "{name}"
            );
        }
        assert_eq!(command_name(cmd::NAV_WAYPOINT), "NAV_WAYPOINT");
        assert_eq!(command_name(31_000), "command 31000");
        assert_eq!(
            frame_name(frame::GLOBAL_TERRAIN_ALT),
            "10 (GLOBAL_TERRAIN_ALT)"
        );
        assert_eq!(frame_name(42), "42");
    }
}
