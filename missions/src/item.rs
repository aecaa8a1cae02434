//! Mission items: one definition for the protocol, the navigator and the file formats.

/// An altitude and what it is measured from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Altitude {
    /// Metres above the home position (MAV_FRAME_GLOBAL_RELATIVE_ALT_INT).
    AboveHome(f64),
    /// Metres above mean sea level (MAV_FRAME_GLOBAL_INT).
    Amsl(f64),
}

impl Altitude {
    /// Metres AMSL, given home's altitude AMSL.
    pub fn amsl_m(&self, home_alt_amsl_m: f64) -> f64 {
        match *self {
            Altitude::AboveHome(h) => home_alt_amsl_m + h,
            Altitude::Amsl(a) => a,
        }
    }
}

/// A point on the Earth: latitude and longitude in degrees, and an altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalPosition {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt: Altitude,
}

/// A waypoint to fly through or stop at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    pub position: GlobalPosition,
    /// Time to hold at the waypoint once reached, s (0: fly through).
    pub hold_s: f64,
    /// Reached within this horizontal distance, m; `None`: NAV_ACC_RAD.
    pub acceptance_radius_m: Option<f64>,
    /// Heading at the waypoint, degrees from north; `None`: toward the next waypoint.
    pub yaw_deg: Option<f64>,
}

/// One mission item (SPEC §4's set).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MissionItem {
    /// NAV_WAYPOINT.
    Waypoint(Waypoint),
    /// NAV_TAKEOFF: climb to `position.alt` (latitude/longitude `None`: straight up).
    Takeoff {
        alt: Altitude,
        /// Horizontal target, degrees; `None` climbs where the vehicle is.
        lat_lon_deg: Option<(f64, f64)>,
        yaw_deg: Option<f64>,
    },
    /// NAV_LOITER_TIME: fly to the position, hold there for `time_s`.
    LoiterTime {
        position: GlobalPosition,
        time_s: f64,
        yaw_deg: Option<f64>,
    },
    /// NAV_LAND: land at the position (`None`: where the vehicle is).
    Land {
        lat_lon_deg: Option<(f64, f64)>,
        yaw_deg: Option<f64>,
    },
    /// NAV_RETURN_TO_LAUNCH.
    ReturnToLaunch,
    /// DO_CHANGE_SPEED: horizontal cruise speed from here on, m/s (`None`: back to default).
    ChangeSpeed { speed_mps: Option<f64> },
    /// DO_JUMP: continue at item `target` (0-based), `repeat` more times (−1: forever).
    Jump { target: u16, repeat: i32 },
    /// NAV_DELAY: hold where the previous item left the vehicle for `time_s`, then go on.
    Delay { time_s: f64 },
    /// A camera or gimbal command for a payload this vehicle does not carry: kept as sent
    /// (seven parameters, NaN where unset) so that a download returns it, passed at once,
    /// doing nothing else — as PX4 passes them in a mission without a payload.
    Payload {
        command: PayloadCommand,
        params: [f64; 7],
    },
}

/// The payload commands a mission may carry, named as MAVLink names them. Any other command
/// is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PayloadCommand {
    /// DO_MOUNT_CONFIGURE (204).
    MountConfigure,
    /// DO_MOUNT_CONTROL (205): gimbal angles as QGroundControl's camera section and MAVSDK
    /// before 2.0 write them.
    MountControl,
    /// DO_SET_CAM_TRIGG_DIST (206): MAVSDK's start and stop photo distance.
    SetCamTriggDist,
    /// DO_GIMBAL_MANAGER_PITCHYAW (1000): MAVSDK's gimbal pitch and yaw.
    GimbalManagerPitchYaw,
    /// DO_GIMBAL_MANAGER_CONFIGURE (1001): MAVSDK takes gimbal control before its first
    /// pitch/yaw and releases it after the last item.
    GimbalManagerConfigure,
    /// IMAGE_START_CAPTURE (2000): MAVSDK's take photo and start photo interval.
    ImageStartCapture,
    /// IMAGE_STOP_CAPTURE (2001): MAVSDK's stop photo interval.
    ImageStopCapture,
    /// VIDEO_START_CAPTURE (2500).
    VideoStartCapture,
    /// VIDEO_STOP_CAPTURE (2501).
    VideoStopCapture,
}

impl PayloadCommand {
    /// Every payload command.
    pub const ALL: [PayloadCommand; 9] = [
        PayloadCommand::MountConfigure,
        PayloadCommand::MountControl,
        PayloadCommand::SetCamTriggDist,
        PayloadCommand::GimbalManagerPitchYaw,
        PayloadCommand::GimbalManagerConfigure,
        PayloadCommand::ImageStartCapture,
        PayloadCommand::ImageStopCapture,
        PayloadCommand::VideoStartCapture,
        PayloadCommand::VideoStopCapture,
    ];
}

impl MissionItem {
    /// Whether the vehicle flies somewhere for this item (NAV_*), as opposed to DO_* items
    /// that take effect at once.
    pub fn is_nav(&self) -> bool {
        !matches!(
            self,
            MissionItem::ChangeSpeed { .. }
                | MissionItem::Jump { .. }
                | MissionItem::Payload { .. }
        )
    }
}

/// A mission: items in order; item 0 is the first real item (no home item, as PX4).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mission {
    pub items: Vec<MissionItem>,
}
