//! A `.tlog` as the plots read it: the vehicle's telemetry mapped to the PX4 topics and
//! fields it reports (LOCAL_POSITION_NED → `vehicle_local_position`, ATTITUDE_QUATERNION →
//! `vehicle_attitude`, SERVO_OUTPUT_RAW → `actuator_motors`, …), timed by the vehicle's
//! `time_boot_ms` from the first one heard. A tlog has no setpoints or truth: the plots that
//! need them are skipped.

// The *_INT global frames are superseded in common.xml, yet MAVSDK and this vehicle send them.
#![allow(deprecated)]

use std::collections::BTreeMap;

use airframe::frames::Geodetic;
use flightlog::tlog::Reader;
use mavlink_io::mavlink::dialects::common::{HEARTBEAT_DATA, MavMessage};
use mavlink_io::units::{deg_from_e7, m_from_mm};
use nalgebra::Vector3;
use workbench::plot::flight::{Column, Topics};

/// Columns by (topic, field).
pub struct TlogTopics {
    columns: BTreeMap<(&'static str, String), Column>,
    /// The vehicle's system id, once heard.
    system_id: Option<u8>,
}

/// A mission item heard before the home it may be relative to.
struct Item {
    t_s: f64,
    lat_deg: f64,
    lon_deg: f64,
    alt_m: f64,
    relative: bool,
}

impl TlogTopics {
    /// The vehicle's telemetry in `bytes` (the first system that sends a HEARTBEAT from
    /// component 1, so a GCS's own messages are left out).
    pub fn parse(bytes: &[u8]) -> Result<TlogTopics, String> {
        let mut reader = Reader::new(bytes);
        let mut t = TlogTopics {
            columns: BTreeMap::new(),
            system_id: None,
        };
        let mut vehicle = None;
        let mut boot0_ms = None;
        let mut now_s = 0.0;
        let mut items = Vec::new();
        let mut home: Option<(Geodetic, Vector3<f64>)> = None;
        let mut records = 0usize;
        while let Some((_, header, msg)) = reader.next_message() {
            records += 1;
            if let MavMessage::HEARTBEAT(hb) = &msg
                && vehicle.is_none()
                && header.component_id == 1
                && hb.autopilot
                    != mavlink_io::mavlink::dialects::common::MavAutopilot::MAV_AUTOPILOT_INVALID
            {
                vehicle = Some(header.system_id);
            }
            // Mission items go from the GCS to the vehicle: taken from anyone.
            if let MavMessage::MISSION_ITEM_INT(m) = &msg
                && m.mission_type
                    == mavlink_io::mavlink::dialects::common::MavMissionType::MAV_MISSION_TYPE_MISSION
                && (m.x, m.y) != (0, 0)
            {
                use mavlink_io::mavlink::dialects::common::MavFrame::*;
                items.push(Item {
                    t_s: now_s,
                    lat_deg: deg_from_e7(m.x),
                    lon_deg: deg_from_e7(m.y),
                    alt_m: f64::from(m.z),
                    relative: matches!(
                        m.frame,
                        MAV_FRAME_GLOBAL_RELATIVE_ALT | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
                    ),
                });
                continue;
            }
            if vehicle != Some(header.system_id) || header.component_id != 1 {
                continue;
            }
            // A HEARTBEAT has no time of its own: it is placed at the last one heard.
            if let MavMessage::HEARTBEAT(hb) = &msg {
                t.push_status(hb, now_s);
                continue;
            }
            let mut at = |boot_ms: u32| {
                let b0 = *boot0_ms.get_or_insert(boot_ms);
                now_s = f64::from(boot_ms.saturating_sub(b0)) * 1e-3;
                now_s
            };
            match &msg {
                MavMessage::ATTITUDE_QUATERNION(q) => {
                    let s = at(q.time_boot_ms);
                    for (i, v) in [q.q1, q.q2, q.q3, q.q4].into_iter().enumerate() {
                        t.push("vehicle_attitude", &format!("q[{i}]"), s, f64::from(v));
                    }
                }
                MavMessage::ATTITUDE(a) => {
                    let s = at(a.time_boot_ms);
                    for (i, v) in [a.rollspeed, a.pitchspeed, a.yawspeed]
                        .into_iter()
                        .enumerate()
                    {
                        t.push(
                            "vehicle_angular_velocity",
                            &format!("xyz[{i}]"),
                            s,
                            f64::from(v),
                        );
                    }
                }
                MavMessage::LOCAL_POSITION_NED(p) => {
                    let s = at(p.time_boot_ms);
                    for (f, v) in [
                        ("x", p.x),
                        ("y", p.y),
                        ("z", p.z),
                        ("vx", p.vx),
                        ("vy", p.vy),
                        ("vz", p.vz),
                    ] {
                        t.push("vehicle_local_position", f, s, f64::from(v));
                    }
                }
                MavMessage::GLOBAL_POSITION_INT(g) => {
                    let s = at(g.time_boot_ms);
                    t.push("vehicle_global_position", "lat", s, deg_from_e7(g.lat));
                    t.push("vehicle_global_position", "lon", s, deg_from_e7(g.lon));
                    t.push("vehicle_global_position", "alt", s, m_from_mm(g.alt));
                }
                MavMessage::SERVO_OUTPUT_RAW(o) => {
                    let s = at(o.time_usec / 1000);
                    let commands = crate::gcs::messages::motor_commands(o);
                    for (i, u) in commands.into_iter().enumerate() {
                        let u = u.unwrap_or(f64::NAN);
                        t.push("actuator_motors", &format!("control[{i}]"), s, u);
                    }
                }
                // PX4 logs the item reached as `mission_result`.
                MavMessage::MISSION_ITEM_REACHED(r) => {
                    t.push("mission_result", "seq_reached", now_s, f64::from(r.seq));
                }
                MavMessage::HOME_POSITION(h) => {
                    let geo = Geodetic {
                        lat_deg: deg_from_e7(h.latitude),
                        lon_deg: deg_from_e7(h.longitude),
                        alt_amsl_m: m_from_mm(h.altitude),
                    };
                    let local = Vector3::new(f64::from(h.x), f64::from(h.y), f64::from(h.z));
                    for (f, v) in [
                        ("lat", geo.lat_deg),
                        ("lon", geo.lon_deg),
                        ("alt", geo.alt_amsl_m),
                        ("x", local.x),
                        ("y", local.y),
                        ("z", local.z),
                    ] {
                        t.push("home_position", f, now_s, v);
                    }
                    home.get_or_insert((geo, local));
                }
                _ => {}
            }
        }
        if records == 0 {
            return Err(match reader.stop() {
                Some(stop) => format!("not a tlog ({stop})"),
                None => "no MAVLink records".into(),
            });
        }
        if let Some((geo, local)) = home {
            // The local frame's origin, from where home lies in it.
            let origin = geo.offset_ned(&(-local));
            t.push("vehicle_local_position", "ref_lat", 0.0, origin.lat_deg);
            t.push("vehicle_local_position", "ref_lon", 0.0, origin.lon_deg);
            t.push("vehicle_local_position", "ref_alt", 0.0, origin.alt_amsl_m);
        }
        let home_alt = home.map(|(g, _)| g.alt_amsl_m);
        for it in items {
            let alt = match (it.relative, home_alt) {
                (true, Some(h)) => h + it.alt_m,
                (true, None) => continue,
                (false, _) => it.alt_m,
            };
            let topic = "navigator_mission_item";
            t.push(topic, "latitude", it.t_s, it.lat_deg);
            t.push(topic, "longitude", it.t_s, it.lon_deg);
            t.push(topic, "altitude", it.t_s, alt);
        }
        t.system_id = vehicle.and_then(|id| u8::try_from(id).ok());
        Ok(t)
    }

    /// The vehicle's system id (the first that sent a vehicle's HEARTBEAT).
    pub fn system_id(&self) -> Option<u8> {
        self.system_id
    }

    /// A HEARTBEAT as `vehicle_status`: PX4's nav_state of the mode its custom_mode names,
    /// arming_state 2 armed / 1 disarmed, failsafe from system_status CRITICAL or EMERGENCY.
    fn push_status(&mut self, hb: &HEARTBEAT_DATA, now_s: f64) {
        use mavlink_io::mavlink::dialects::common::{MavModeFlag, MavState};
        let topic = "vehicle_status";
        if let Some(mode) = crate::gcs::px4_mode::mode_from_custom_word(hb.custom_mode) {
            let nav = crate::flight_log::topics::nav_state(mode);
            self.push(topic, "nav_state", now_s, f64::from(nav));
        }
        let armed = hb
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
        self.push(topic, "arming_state", now_s, if armed { 2.0 } else { 1.0 });
        let failsafe = matches!(
            hb.system_status,
            MavState::MAV_STATE_CRITICAL | MavState::MAV_STATE_EMERGENCY
        );
        self.push(topic, "failsafe", now_s, f64::from(u8::from(failsafe)));
    }

    fn push(&mut self, topic: &'static str, field: &str, t_s: f64, v: f64) {
        let c = self
            .columns
            .entry((topic, field.to_owned()))
            .or_insert_with(|| Column {
                t_s: Vec::new(),
                values: Vec::new(),
            });
        // Times must increase: a repeat (the same sample sent on two streams) is dropped.
        if c.t_s.last().is_some_and(|&last| t_s < last) {
            return;
        }
        c.t_s.push(t_s);
        c.values.push(v);
    }
}

impl Topics for TlogTopics {
    fn column(&self, topic: &str, field: &str) -> Option<Column> {
        self.columns
            .iter()
            .find(|((t, f), _)| *t == topic && f == field)
            .map(|(_, c)| c.clone())
    }
}
