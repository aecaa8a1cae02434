//! What makes a mission item acceptable, independent of where it came from.

use crate::item::{Altitude, GlobalPosition, MissionItem};

/// The most items a mission holds (MISSION_ACK NO_SPACE beyond).
pub const MAX_ITEMS: usize = 2000;

/// The longest a loiter or a delay may wait, s (a day: longer is a typing error, not a plan).
const MAX_WAIT_S: f64 = 86_400.0;

/// Why an item is refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ItemError {
    #[error("latitude {0} is outside −90..90")]
    Latitude(f64),
    #[error("longitude {0} is outside −180..180")]
    Longitude(f64),
    #[error("altitude {0} m is not usable")]
    Altitude(f64),
    #[error("parameter {name} = {value} is out of range")]
    Param { name: &'static str, value: f64 },
    #[error("jump target {target} is outside the mission of {count} items")]
    JumpTarget { target: u16, count: usize },
}

pub(crate) fn check_lat_lon(lat: f64, lon: f64) -> Result<(), ItemError> {
    if !(lat.is_finite() && (-90.0..=90.0).contains(&lat)) {
        return Err(ItemError::Latitude(lat));
    }
    if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
        return Err(ItemError::Longitude(lon));
    }
    Ok(())
}

fn check_alt(alt: &Altitude) -> Result<(), ItemError> {
    let v = match *alt {
        Altitude::AboveHome(h) => h,
        Altitude::Amsl(a) => a,
    };
    if v.is_finite() && (-1000.0..=20_000.0).contains(&v) {
        Ok(())
    } else {
        Err(ItemError::Altitude(v))
    }
}

/// Checks a position's latitude, longitude and altitude (a waypoint's, a rally point's).
pub fn validate_position(p: &GlobalPosition) -> Result<(), ItemError> {
    check_lat_lon(p.lat_deg, p.lon_deg)?;
    check_alt(&p.alt)
}

fn check_param(name: &'static str, value: f64, min: f64, max: f64) -> Result<(), ItemError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ItemError::Param { name, value })
    }
}

fn check_yaw(yaw: Option<f64>) -> Result<(), ItemError> {
    match yaw {
        Some(y) => check_param("yaw", y, -360.0, 360.0),
        None => Ok(()),
    }
}

/// Checks one item of a mission of `count` items.
pub fn validate_item(item: &MissionItem, count: usize) -> Result<(), ItemError> {
    match item {
        MissionItem::Waypoint(w) => {
            validate_position(&w.position)?;
            check_param("hold", w.hold_s, 0.0, 3600.0)?;
            if let Some(r) = w.acceptance_radius_m {
                check_param("acceptance radius", r, 0.0, 1000.0)?;
            }
            check_yaw(w.yaw_deg)
        }
        MissionItem::Takeoff {
            alt,
            lat_lon_deg,
            yaw_deg,
        } => {
            check_alt(alt)?;
            if let Some((lat, lon)) = lat_lon_deg {
                check_lat_lon(*lat, *lon)?;
            }
            check_yaw(*yaw_deg)
        }
        MissionItem::LoiterTime {
            position,
            time_s,
            yaw_deg,
        } => {
            validate_position(position)?;
            check_param("loiter time", *time_s, 0.0, MAX_WAIT_S)?;
            check_yaw(*yaw_deg)
        }
        MissionItem::Land {
            lat_lon_deg,
            yaw_deg,
        } => {
            if let Some((lat, lon)) = lat_lon_deg {
                check_lat_lon(*lat, *lon)?;
            }
            check_yaw(*yaw_deg)
        }
        MissionItem::ReturnToLaunch => Ok(()),
        MissionItem::ChangeSpeed { speed_mps } => match speed_mps {
            Some(s) => check_param("speed", *s, 0.0, 50.0),
            None => Ok(()),
        },
        MissionItem::Jump { target, repeat } => {
            if *target as usize >= count {
                return Err(ItemError::JumpTarget {
                    target: *target,
                    count,
                });
            }
            check_param("repeat", *repeat as f64, -1.0, 10_000.0)
        }
        MissionItem::Delay { time_s } => check_param("delay", *time_s, 0.0, MAX_WAIT_S),
        // Kept verbatim for a payload that is not there: no value of theirs matters here.
        MissionItem::Payload { .. } => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::item::PayloadCommand;

    #[test]
    fn delays_and_payload_items() {
        let delay = |time_s| MissionItem::Delay { time_s };
        let refused = |name, value| Err(ItemError::Param { name, value });
        let cases = [
            ("no delay", delay(0.0), Ok(())),
            ("3 s", delay(3.0), Ok(())),
            ("a day", delay(86_400.0), Ok(())),
            ("past a day", delay(86_400.5), refused("delay", 86_400.5)),
            ("negative", delay(-1.0), refused("delay", -1.0)),
            (
                "infinite",
                delay(f64::INFINITY),
                refused("delay", f64::INFINITY),
            ),
            (
                "gimbal pitch, NaN yaw and rates",
                MissionItem::Payload {
                    command: PayloadCommand::GimbalManagerPitchYaw,
                    params: [-45.0, f64::NAN, f64::NAN, f64::NAN, 12.0, 0.0, 0.0],
                },
                Ok(()),
            ),
        ];
        for (what, item, want) in cases {
            assert_eq!(validate_item(&item, 1), want, "{what}");
        }
        // NaN is out of range too, though it compares unequal to itself.
        assert!(matches!(
            validate_item(&delay(f64::NAN), 1),
            Err(ItemError::Param { name: "delay", value }) if value.is_nan()
        ));
    }
}
