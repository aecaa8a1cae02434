//! A mission item as MAVLink numbers it — command, frame, four parameters, x, y, z — and its
//! one conversion to and from [`MissionItem`], with PX4's meanings. The mission protocol, the
//! `.plan` reader and the WPL reader fill a [`RawItem`] from what they carry; each writer
//! takes [`MissionItem::to_raw`]'s canonical form.

use crate::item::{Altitude, GlobalPosition, MissionItem, PayloadCommand, Waypoint};
use crate::mav::{cmd, frame, frame_name};
use crate::validate::ItemError;

/// DO_CHANGE_SPEED speed type 1: ground speed (what a multicopter's cruise speed is).
const SPEED_TYPE_GROUND: f64 = 1.0;

/// One item as carried, positions in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawItem {
    /// MAV_CMD.
    pub command: u16,
    /// MAV_FRAME.
    pub frame: u8,
    /// Parameters 1–4.
    pub params: [f64; 4],
    /// x and y read as latitude and longitude, degrees (what a positional item means).
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// x and y as carried: parameters 5 and 6 of an item without a position (MISSION_ITEM_INT
    /// carries them unscaled, in MAV_FRAME_MISSION as in any other).
    pub x: f64,
    pub y: f64,
    /// z: an altitude in the item's frame, or parameter 7.
    pub z: f64,
}

/// Why an item is refused, by MAVLink number; the caller says which item.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("unsupported command")]
    Command(u16),
    #[error("frame {} is not supported for this command", frame_name(*.frame))]
    Frame { command: u16, frame: u8 },
    /// NAV_DELAY's other form: param1 −1, wait until the hour, minute and second in params
    /// 2–4 (PX4 reads it; no clock of the day here to read it against).
    #[error("a delay until a time of day is not supported")]
    DelayUntilTimeOfDay,
    #[error(transparent)]
    Item(#[from] ItemError),
}

impl PayloadCommand {
    /// The command's MAV_CMD number (the list itself is [`PayloadCommand::ALL`]).
    pub fn command(self) -> u16 {
        match self {
            PayloadCommand::MountConfigure => cmd::DO_MOUNT_CONFIGURE,
            PayloadCommand::MountControl => cmd::DO_MOUNT_CONTROL,
            PayloadCommand::SetCamTriggDist => cmd::DO_SET_CAM_TRIGG_DIST,
            PayloadCommand::GimbalManagerPitchYaw => cmd::DO_GIMBAL_MANAGER_PITCHYAW,
            PayloadCommand::GimbalManagerConfigure => cmd::DO_GIMBAL_MANAGER_CONFIGURE,
            PayloadCommand::ImageStartCapture => cmd::IMAGE_START_CAPTURE,
            PayloadCommand::ImageStopCapture => cmd::IMAGE_STOP_CAPTURE,
            PayloadCommand::VideoStartCapture => cmd::VIDEO_START_CAPTURE,
            PayloadCommand::VideoStopCapture => cmd::VIDEO_STOP_CAPTURE,
        }
    }
}

/// A whole number in `min..=max` from float parameter `name`.
fn whole(name: &'static str, value: f64, min: f64, max: f64) -> Result<f64, ItemError> {
    if value.is_finite() && value.fract() == 0.0 && (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(ItemError::Param { name, value })
    }
}

impl RawItem {
    /// An item whose x and y are the same numbers read both ways: degrees in a global frame,
    /// parameters 5 and 6 otherwise (MISSION_ITEM, `.plan` and WPL files).
    pub fn with_xy_in_degrees(
        command: u16,
        frame: u8,
        params: [f64; 4],
        [x, y, z]: [f64; 3],
    ) -> Self {
        Self {
            command,
            frame,
            params,
            lat_deg: x,
            lon_deg: y,
            x,
            y,
            z,
        }
    }

    fn param(&self, n: usize) -> f64 {
        self.params[n - 1]
    }

    /// All seven parameters as carried.
    fn all_params(&self) -> [f64; 7] {
        let [p1, p2, p3, p4] = self.params;
        [p1, p2, p3, p4, self.x, self.y, self.z]
    }

    fn frame_refusal(&self) -> Refusal {
        Refusal::Frame {
            command: self.command,
            frame: self.frame,
        }
    }

    /// Yaw in param4, degrees; NaN: the navigator's choice.
    fn yaw_deg(&self) -> Option<f64> {
        let yaw = self.param(4);
        (!yaw.is_nan()).then_some(yaw)
    }

    /// An optional horizontal target: x and y both zero (or both NaN) mean "where the vehicle is".
    fn optional_lat_lon(&self) -> Option<(f64, f64)> {
        let (lat, lon) = (self.lat_deg, self.lon_deg);
        let unset = (lat == 0.0 && lon == 0.0) || (lat.is_nan() && lon.is_nan());
        (!unset).then_some((lat, lon))
    }

    /// The altitude the frame gives z; `None` for frames without one.
    fn altitude(&self) -> Option<Altitude> {
        match self.frame {
            frame::GLOBAL_RELATIVE_ALT_INT | frame::GLOBAL_RELATIVE_ALT => {
                Some(Altitude::AboveHome(self.z))
            }
            frame::GLOBAL_INT | frame::GLOBAL => Some(Altitude::Amsl(self.z)),
            _ => None,
        }
    }

    fn position(&self) -> Result<GlobalPosition, Refusal> {
        let alt = self.altitude().ok_or(self.frame_refusal())?;
        Ok(GlobalPosition {
            lat_deg: self.lat_deg,
            lon_deg: self.lon_deg,
            alt,
        })
    }

    /// Items without a position (RTL, DO_*) take MAV_FRAME_MISSION or any global frame.
    fn check_positionless_frame(&self) -> Result<(), Refusal> {
        if self.frame == frame::MISSION || self.altitude().is_some() {
            Ok(())
        } else {
            Err(self.frame_refusal())
        }
    }
}

impl MissionItem {
    /// The item `raw` describes, or why it is not one (its values are checked by
    /// [`crate::validate_item`]).
    pub fn from_raw(raw: &RawItem) -> Result<MissionItem, Refusal> {
        let f = raw;
        let item = match f.command {
            cmd::NAV_WAYPOINT => {
                let radius = f.param(2);
                MissionItem::Waypoint(Waypoint {
                    position: f.position()?,
                    hold_s: f.param(1),
                    acceptance_radius_m: (radius != 0.0).then_some(radius),
                    yaw_deg: f.yaw_deg(),
                })
            }
            cmd::NAV_TAKEOFF => MissionItem::Takeoff {
                alt: f.altitude().ok_or(f.frame_refusal())?,
                lat_lon_deg: f.optional_lat_lon(),
                yaw_deg: f.yaw_deg(),
            },
            cmd::NAV_LOITER_TIME => MissionItem::LoiterTime {
                position: f.position()?,
                time_s: f.param(1),
                yaw_deg: f.yaw_deg(),
            },
            cmd::NAV_LAND => {
                // The landing altitude (z) is the ground wherever the vehicle comes down.
                f.altitude().ok_or(f.frame_refusal())?;
                MissionItem::Land {
                    lat_lon_deg: f.optional_lat_lon(),
                    yaw_deg: f.yaw_deg(),
                }
            }
            cmd::NAV_RETURN_TO_LAUNCH => {
                f.check_positionless_frame()?;
                MissionItem::ReturnToLaunch
            }
            cmd::DO_CHANGE_SPEED => {
                f.check_positionless_frame()?;
                // param1 (speed type) does not matter to a multicopter: it has one cruise speed.
                // param2 −1 (or any negative) means "back to the default", as PX4 reads it.
                let speed = f.param(2);
                let speed_mps = if speed < 0.0 { None } else { Some(speed) };
                MissionItem::ChangeSpeed { speed_mps }
            }
            cmd::DO_JUMP => {
                f.check_positionless_frame()?;
                let target = whole("jump target", f.param(1), 0.0, u16::MAX as f64)?;
                let repeat = whole("repeat", f.param(2), i32::MIN as f64, i32::MAX as f64)?;
                MissionItem::Jump {
                    target: target as u16,
                    repeat: repeat as i32,
                }
            }
            cmd::NAV_DELAY => {
                f.check_positionless_frame()?;
                if f.param(1) == -1.0 {
                    return Err(Refusal::DelayUntilTimeOfDay);
                }
                MissionItem::Delay { time_s: f.param(1) }
            }
            command => {
                let payload = PayloadCommand::ALL
                    .into_iter()
                    .find(|c| c.command() == command)
                    .ok_or(Refusal::Command(command))?;
                f.check_positionless_frame()?;
                MissionItem::Payload {
                    command: payload,
                    params: f.all_params(),
                }
            }
        };
        Ok(item)
    }

    /// The item's MAV_CMD number.
    pub fn command(&self) -> u16 {
        match self {
            MissionItem::Waypoint(_) => cmd::NAV_WAYPOINT,
            MissionItem::Takeoff { .. } => cmd::NAV_TAKEOFF,
            MissionItem::LoiterTime { .. } => cmd::NAV_LOITER_TIME,
            MissionItem::Land { .. } => cmd::NAV_LAND,
            MissionItem::ReturnToLaunch => cmd::NAV_RETURN_TO_LAUNCH,
            MissionItem::ChangeSpeed { .. } => cmd::DO_CHANGE_SPEED,
            MissionItem::Jump { .. } => cmd::DO_JUMP,
            MissionItem::Delay { .. } => cmd::NAV_DELAY,
            MissionItem::Payload { command, .. } => command.command(),
        }
    }

    /// The item's canonical form, so that an item sent in it comes back unchanged:
    /// NAV_WAYPOINT, NAV_TAKEOFF and NAV_LOITER_TIME in GLOBAL_RELATIVE_ALT_INT or GLOBAL_INT
    /// as their altitude says, yaw NaN when unset, acceptance radius 0 when unset, x = y = 0
    /// for "where the vehicle is"; NAV_LAND in GLOBAL_RELATIVE_ALT_INT with z = 0; RTL,
    /// NAV_DELAY and DO_* in MAV_FRAME_MISSION; DO_CHANGE_SPEED and NAV_DELAY as MAVSDK
    /// writes them (ground speed, −1 for the default speed, throttle −1; hour, minute and
    /// second −1); payload commands with their seven parameters as they came. In a global
    /// frame x and y are the degrees as well.
    pub fn to_raw(&self) -> RawItem {
        let positioned = |frame, params, (lat, lon): (f64, f64), z| {
            RawItem::with_xy_in_degrees(self.command(), frame, params, [lat, lon, z])
        };
        let in_mission_frame = |params, [x, y, z]: [f64; 3]| RawItem {
            command: self.command(),
            frame: frame::MISSION,
            params,
            lat_deg: 0.0,
            lon_deg: 0.0,
            x,
            y,
            z,
        };
        let frame_z = |alt: &Altitude| match *alt {
            Altitude::AboveHome(h) => (frame::GLOBAL_RELATIVE_ALT_INT, h),
            Altitude::Amsl(a) => (frame::GLOBAL_INT, a),
        };
        let lat_lon = |p: &GlobalPosition| (p.lat_deg, p.lon_deg);
        let or_here = |ll: Option<(f64, f64)>| ll.unwrap_or((0.0, 0.0));
        let yaw = |y: Option<f64>| y.unwrap_or(f64::NAN);
        match *self {
            MissionItem::Waypoint(w) => {
                let (frame, z) = frame_z(&w.position.alt);
                let radius = w.acceptance_radius_m.unwrap_or(0.0);
                let params = [w.hold_s, radius, 0.0, yaw(w.yaw_deg)];
                positioned(frame, params, lat_lon(&w.position), z)
            }
            MissionItem::Takeoff {
                alt,
                lat_lon_deg,
                yaw_deg,
            } => {
                let (frame, z) = frame_z(&alt);
                let params = [0.0, 0.0, 0.0, yaw(yaw_deg)];
                positioned(frame, params, or_here(lat_lon_deg), z)
            }
            MissionItem::LoiterTime {
                position,
                time_s,
                yaw_deg,
            } => {
                let (frame, z) = frame_z(&position.alt);
                let params = [time_s, 0.0, 0.0, yaw(yaw_deg)];
                positioned(frame, params, lat_lon(&position), z)
            }
            MissionItem::Land {
                lat_lon_deg,
                yaw_deg,
            } => positioned(
                frame::GLOBAL_RELATIVE_ALT_INT,
                [0.0, 0.0, 0.0, yaw(yaw_deg)],
                or_here(lat_lon_deg),
                0.0,
            ),
            MissionItem::ReturnToLaunch => in_mission_frame([0.0; 4], [0.0; 3]),
            MissionItem::ChangeSpeed { speed_mps } => in_mission_frame(
                [SPEED_TYPE_GROUND, speed_mps.unwrap_or(-1.0), -1.0, 0.0],
                [0.0; 3],
            ),
            MissionItem::Jump { target, repeat } => {
                in_mission_frame([target as f64, repeat as f64, 0.0, 0.0], [0.0; 3])
            }
            MissionItem::Delay { time_s } => in_mission_frame([time_s, -1.0, -1.0, -1.0], [0.0; 3]),
            MissionItem::Payload { params: p, .. } => {
                in_mission_frame([p[0], p[1], p[2], p[3]], [p[4], p[5], p[6]])
            }
        }
    }

    /// [`MissionItem::to_raw`] as a `.plan` or WPL file carries it: the non-`_INT` global
    /// frames, which QGC keeps (its PlanManager converts the `_INT` ones on download), and
    /// a DO_JUMP's target numbered as the file numbers items, `first` for item 0.
    pub(crate) fn file_form(&self, first: usize) -> RawItem {
        let mut raw = self.to_raw();
        raw.frame = match raw.frame {
            frame::GLOBAL_RELATIVE_ALT_INT => frame::GLOBAL_RELATIVE_ALT,
            frame::GLOBAL_INT => frame::GLOBAL,
            f => f,
        };
        if let MissionItem::Jump { target, .. } = self {
            raw.params[0] = (*target as usize + first) as f64;
        }
        raw
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_payload_command_has_its_own_number_and_comes_back() {
        for (i, c) in PayloadCommand::ALL.iter().enumerate() {
            assert!(
                PayloadCommand::ALL[..i]
                    .iter()
                    .all(|o| o.command() != c.command()),
                "{c:?}"
            );
            let item = MissionItem::Payload {
                command: *c,
                params: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
            };
            assert_eq!(MissionItem::from_raw(&item.to_raw()), Ok(item));
        }
    }

    #[test]
    fn terrain_frames_and_unknown_commands_are_refused_by_number() {
        let wp = RawItem::with_xy_in_degrees(
            cmd::NAV_WAYPOINT,
            frame::GLOBAL_TERRAIN_ALT,
            [0.0; 4],
            [47.4, 8.5, 20.0],
        );
        let why = MissionItem::from_raw(&wp).unwrap_err();
        assert_eq!(
            why,
            Refusal::Frame {
                command: cmd::NAV_WAYPOINT,
                frame: frame::GLOBAL_TERRAIN_ALT
            }
        );
        assert_eq!(
            why.to_string(),
            "frame 10 (GLOBAL_TERRAIN_ALT) is not supported for this command"
        );
        let loiter = RawItem {
            command: cmd::NAV_LOITER_UNLIM,
            ..wp
        };
        assert_eq!(
            MissionItem::from_raw(&loiter),
            Err(Refusal::Command(cmd::NAV_LOITER_UNLIM))
        );
    }
}
