//! The flight modes (PX4's names) and what each requires; the commander's mode switcher
//! checks these before it accepts a mode.

/// A flight mode. Disarmed and armed-on-ground are arming states, not modes: a disarmed
/// vehicle still has the mode it will arm into (as in PX4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// ALTCTL: sticks command climb rate and attitude; altitude held at centre stick.
    AltCtl,
    /// POSCTL: sticks command velocity; position held at centre stick.
    PosCtl,
    /// AUTO.TAKEOFF: climb to the takeoff altitude, then AUTO.LOITER.
    Takeoff,
    /// AUTO.LOITER: hold position (also the end of a takeoff or mission).
    Loiter,
    /// AUTO.MISSION: fly the uploaded mission.
    Mission,
    /// AUTO.RTL: climb, return home, land.
    Rtl,
    /// AUTO.LAND: land where the vehicle is.
    Land,
    /// OFFBOARD: fly the setpoints a companion or script streams.
    Offboard,
}

impl Mode {
    /// Every mode, in the order AVAILABLE_MODES lists them.
    pub const ALL: [Mode; 8] = [
        Mode::PosCtl,
        Mode::AltCtl,
        Mode::Takeoff,
        Mode::Loiter,
        Mode::Mission,
        Mode::Rtl,
        Mode::Land,
        Mode::Offboard,
    ];

    /// PX4's name, as QGC and MAVSDK show it.
    pub fn name(self) -> &'static str {
        match self {
            Mode::AltCtl => "ALTCTL",
            Mode::PosCtl => "POSCTL",
            Mode::Takeoff => "AUTO.TAKEOFF",
            Mode::Loiter => "AUTO.LOITER",
            Mode::Mission => "AUTO.MISSION",
            Mode::Rtl => "AUTO.RTL",
            Mode::Land => "AUTO.LAND",
            Mode::Offboard => "OFFBOARD",
        }
    }

    /// Needs a valid horizontal position (and velocity).
    pub fn requires_position(self) -> bool {
        !matches!(self, Mode::AltCtl | Mode::Land)
    }

    /// Needs a valid altitude.
    pub fn requires_altitude(self) -> bool {
        true
    }

    /// Needs a home position.
    pub fn requires_home(self) -> bool {
        matches!(self, Mode::Rtl)
    }

    /// The vehicle may be armed in this mode (PX4 arms in manual-type modes, hold,
    /// mission and offboard; takeoff arms through its own command).
    pub fn allows_arming(self) -> bool {
        !matches!(self, Mode::Rtl | Mode::Land)
    }

    /// Flown by the navigator (the AUTO modes).
    pub fn is_auto(self) -> bool {
        matches!(
            self,
            Mode::Takeoff | Mode::Loiter | Mode::Mission | Mode::Rtl | Mode::Land
        )
    }

    /// Steered by MANUAL_CONTROL.
    pub fn is_manual(self) -> bool {
        matches!(self, Mode::AltCtl | Mode::PosCtl)
    }
}
