//! `--log DIR`: the autopilot's ULog, in PX4's format and topic names, written by a thread
//! behind a bounded queue (the flight loop never waits on the disk), with the plant's truth
//! as PX4 SITL's `*_groundtruth` topics and the process's diagnostics as logged strings.
//! The `.tlog` recorders of the ground-station links are [`tlog`].
//!
//! The same [`FlightLog`] serves the autopilot process and the in-process loop: it is a
//! [`FrameSink`], and the truth reaches it as HIL_STATE_QUATERNION values either way (over
//! the HIL link, or built by the plant edge in process) — never the vehicle.

pub mod files;
pub mod tlog;
pub mod topics;

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, channel};

use airframe::frames::{Geodetic, TangentPlane};
use autopilot::params::{ParamStore, ParamType};
use autopilot::status::Home;
use flightlog::ulog::{Format, Level, Logger, MsgId, ParamValue, Row, Stats, Writer};
use mavlink_io::mavlink::dialects::common::HIL_STATE_QUATERNION_DATA;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::feed::{AutopilotFrame, FrameSink, PlantFrame};
use topics::{Topic, TruthSample};

/// Records the queue holds: at `--speed max` the writer thread drains it many times per
/// wall-clock second, so a full queue means the disk stalled.
const QUEUE_RECORDS: usize = 16_384;
/// The truth's rate in the log, per simulated second (PX4 SITL's groundtruth rate).
pub const TRUTH_INTERVAL_US: u64 = 20_000;

/// What the log's header says about the vehicle.
pub struct LogStart<'a> {
    pub system_id: u8,
    pub airframe_name: &'a str,
    pub rotor_count: usize,
    /// The parameters as the flight starts.
    pub params: &'a ParamStore,
    /// Unix time now, µs (PX4's `time_ref_utc` and the file name).
    pub unix_us: u64,
    /// The simulated time the log starts at, µs.
    pub start_us: u64,
}

/// One diagnostics event waiting to be logged.
struct Event {
    level: Level,
    time_us: u64,
    text: String,
}

/// The tracing side of the log: events go through a channel the flight thread drains.
struct EventForward(Sender<Event>);

impl crate::diagnostics::EventSink for EventForward {
    fn event(&mut self, level: tracing::Level, time_us: u64, text: &str) {
        let level = match level {
            tracing::Level::ERROR => Level::Error,
            tracing::Level::WARN => Level::Warning,
            tracing::Level::INFO => Level::Info,
            tracing::Level::DEBUG | tracing::Level::TRACE => Level::Debug,
        };
        let _ = self.0.send(Event {
            level,
            time_us,
            text: text.to_owned(),
        });
    }
}

/// When each topic is next due.
struct Schedule {
    id: MsgId,
    interval_us: u64,
    next_us: u64,
}

/// An open flight log.
pub struct FlightLog {
    logger: Logger,
    path: PathBuf,
    topics: Vec<Schedule>,
    events: Receiver<Event>,
    system_id: u8,
    rotor_count: usize,
    /// Simulated time of arming, µs (vehicle_status.armed_time).
    armed_since_us: u64,
    was_armed: bool,
    last_home: Option<Home>,
    /// The mission's items as last logged.
    last_mission: Option<missions::Mission>,
    /// The truth's local frame: horizontally the estimator's origin; vertically where the
    /// vehicle truly was when the estimator set it (its local z is zero there, while the
    /// origin's altitude carries that GPS fix's error). The first truth's position until then.
    reference: Option<TangentPlane>,
    /// Whether `reference` is the estimator's origin yet.
    referenced_to_origin: bool,
    last_truth: Option<Geodetic>,
    last_truth_us: Option<u64>,
    /// In process: when the plant's truth is next logged.
    next_plant_truth_us: u64,
    /// The earliest time a periodic autopilot topic is due.
    next_due_us: u64,
}

impl FlightLog {
    /// Whether the estimator's origin has come and the truth's frame not yet moved onto it.
    fn origin_pending(&self, frame: &AutopilotFrame) -> bool {
        // (The estimate is copied only until then.)
        !self.referenced_to_origin && frame.core.estimate().origin.is_some()
    }
}

impl FlightLog {
    /// Creates the ULog `file` (its directory must exist) and starts its writer thread.
    pub fn create(file: &Path, start: &LogStart) -> Result<FlightLog, String> {
        let out = std::fs::File::create(file).map_err(|e| format!("{}: {e}", file.display()))?;
        let failed = |e: flightlog::ulog::Error| format!("{}: {e}", file.display());
        let mut w = Writer::new(
            std::io::BufWriter::with_capacity(1 << 16, out),
            start.start_us,
        )
        .map_err(failed)?;
        for (key, value) in info(start) {
            w.info_str(key, &value).map_err(failed)?;
        }
        w.info_u32("ver_sw_release", crate::gcs::service::FLIGHT_SW_VERSION)
            .map_err(failed)?;
        w.info_i32("time_ref_utc", 0).map_err(failed)?;
        for i in 0..start.params.len() {
            let (Some(p), Some(v)) = (start.params.info(i), start.params.get(i)) else {
                continue;
            };
            w.param(p.name, param_value(p.ty, v)).map_err(failed)?;
        }
        let formats: Vec<Format> = topics::formats();
        for f in &formats {
            w.format(f).map_err(failed)?;
        }
        let mut schedule = Vec::with_capacity(topics::TOPICS.len());
        for (t, interval_us) in topics::TOPICS {
            let id = w.subscribe(t.name(), 0).map_err(failed)?;
            schedule.push(Schedule {
                id,
                interval_us: *interval_us,
                next_us: 0,
            });
        }
        let logger = Logger::spawn(w, QUEUE_RECORDS).map_err(failed)?;
        let (tx, rx) = channel();
        crate::diagnostics::attach(Some(Box::new(EventForward(tx))));
        Ok(FlightLog {
            logger,
            path: file.to_owned(),
            topics: schedule,
            events: rx,
            system_id: start.system_id,
            rotor_count: start.rotor_count,
            armed_since_us: 0,
            was_armed: false,
            last_home: None,
            last_mission: None,
            reference: None,
            referenced_to_origin: false,
            last_truth: None,
            last_truth_us: None,
            next_plant_truth_us: 0,
            next_due_us: 0,
        })
    }

    /// PX4's system-identification logging profile (SDLOG_PROFILE bit 2): the IMU, the
    /// estimated rates, their setpoints and the motor commands on every frame, and every ESC
    /// report, for `quadsitl identify`.
    pub fn log_for_identification(&mut self) {
        // 1 µs on the grid: due on every frame, whatever the frame period.
        const EVERY_FRAME_US: u64 = 1;
        for t in [
            Topic::SensorCombined,
            Topic::VehicleAngularVelocity,
            Topic::VehicleRatesSetpoint,
            Topic::ActuatorMotors,
            Topic::EscStatus,
        ] {
            self.topics[t as usize].interval_us = EVERY_FRAME_US;
        }
    }

    /// The ULog file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether topic `i` is due at `time_us` (and, if so, when it is next).
    fn due(&mut self, t: Topic, time_us: u64) -> Option<MsgId> {
        let s = &mut self.topics[t as usize];
        if time_us < s.next_us {
            return None;
        }
        s.next_us = if s.interval_us == 0 {
            0
        } else {
            // Keep to the grid, so a topic's rate does not drift with the frame period.
            time_us - time_us % s.interval_us + s.interval_us
        };
        Some(s.id)
    }

    fn write(&mut self, id: MsgId, row: &Row) {
        // A row that does not fit its format is a bug in `topics`, caught by the tests
        // that read the log back; in flight it is dropped, never a crash.
        let _ = self.logger.data(id, row);
    }

    fn write_if_due(&mut self, t: Topic, time_us: u64, row: impl FnOnce() -> Option<Row>) {
        if let Some(id) = self.due(t, time_us)
            && let Some(r) = row()
        {
            self.write(id, &r);
        }
    }

    /// A parameter changed (PARAM_SET): logged as a changed parameter.
    pub fn param_changed(&mut self, time_us: u64, name: &str, ty: ParamType, value: f64) {
        self.logger.param(time_us, name, param_value(ty, value));
    }

    /// The plant's truth, as HIL_STATE_QUATERNION carries it.
    pub fn truth(&mut self, m: &HIL_STATE_QUATERNION_DATA) {
        use mavlink_io::units::{deg_from_e7, m_from_cm, m_from_mm};
        if self.last_truth_us.is_some_and(|t| m.time_usec <= t) {
            return; // a resent frame's copy
        }
        self.last_truth_us = Some(m.time_usec);
        let [w, x, y, z] = m.attitude_quaternion.map(f64::from);
        let sample = TruthSample {
            time_us: m.time_usec,
            attitude: UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
            vel_ned_mps: Vector3::new(m_from_cm(m.vx), m_from_cm(m.vy), m_from_cm(m.vz)),
            position: Geodetic {
                lat_deg: deg_from_e7(m.lat),
                lon_deg: deg_from_e7(m.lon),
                alt_amsl_m: m_from_mm(m.alt),
            },
        };
        self.last_truth = Some(sample.position);
        let reference = *self
            .reference
            .get_or_insert_with(|| sample.position.tangent_plane());
        let t = sample.time_us;
        let ids = [
            self.due(Topic::VehicleLocalPositionGroundtruth, t),
            self.due(Topic::VehicleAttitudeGroundtruth, t),
            self.due(Topic::VehicleGlobalPositionGroundtruth, t),
        ];
        if let Some(id) = ids[0] {
            self.write(id, &topics::local_position_truth(&sample, &reference));
        }
        if let Some(id) = ids[1] {
            self.write(id, &topics::attitude(t, &sample.attitude, 0));
        }
        if let Some(id) = ids[2] {
            self.write(id, &topics::global_position_truth(&sample));
        }
    }

    /// A notice of the vehicle, as the autopilot process logs its notices (in process they
    /// reach no stderr, so no diagnostics event).
    /// The navigator's events of a frame at `time_us`: an item reached is a
    /// `mission_result` row.
    pub fn nav_events(
        &mut self,
        time_us: u64,
        events: &[autopilot::navigator::NavEvent],
        mission: &autopilot::status::MissionStatus,
    ) {
        let id = self.topics[Topic::MissionResult as usize].id;
        for e in events {
            if let autopilot::navigator::NavEvent::ItemReached(seq) = e {
                self.write(id, &topics::mission_result(time_us, *seq, mission));
            }
        }
    }

    pub fn notice(&mut self, time_us: u64, n: &autopilot::commander::Notice) {
        use autopilot::commander::Severity::*;
        let level = match n.severity {
            Emergency => Level::Emergency,
            Critical => Level::Critical,
            Warning => Level::Warning,
            Notice => Level::Notice,
            Info => Level::Info,
        };
        self.logger.log(level, time_us, &n.text);
    }

    /// Logs the diagnostics events that came since the last call.
    fn drain_events(&mut self) {
        while let Ok(e) = self.events.try_recv() {
            self.logger.log(e.level, e.time_us, &e.text);
        }
    }

    /// Stops the writer thread and closes the file: what was written and dropped.
    pub fn close(mut self) -> Result<Stats, String> {
        crate::diagnostics::attach(None);
        self.drain_events();
        let path = self.path.clone();
        self.logger
            .close()
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    fn vehicle_topics(&mut self, time_us: u64, v: &autopilot::vehicle::Vehicle) {
        let status_due = [
            Topic::BatteryStatus,
            Topic::VehicleStatus,
            Topic::VehicleLandDetected,
        ]
        .iter()
        .any(|&t| time_us >= self.topics[t as usize].next_us);
        if !status_due {
            return;
        }
        let home_changed = v.home() != self.last_home;
        // Logged once home is known: their altitudes may be above it.
        let mission_changed = v.home().is_some() && self.last_mission.as_ref() != Some(v.mission());
        let s = v.status();
        if s.armed && !self.was_armed {
            self.armed_since_us = time_us;
        }
        self.was_armed = s.armed;
        self.write_if_due(Topic::BatteryStatus, time_us, || topics::battery_status(&s));
        let (armed_since, system_id) = (self.armed_since_us, self.system_id);
        self.write_if_due(Topic::VehicleStatus, time_us, || {
            Some(topics::vehicle_status(&s, armed_since, system_id))
        });
        self.write_if_due(Topic::VehicleLandDetected, time_us, || {
            Some(topics::land_detected(&s))
        });
        if home_changed {
            self.last_home = s.home;
            if let Some(h) = s.home {
                let id = self.topics[Topic::HomePosition as usize].id;
                self.write(id, &topics::home_position(time_us, &h));
            }
        }
        if mission_changed {
            let mission = v.mission().clone();
            self.mission_items(time_us, &mission, s.home);
            self.last_mission = Some(mission);
        }
    }

    /// One `navigator_mission_item` row per item that goes somewhere (a takeoff or landing
    /// without a position: above or at home). Logged once home is known.
    fn mission_items(&mut self, time_us: u64, mission: &missions::Mission, home: Option<Home>) {
        use missions::MissionItem as I;
        let Some(home) = home.map(|h| h.position) else {
            return;
        };
        let id = self.topics[Topic::NavigatorMissionItem as usize].id;
        let count = mission.items.len() as u16;
        let at = |lat_lon: Option<(f64, f64)>, alt_amsl_m: f64| {
            let (lat_deg, lon_deg) = lat_lon.unwrap_or((home.lat_deg, home.lon_deg));
            Geodetic {
                lat_deg,
                lon_deg,
                alt_amsl_m,
            }
        };
        for (seq, item) in mission.items.iter().enumerate() {
            let to = match item {
                I::Waypoint(w) => {
                    let p = &w.position;
                    at(Some((p.lat_deg, p.lon_deg)), p.alt.amsl_m(home.alt_amsl_m))
                }
                I::LoiterTime { position: p, .. } => {
                    at(Some((p.lat_deg, p.lon_deg)), p.alt.amsl_m(home.alt_amsl_m))
                }
                I::Takeoff {
                    alt, lat_lon_deg, ..
                } => at(*lat_lon_deg, alt.amsl_m(home.alt_amsl_m)),
                I::Land { lat_lon_deg, .. } => at(*lat_lon_deg, home.alt_amsl_m),
                _ => continue,
            };
            let nav_cmd = item.to_raw().command;
            self.write(
                id,
                &topics::mission_item(time_us, seq as u16, count, nav_cmd, &to),
            );
        }
    }
}

impl FrameSink for FlightLog {
    fn plant_frame(&mut self, frame: &PlantFrame) {
        // In process the truth comes straight from the plant, in the message the plant edge
        // would send.
        let t = frame.plant.time_us();
        if t >= self.next_plant_truth_us {
            self.next_plant_truth_us = t - t % TRUTH_INTERVAL_US + TRUTH_INTERVAL_US;
            let m = crate::plant_edge::hil_state_quaternion(&frame.plant.truth());
            self.truth(&m);
        }
    }

    fn autopilot_frame(&mut self, frame: &AutopilotFrame) {
        let input = frame.input;
        let time_us = input.imu.time_us;
        // Most frames have nothing due: they cost a comparison, not a copy of the estimate.
        // A GPS fix is logged whenever it comes; an ESC report's row is due by `next_due_us`
        // like any rated topic's; a new home or mission is looked for with the vehicle's
        // periodic topics; the diagnostics, each dated when it was said, are drained with
        // the next frame that writes rows, at most a sensor_combined interval later.
        let sensed = input.gps.is_some();
        if time_us < self.next_due_us && !sensed && !self.origin_pending(frame) {
            return;
        }
        let estimate = frame.core.estimate();
        let trace = frame.core.trace();
        if let (false, Some(o), Some(truth)) =
            (self.referenced_to_origin, estimate.origin, self.last_truth)
        {
            self.referenced_to_origin = true;
            self.reference = Some(
                Geodetic {
                    alt_amsl_m: truth.alt_amsl_m,
                    ..o
                }
                .tangent_plane(),
            );
        }
        self.write_if_due(Topic::SensorCombined, time_us, || {
            Some(topics::sensor_combined(input, 4000))
        });
        self.write_if_due(Topic::VehicleAttitude, time_us, || {
            Some(topics::attitude(
                estimate.time_us,
                &estimate.attitude,
                estimate.resets.yaw_count,
            ))
        });
        self.write_if_due(Topic::VehicleAngularVelocity, time_us, || {
            Some(topics::angular_velocity(estimate))
        });
        self.write_if_due(Topic::VehicleRatesSetpoint, time_us, || {
            Some(topics::rates_setpoint(trace))
        });
        self.write_if_due(Topic::VehicleAttitudeSetpoint, time_us, || {
            Some(topics::attitude_setpoint(trace))
        });
        self.write_if_due(Topic::TrajectorySetpoint, time_us, || {
            Some(topics::trajectory_setpoint(trace))
        });
        let motors = self.rotor_count;
        self.write_if_due(Topic::ActuatorMotors, time_us, || {
            let controls = trace.allocation.map_or([0.0; 16], |a| {
                let mut c = [0.0; 16];
                c.iter_mut()
                    .zip(a.controls.iter())
                    .for_each(|(o, i)| *o = *i);
                c
            });
            Some(topics::actuator_motors(time_us, &controls, motors))
        });
        self.write_if_due(Topic::VehicleLocalPosition, time_us, || {
            Some(topics::local_position(estimate))
        });
        self.write_if_due(Topic::VehicleGlobalPosition, time_us, || {
            topics::global_position(estimate)
        });
        self.write_if_due(Topic::EstimatorStatus, time_us, || {
            Some(topics::estimator_status(estimate))
        });
        if let Some(g) = &input.gps {
            self.write_if_due(Topic::VehicleGpsPosition, time_us, || {
                Some(topics::gps_position(g))
            });
        }
        if let Some(b) = &input.baro {
            self.write_if_due(Topic::VehicleAirData, time_us, || Some(topics::air_data(b)));
        }
        if let Some(m) = &input.mag {
            self.write_if_due(Topic::VehicleMagnetometer, time_us, || {
                Some(topics::magnetometer(m))
            });
        }
        if let Some(e) = frame.esc {
            self.write_if_due(Topic::EscStatus, time_us, || {
                Some(topics::esc_status(time_us, &e.speed_radps, motors))
            });
        }
        if let Some(v) = frame.vehicle {
            self.vehicle_topics(time_us, v);
        }
        // The next frame with a row due: the truth's topics are due when the truth comes,
        // not with a frame, and an event's (interval 0) when it happens.
        self.next_due_us = self
            .topics
            .iter()
            .zip(topics::TOPICS)
            .filter(|(s, (t, _))| s.interval_us > 0 && !t.from_truth())
            .map(|(s, _)| s.next_us)
            .min()
            .unwrap_or(0);
        self.drain_events();
    }
}

fn param_value(ty: ParamType, v: f64) -> ParamValue {
    match ty {
        ParamType::Int32 => ParamValue::I32(v as i32),
        ParamType::Float => ParamValue::F32(v as f32),
    }
}

/// The info keys PX4 writes, with this vehicle's values.
fn info(start: &LogStart) -> Vec<(&'static str, String)> {
    vec![
        ("sys_name", "quadsitl".into()),
        ("ver_hw", "SITL".into()),
        ("ver_hw_subtype", start.airframe_name.into()),
        ("ver_sw", env!("CARGO_PKG_VERSION").into()),
        ("ver_sw_branch", "main".into()),
        ("sys_os_name", std::env::consts::OS.into()),
        ("sys_os_ver", String::new()),
        ("sys_mcu", format!("SITL ({})", std::env::consts::ARCH)),
        ("sys_toolchain", "rustc".into()),
        ("sys_toolchain_ver", String::new()),
        (
            "sys_uuid",
            format!("{:016X}", crate::gcs::service::uid(start.system_id)),
        ),
    ]
}
