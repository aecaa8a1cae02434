//! `quadsitl fly` over the two-process SITL: `quadsitl plant` and `quadsitl autopilot` started
//! as `quadsitl sitl` starts them (its [`Pair`]), the plan uploaded over the mission protocol
//! on the API link, the flight followed as a ground station follows it, and the truth read
//! from the plant's port (HIL_STATE_QUATERNION, as any peer may ask for it).

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use airframe::frames::Geodetic;
use mavlink_io::Message;
use mavlink_io::mavlink::MessageData;
use mavlink_io::mavlink::dialects::common::{
    HIL_STATE_QUATERNION_DATA, MISSION_CURRENT_DATA, MavCmd, MavModeFlag, MavResult,
    MavSysStatusSensor, MissionState,
};
use mavlink_io::units::{deg_from_e7, m_from_cm, m_from_mm};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use clap::Parser;

use super::Flight;
use super::report::{Recorder, Report, ReportHead, TruthSample};
use crate::cli::{Cli, Command, PlantArgs, SitlArgs};
use crate::gcs::px4_mode::mode_from_custom_word;
use crate::mavlink_client::{self, Connection, TextChunks, plan};
use crate::ports;
use crate::sitl::Pair;

/// How long the plant may take to open its HIL port, and the vehicle to be heard.
const START_WAIT: Duration = Duration::from_secs(20);
/// How long an upload or a command may take (wall clock).
const PROTOCOL_WAIT: Duration = Duration::from_secs(10);
/// The truth asked of the plant: 50 Hz of simulated time.
const TRUTH_INTERVAL_US: f32 = 20_000.0;
/// How long the words a refusal comes with are waited for (wall clock).
const REFUSAL_WORDS_WAIT: Duration = Duration::from_millis(200);
/// Longest wait on the sockets per loop.
const POLL_WAIT: Duration = Duration::from_millis(2);
/// Wall-clock cap of a flight, whatever its simulated limit (a real-time factor of 2 at
/// the very least).
const WALL_PER_SIM_S: f64 = 0.5;

/// Why the SITL did not start (exit code 3), or why the flight could not go on.
pub enum Failed {
    NoSitl(String),
    Flight(String),
}

/// Flies `flight` over the two processes `plant_args` describes (the autopilot's view
/// telemetry to `view_link`, when a view is served); the report, or why not.
pub fn fly(
    flight: &Flight,
    plant_args: PlantArgs,
    view_link: Option<SocketAddr>,
) -> Result<Report, Failed> {
    let exe = std::env::current_exe()
        .map_err(|e| Failed::NoSitl(format!("cannot find this executable: {e}")))?;
    let params = std::env::temp_dir().join(format!(
        "quadsitl-fly-{}-{}.toml",
        std::process::id(),
        plant_args.instance
    ));
    let _ = std::fs::remove_file(&params);
    let mut args = sitl_args(plant_args, params.clone())?;
    args.links.log = flight.log.clone();
    args.links.controller = flight.controller.clone();
    args.links.excite = flight.excite.clone();
    args.view_link = view_link;
    let result = run(flight, &exe, &args);
    let _ = std::fs::remove_file(&params);
    result
}

fn sitl_args(plant: PlantArgs, params: PathBuf) -> Result<SitlArgs, Failed> {
    let mut args = match Cli::try_parse_from(["quadsitl", "sitl"]).map(|c| c.command) {
        Ok(Some(Command::Sitl(a))) => a,
        _ => {
            return Err(Failed::NoSitl(
                "internal: sitl's defaults do not parse".into(),
            ));
        }
    };
    args.plant = plant;
    args.links.params = Some(params);
    Ok(args)
}

fn local(port: u16) -> SocketAddr {
    SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port))
}

fn run(flight: &Flight, exe: &std::path::Path, args: &SitlArgs) -> Result<Report, Failed> {
    let start = Instant::now();
    let instance = args.plant.instance;
    let system = ports::system_id(instance);
    // Bound before the autopilot starts, where it streams before a client writes.
    let mut api = Connection::open(
        local(ports::api_remote_port(instance)),
        local(ports::api_local_port(instance)),
        system,
    )
    .map_err(|e| Failed::NoSitl(format!("the API port of instance {instance}: {e}")))?;
    let mut pair = Pair::start_plant(exe, args).map_err(Failed::NoSitl)?;
    let result = (|| {
        pair.wait_plant_ready(START_WAIT).map_err(Failed::NoSitl)?;
        let mut truth = Connection::open(local(0), local(ports::hil_port(instance)), system)
            .map_err(|e| Failed::NoSitl(format!("the plant's port: {e}")))?;
        pair.start_autopilot(args).map_err(Failed::NoSitl)?;
        api.wait_for("HEARTBEAT", START_WAIT, |m| {
            matches!(m, Message::HEARTBEAT(_)).then_some(())
        })
        .map_err(|e| Failed::NoSitl(e.to_string()))?;
        follow(flight, &mut api, &mut truth, &mut pair, start)
    })();
    // SIGTERM first: the autopilot closes its logs before it goes.
    pair.stop();
    result
}

/// What the flight waits for.
#[derive(Debug, Clone, PartialEq)]
enum Phase {
    Prearm,
    Upload,
    /// The vehicle refused the plan; its STATUSTEXT is awaited until `until`.
    Refused {
        why: String,
        until: Instant,
    },
    WaitArmTime,
    Arm,
    Start,
    Flying,
}

fn follow(
    flight: &Flight,
    api: &mut Connection,
    truth: &mut Connection,
    pair: &mut Pair,
    start: Instant,
) -> Result<Report, Failed> {
    let flight_err = |e: mavlink_client::ClientError| Failed::Flight(e.to_string());
    let mut rec = Recorder::new(flight.planned.clone(), flight.params.navigator.nav_acc_rad);
    let mut phase = Phase::Prearm;
    let mut sim_s = 0.0;
    let mut truth_asked_at: Option<Instant> = None;
    let wall_cap = Duration::from_secs_f64(60.0 + flight.time_limit_s * WALL_PER_SIM_S);
    let home = flight.home;
    let mut text = TextChunks::default();
    let stopped = loop {
        let now = Instant::now();
        if let Err(dead) = pair.check_alive() {
            break Some(dead);
        }
        if now - start > wall_cap {
            break Some(format!(
                "the flight took over {:.0} s of wall clock",
                wall_cap.as_secs_f64()
            ));
        }
        if sim_s > flight.time_limit_s {
            break Some(format!(
                "the time limit of {:.0} simulated s passed",
                flight.time_limit_s
            ));
        }
        if rec.finished() {
            // Whether the mission ended, asked once the vehicle has disarmed.
            hear_mission_state(&mut rec, api)?;
            break None;
        }
        // Until the first truth sample, and every second of wall clock: the plant forgets a
        // peer that stops asking.
        if truth_asked_at.is_none_or(|t| now - t > Duration::from_secs(1)) {
            ask_truth(truth).map_err(flight_err)?;
            truth_asked_at = Some(now);
        }
        api.heartbeat_if_due(now).map_err(flight_err)?;
        let mut prearm = false;
        api.poll(POLL_WAIT, &mut |_, msg| {
            on_vehicle(msg, sim_s, &mut rec, &mut prearm, &mut text);
        })
        .map_err(flight_err)?;
        truth
            .poll(Duration::ZERO, &mut |_, msg| {
                if let Message::HIL_STATE_QUATERNION(s) = msg {
                    let sample = truth_sample(s, &home);
                    sim_s = sample.t_s;
                    rec.truth(sample);
                }
            })
            .map_err(flight_err)?;
        match phase {
            Phase::Prearm if prearm => phase = Phase::Upload,
            Phase::Upload => {
                let refused = plan::upload_plan(
                    api,
                    &flight.plan,
                    plan::Flavour::Px4,
                    PROTOCOL_WAIT,
                    &mut |_, _, _| {},
                )
                .map_err(flight_err)?;
                phase = match refused {
                    // What the vehicle says of its refusal comes just after its ACK.
                    Some(why) => Phase::Refused {
                        why: why.to_string(),
                        until: now + REFUSAL_WORDS_WAIT,
                    },
                    None => Phase::WaitArmTime,
                };
            }
            Phase::Refused { ref why, until } if now >= until => break Some(why.clone()),
            Phase::WaitArmTime if sim_s >= flight.arm_at_s => phase = Phase::Arm,
            Phase::Arm | Phase::Start => {
                let (cmd, params, next) = if phase == Phase::Arm {
                    let mut p = [0.0; 7];
                    p[0] = 1.0;
                    (MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, p, Phase::Start)
                } else {
                    (MavCmd::MAV_CMD_MISSION_START, [0.0; 7], Phase::Flying)
                };
                match api
                    .command(cmd, params, PROTOCOL_WAIT)
                    .map_err(flight_err)?
                {
                    MavResult::MAV_RESULT_ACCEPTED => phase = next,
                    refused => break Some(format!("{cmd:?} was refused: {refused:?}")),
                }
            }
            _ => {}
        }
    };
    Ok(rec.report(
        ReportHead {
            file: flight.file.clone(),
            path: "two-process",
            seed: flight.seed,
            return_added: flight.return_added,
            items: flight.plan.mission.items.len(),
            time_limit_s: flight.time_limit_s,
            wall_time_s: start.elapsed().as_secs_f64(),
        },
        stopped,
    ))
}

/// The mission's state by MISSION_CURRENT (asked for, as the stream is thinned), into
/// the recorder.
fn hear_mission_state(rec: &mut Recorder, api: &mut Connection) -> Result<(), Failed> {
    api.request_message(MISSION_CURRENT_DATA::ID)
        .map_err(|e| Failed::Flight(e.to_string()))?;
    let state = api
        .wait_for("MISSION_CURRENT", PROTOCOL_WAIT, |m| match m {
            Message::MISSION_CURRENT(c) => Some(c.mission_state),
            _ => None,
        })
        .map_err(|e| Failed::Flight(e.to_string()))?;
    if state == MissionState::MISSION_STATE_COMPLETE {
        rec.mission_done();
    }
    Ok(())
}

fn ask_truth(truth: &mut Connection) -> Result<(), mavlink_client::ClientError> {
    let mut p = [0.0; 7];
    p[0] = HIL_STATE_QUATERNION_DATA::ID as f32;
    p[1] = TRUTH_INTERVAL_US;
    let msg = mavlink_io::command_long((0, 0), MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, p);
    truth.send(&msg)
}

/// A message from the vehicle, into the recorder; `prearm` is set when SYS_STATUS says the
/// pre-arm checks pass.
fn on_vehicle(
    msg: &Message,
    sim_s: f64,
    rec: &mut Recorder,
    prearm: &mut bool,
    text: &mut TextChunks,
) {
    match msg {
        Message::HEARTBEAT(h) => {
            if let Some(mode) = mode_from_custom_word(h.custom_mode) {
                rec.mode(sim_s, mode.name());
            }
            rec.armed(
                sim_s,
                h.base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            );
        }
        Message::SYS_STATUS(s) => {
            *prearm = s
                .onboard_control_sensors_health
                .contains(MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK);
        }
        Message::STATUSTEXT(t) => {
            if let Some(whole) = text.take(t) {
                rec.message(sim_s, &whole);
            }
        }
        Message::MISSION_ITEM_REACHED(r) => rec.item_reached(r.seq, sim_s),
        Message::MISSION_CURRENT(c) if c.mission_state == MissionState::MISSION_STATE_COMPLETE => {
            rec.mission_done()
        }
        Message::BATTERY_STATUS(b) if b.voltages[0] != u16::MAX && b.current_battery >= 0 => {
            rec.power(
                sim_s,
                f64::from(b.voltages[0]) * 1e-3,
                f64::from(b.current_battery) * 0.01,
            );
        }
        _ => {}
    }
}

/// The plant's truth as a sample: NED from home (the recorder takes the ground from where
/// the vehicle first rests).
fn truth_sample(s: &HIL_STATE_QUATERNION_DATA, home: &Geodetic) -> TruthSample {
    let here = Geodetic {
        lat_deg: deg_from_e7(s.lat),
        lon_deg: deg_from_e7(s.lon),
        alt_amsl_m: m_from_mm(s.alt),
    };
    let [w, x, y, z] = s.attitude_quaternion.map(f64::from);
    let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    TruthSample {
        t_s: s.time_usec as f64 * 1e-6,
        pos_ned_m: home.ned_to(&here),
        vel_ned_mps: Vector3::new(m_from_cm(s.vx), m_from_cm(s.vy), m_from_cm(s.vz)),
        tilt_deg: super::tilt_deg(&q),
    }
}
