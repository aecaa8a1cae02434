//! PX4's flight-mode encoding on MAVLink, so QGC, MAVSDK and pymavlink decode our modes
//! unchanged: HEARTBEAT `custom_mode` (main mode in bits 16–23, sub mode in bits 24–31,
//! `px4_custom_mode.h`), the `base_mode` flags PX4 sets beside it, DO_SET_MODE and SET_MODE
//! decoding, and the standard-modes protocol (AVAILABLE_MODES, CURRENT_MODE,
//! MAV_CMD_DO_SET_STANDARD_MODE) as PX4 v1.15 maps it.

use autopilot::commander::Mode;
use mavlink_io::Message;
use mavlink_io::mavlink::dialects::common::{
    AVAILABLE_MODES_DATA, CURRENT_MODE_DATA, MavModeFlag, MavModeProperty, MavStandardMode,
};

/// PX4 main mode MANUAL.
pub const MAIN_MANUAL: u8 = 1;
/// PX4 main mode ALTCTL.
pub const MAIN_ALTCTL: u8 = 2;
/// PX4 main mode POSCTL.
pub const MAIN_POSCTL: u8 = 3;
/// PX4 main mode AUTO (the sub mode says which).
pub const MAIN_AUTO: u8 = 4;
/// PX4 main mode ACRO.
pub const MAIN_ACRO: u8 = 5;
/// PX4 main mode OFFBOARD.
pub const MAIN_OFFBOARD: u8 = 6;
/// PX4 main mode STABILIZED.
pub const MAIN_STABILIZED: u8 = 7;

/// PX4 AUTO sub mode READY (never entered: PX4 refuses it as a target).
pub const SUB_AUTO_READY: u8 = 1;
/// PX4 AUTO sub mode TAKEOFF.
pub const SUB_AUTO_TAKEOFF: u8 = 2;
/// PX4 AUTO sub mode LOITER (hold).
pub const SUB_AUTO_LOITER: u8 = 3;
/// PX4 AUTO sub mode MISSION.
pub const SUB_AUTO_MISSION: u8 = 4;
/// PX4 AUTO sub mode RTL.
pub const SUB_AUTO_RTL: u8 = 5;
/// PX4 AUTO sub mode LAND.
pub const SUB_AUTO_LAND: u8 = 6;
/// PX4 POSCTL sub mode POSCTL (the plain one; 1 is ORBIT, 2 SLOW).
pub const SUB_POSCTL_POSCTL: u8 = 0;

/// Why a mode request names no mode this vehicle flies (the edge answers DENIED and says so).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ModeError {
    /// A parameter is NaN, fractional or out of 0..=255.
    #[error("mode parameter {0} is not a whole number in 0..=255")]
    BadParam(f32),
    /// The base mode has no custom mode and no flag PX4 maps to a mode.
    #[error("base mode {0:#04x} names no mode")]
    NoMode(u8),
    /// A PX4 mode this vehicle does not fly (MANUAL, STABILIZED, ACRO, ORBIT, …).
    #[error("PX4 mode {main}.{sub} is not supported")]
    Unsupported { main: u8, sub: u8 },
    /// A standard mode this vehicle does not fly.
    #[error("standard mode {0} is not supported")]
    UnsupportedStandard(u32),
}

/// PX4's (main, sub) mode numbers for a mode.
pub fn px4_mode(mode: Mode) -> (u8, u8) {
    match mode {
        Mode::AltCtl => (MAIN_ALTCTL, 0),
        Mode::PosCtl => (MAIN_POSCTL, SUB_POSCTL_POSCTL),
        Mode::Takeoff => (MAIN_AUTO, SUB_AUTO_TAKEOFF),
        Mode::Loiter => (MAIN_AUTO, SUB_AUTO_LOITER),
        Mode::Mission => (MAIN_AUTO, SUB_AUTO_MISSION),
        Mode::Rtl => (MAIN_AUTO, SUB_AUTO_RTL),
        Mode::Land => (MAIN_AUTO, SUB_AUTO_LAND),
        Mode::Offboard => (MAIN_OFFBOARD, 0),
    }
}

/// HEARTBEAT `custom_mode` for a mode: main mode in bits 16–23, sub mode in bits 24–31.
pub fn custom_mode(mode: Mode) -> u32 {
    let (main, sub) = px4_mode(mode);
    (u32::from(main) << 16) | (u32::from(sub) << 24)
}

/// The mode a PX4 (main, sub) pair names, as PX4's commander reads DO_SET_MODE: AUTO with
/// sub mode 0 is AUTO.MISSION, AUTO.READY is refused; ALTCTL and OFFBOARD ignore the sub
/// mode. `None` for modes this vehicle does not fly.
pub fn mode_from_custom(main: u8, sub: u8) -> Option<Mode> {
    match (main, sub) {
        (MAIN_ALTCTL, _) => Some(Mode::AltCtl),
        (MAIN_POSCTL, SUB_POSCTL_POSCTL) => Some(Mode::PosCtl),
        (MAIN_AUTO, 0 | SUB_AUTO_MISSION) => Some(Mode::Mission),
        (MAIN_AUTO, SUB_AUTO_TAKEOFF) => Some(Mode::Takeoff),
        (MAIN_AUTO, SUB_AUTO_LOITER) => Some(Mode::Loiter),
        (MAIN_AUTO, SUB_AUTO_RTL) => Some(Mode::Rtl),
        (MAIN_AUTO, SUB_AUTO_LAND) => Some(Mode::Land),
        (MAIN_OFFBOARD, _) => Some(Mode::Offboard),
        _ => None,
    }
}

/// The mode a HEARTBEAT-style `custom_mode` word names (see [`mode_from_custom`]).
pub fn mode_from_custom_word(custom_mode: u32) -> Option<Mode> {
    mode_from_custom((custom_mode >> 16) as u8, (custom_mode >> 24) as u8)
}

/// HEARTBEAT `base_mode` as PX4 sets it: CUSTOM_MODE_ENABLED always, SAFETY_ARMED while
/// armed, and the legacy flags PX4 gives each mode (its `get_mavlink_navigation_mode`).
pub fn base_mode(mode: Mode, armed: bool) -> MavModeFlag {
    let mut flags = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        flags |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    flags |= match mode {
        Mode::AltCtl => {
            MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
        }
        Mode::PosCtl => {
            MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED
        }
        Mode::Takeoff | Mode::Loiter | Mode::Mission | Mode::Rtl | Mode::Land | Mode::Offboard => {
            MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED
        }
    };
    flags
}

/// A float command parameter that must hold a whole number in 0..=255.
fn param_u8(p: f32) -> Result<u8, ModeError> {
    let r = p.round();
    if p.is_finite() && (0.0..=255.0).contains(&r) && (p - r).abs() < 1e-3 {
        Ok(r as u8)
    } else {
        Err(ModeError::BadParam(p))
    }
}

/// The mode a SET_MODE message asks for. Only CUSTOM_MODE_ENABLED is looked at in
/// `base_mode` (pymavlink and MAVSDK also set SAFETY_ARMED and others; arming is a command
/// of its own). Without a custom mode, PX4's fallback applies: AUTO_ENABLED is AUTO.MISSION,
/// MANUAL_INPUT with GUIDED is POSCTL.
pub fn mode_from_set_mode(base_mode: u8, custom_mode: u32) -> Result<Mode, ModeError> {
    let flags = MavModeFlag::from_bits_retain(base_mode);
    if flags.contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) {
        let (main, sub) = ((custom_mode >> 16) as u8, (custom_mode >> 24) as u8);
        return mode_from_custom(main, sub).ok_or(ModeError::Unsupported { main, sub });
    }
    if flags.contains(MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED) {
        Ok(Mode::Mission)
    } else if flags.contains(
        MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED,
    ) {
        Ok(Mode::PosCtl)
    } else {
        Err(ModeError::NoMode(base_mode))
    }
}

/// The mode a MAV_CMD_DO_SET_MODE asks for: param1 base mode, param2 PX4 main mode, param3
/// PX4 sub mode (as [`mode_from_set_mode`]).
pub fn mode_from_do_set_mode(param1: f32, param2: f32, param3: f32) -> Result<Mode, ModeError> {
    let base = param_u8(param1)?;
    let flags = MavModeFlag::from_bits_retain(base);
    if flags.contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) {
        let (main, sub) = (param_u8(param2)?, param_u8(param3)?);
        mode_from_custom(main, sub).ok_or(ModeError::Unsupported { main, sub })
    } else {
        mode_from_set_mode(base, 0)
    }
}

/// The MAVLink standard mode a mode is, as PX4 maps a multicopter's: hold and offboard
/// are not standard modes.
pub fn standard_mode(mode: Mode) -> MavStandardMode {
    match mode {
        Mode::PosCtl => MavStandardMode::MAV_STANDARD_MODE_POSITION_HOLD,
        Mode::AltCtl => MavStandardMode::MAV_STANDARD_MODE_ALTITUDE_HOLD,
        Mode::Rtl => MavStandardMode::MAV_STANDARD_MODE_SAFE_RECOVERY,
        Mode::Mission => MavStandardMode::MAV_STANDARD_MODE_MISSION,
        Mode::Land => MavStandardMode::MAV_STANDARD_MODE_LAND,
        Mode::Takeoff => MavStandardMode::MAV_STANDARD_MODE_TAKEOFF,
        Mode::Loiter | Mode::Offboard => MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD,
    }
}

/// The mode a standard mode number names (MAV_CMD_DO_SET_STANDARD_MODE param1).
pub fn mode_from_standard(id: u32) -> Option<Mode> {
    if id == MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD as u32 {
        return None;
    }
    Mode::ALL
        .into_iter()
        .find(|&m| standard_mode(m) as u32 == id)
}

/// The mode MAV_CMD_DO_SET_STANDARD_MODE asks for (param1: the standard mode).
pub fn mode_from_do_set_standard_mode(param1: f32) -> Result<Mode, ModeError> {
    let id = u32::from(param_u8(param1)?);
    mode_from_standard(id).ok_or(ModeError::UnsupportedStandard(id))
}

/// Modes AVAILABLE_MODES lists (`number_modes`).
pub const MODE_COUNT: u8 = Mode::ALL.len() as u8;

/// AVAILABLE_MODES for the mode at 1-based `index` in [`Mode::ALL`]; `None` outside
/// 1..=[`MODE_COUNT`] (a request for index 0 means all: the caller sends each index).
/// Every mode carries its PX4 name, standard or not, so a GCS shows the names PX4 users
/// know; properties are empty (no mode here is advanced or hidden).
pub fn available_modes(index: u8) -> Option<Message> {
    let mode = *Mode::ALL.get(usize::from(index).checked_sub(1)?)?;
    Some(Message::AVAILABLE_MODES(AVAILABLE_MODES_DATA {
        custom_mode: custom_mode(mode),
        properties: MavModeProperty::empty(),
        number_modes: MODE_COUNT,
        mode_index: index,
        standard_mode: standard_mode(mode),
        mode_name: mode.name().into(),
    }))
}

/// CURRENT_MODE: the mode flown now and, when known, the one the user last asked for.
pub fn current_mode(mode: Mode, intended: Option<Mode>) -> Message {
    Message::CURRENT_MODE(CURRENT_MODE_DATA {
        custom_mode: custom_mode(mode),
        intended_custom_mode: intended.map_or(0, custom_mode),
        standard_mode: standard_mode(mode),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn custom_mode_round_trips_for_every_mode() {
        for mode in Mode::ALL {
            let c = custom_mode(mode);
            assert_eq!(c & 0xFFFF, 0, "{mode:?}: low bits reserved");
            assert_eq!(mode_from_custom_word(c), Some(mode), "{mode:?}");
            assert_eq!(
                mode_from_set_mode(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits(), c),
                Ok(mode)
            );
        }
        // PX4's numbers, as pymavlink's mode_mapping_px4 has them.
        assert_eq!(custom_mode(Mode::PosCtl), 3 << 16);
        assert_eq!(custom_mode(Mode::Loiter), (4 << 16) | (3 << 24));
        assert_eq!(custom_mode(Mode::Rtl), (4 << 16) | (5 << 24));
        assert_eq!(custom_mode(Mode::Offboard), 6 << 16);
    }

    #[test]
    fn unsupported_px4_modes_are_refused() {
        assert_eq!(mode_from_custom(MAIN_MANUAL, 0), None);
        assert_eq!(mode_from_custom(MAIN_STABILIZED, 0), None);
        assert_eq!(mode_from_custom(MAIN_ACRO, 0), None);
        assert_eq!(mode_from_custom(MAIN_POSCTL, 1), None); // ORBIT
        assert_eq!(mode_from_custom(MAIN_AUTO, SUB_AUTO_READY), None);
        assert_eq!(mode_from_custom(MAIN_AUTO, 0), Some(Mode::Mission));
        assert_eq!(mode_from_custom(0, 0), None);
    }

    #[test]
    fn do_set_mode_tolerates_extra_base_mode_bits() {
        // MAVSDK: CUSTOM_MODE_ENABLED | SAFETY_ARMED (when armed); pymavlink adds whatever
        // the last heartbeat had (here 0xDD = armed, manual, stabilize, guided, auto).
        for base in [1.0, 129.0, 157.0, 221.0] {
            assert_eq!(
                mode_from_do_set_mode(base, 4.0, 3.0),
                Ok(Mode::Loiter),
                "{base}"
            );
        }
        assert_eq!(mode_from_do_set_mode(1.0, 2.0, 0.0), Ok(Mode::AltCtl));
        assert_eq!(
            mode_from_do_set_mode(1.0, 1.0, 0.0),
            Err(ModeError::Unsupported { main: 1, sub: 0 })
        );
        assert!(matches!(
            mode_from_do_set_mode(f32::NAN, 4.0, 3.0),
            Err(ModeError::BadParam(_))
        ));
        assert!(matches!(
            mode_from_do_set_mode(1.0, 300.0, 3.0),
            Err(ModeError::BadParam(_))
        ));
        assert!(matches!(
            mode_from_do_set_mode(1.0, 4.5, 3.0),
            Err(ModeError::BadParam(_))
        ));
        // Without a custom mode: PX4's base-mode fallback.
        assert_eq!(mode_from_do_set_mode(92.0, 0.0, 0.0), Ok(Mode::Mission)); // MAV_MODE_AUTO_DISARMED
        assert_eq!(mode_from_set_mode(0, 0), Err(ModeError::NoMode(0)));
    }

    #[test]
    fn base_mode_flags_follow_px4() {
        for mode in Mode::ALL {
            let disarmed = base_mode(mode, false);
            let armed = base_mode(mode, true);
            assert!(disarmed.contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED));
            assert!(!disarmed.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
            assert_eq!(armed, disarmed | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
            assert_eq!(
                disarmed.contains(MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED),
                mode.is_auto() || mode == Mode::Offboard,
                "{mode:?}"
            );
        }
        assert_eq!(
            base_mode(Mode::PosCtl, true).bits(),
            0x80 | 0x40 | 0x10 | 0x08 | 0x01
        );
    }

    #[test]
    fn standard_modes_round_trip() {
        let mut standard = 0;
        for mode in Mode::ALL {
            let s = standard_mode(mode);
            if s == MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD {
                continue;
            }
            standard += 1;
            assert_eq!(mode_from_standard(s as u32), Some(mode));
            assert_eq!(mode_from_do_set_standard_mode(s as u32 as f32), Ok(mode));
        }
        assert_eq!(standard, 6);
        assert_eq!(mode_from_standard(1), Some(Mode::PosCtl));
        assert_eq!(mode_from_standard(4), Some(Mode::AltCtl));
        assert_eq!(mode_from_standard(5), Some(Mode::Rtl));
        assert_eq!(mode_from_standard(0), None);
        assert_eq!(mode_from_standard(2), None); // ORBIT
        assert_eq!(
            mode_from_do_set_standard_mode(3.0),
            Err(ModeError::UnsupportedStandard(3))
        );
    }

    #[test]
    fn available_modes_lists_every_mode_once() {
        assert_eq!(available_modes(0), None);
        assert_eq!(available_modes(MODE_COUNT + 1), None);
        for i in 1..=MODE_COUNT {
            let Some(Message::AVAILABLE_MODES(m)) = available_modes(i) else {
                panic!("index {i}");
            };
            let mode = Mode::ALL[usize::from(i) - 1];
            assert_eq!(m.mode_index, i);
            assert_eq!(m.number_modes, 8);
            assert_eq!(m.custom_mode, custom_mode(mode));
            assert_eq!(m.standard_mode, standard_mode(mode));
            assert_eq!(m.properties.bits(), 0);
            assert_eq!(m.mode_name.to_str(), Ok(mode.name()));
        }
    }

    #[test]
    fn current_mode_reports_intent() {
        let Message::CURRENT_MODE(m) = current_mode(Mode::Land, Some(Mode::Mission)) else {
            panic!()
        };
        assert_eq!(m.custom_mode, custom_mode(Mode::Land));
        assert_eq!(m.intended_custom_mode, custom_mode(Mode::Mission));
        assert_eq!(m.standard_mode, MavStandardMode::MAV_STANDARD_MODE_LAND);
        let Message::CURRENT_MODE(m) = current_mode(Mode::Loiter, None) else {
            panic!()
        };
        assert_eq!(m.intended_custom_mode, 0);
    }
}
