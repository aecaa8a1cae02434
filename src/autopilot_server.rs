//! `quadsitl autopilot`: the HIL link to a plant (lockstep, SPEC §3) and the GCS and API links
//! to ground stations (SPEC §4). This is the process's edge: it owns the sockets, the files
//! and the wall clock, and hands the vehicle values and times. The ground-station side is
//! [`Gcs`]; what it asks for (HIL sends, persisting the parameters) is done here.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use autopilot::params::ParamStore;
use autopilot::vehicle::Vehicle;
use mavlink_io::mavlink::dialects::common::{MISSION_CURRENT_DATA, SERVO_OUTPUT_RAW_DATA};
use mavlink_io::mavlink::{MavHeader, MessageData};
use mavlink_io::{Link, LockstepClient, Message, SensorVerdict, Sequencer, TcpClientLink, UdpLink};

use crate::autopilot_edge::{self, FrameAssembler};
use crate::cli::{AutopilotArgs, HilTarget};
use crate::feed::{AutopilotFrame, FrameSink, NoFeed};
use crate::flight_log::files::LogFiles;
use crate::flight_log::tlog::TlogTap;
use crate::flight_log::{FlightLog, LogStart};
use crate::gcs::link::GcsLink;
use crate::gcs::{AUTOPILOT_COMPONENT_ID, Effects, Gcs, WallTime};
use crate::pacing::FrameRuns;
use crate::{params_file, ports};

/// Heartbeats go out at 1 Hz of wall-clock time, also while the simulation holds (SPEC §4).
const HEARTBEAT_PERIOD: Duration = Duration::from_secs(1);
/// While frames stream, the GCS and API sockets are read this often (wall clock).
const GCS_POLL_PERIOD: Duration = Duration::from_millis(2);
/// How long a wait on the HIL link alone may block while frames stream back to back: the
/// next one is near.
const HIL_WAIT: Duration = Duration::from_millis(2);
/// How long a wait on the HIL link alone may block once a wait brought nothing (over TCP,
/// where there is no waiting on every socket at once).
const IDLE_HIL_WAIT: Duration = Duration::from_millis(20);
/// How long a wait on every socket may block at most: the links' retries and time-outs
/// (a mission item's is 250 ms) run at least this often. Longer than the gap between
/// bursts at `--speed N` (see [`crate::pacing`]), so an autopilot in a paced run wakes
/// only for frames and for what its ground stations send.
const IDLE_WAIT: Duration = Duration::from_millis(50);

/// The telemetry streams of the view link (`--view-link`): what the page draws of them.
const VIEW_STREAMS: [u32; 2] = [SERVO_OUTPUT_RAW_DATA::ID, MISSION_CURRENT_DATA::ID];

/// The view link's stream budget, messages per wall second: the page draws the motor
/// commands 30 times a second, and at real time its streams' own 110 a second go unthinned.
const VIEW_STREAM_BUDGET: f64 = 150.0;

/// The running autopilot process.
pub struct Server {
    vehicle: Vehicle,
    store: ParamStore,
    params_path: PathBuf,
    hil: Link,
    lockstep: LockstepClient<Message>,
    frames: FrameAssembler,
    /// Fed each stepped frame (logs and views attach here).
    feed: Box<dyn FrameSink>,
    gcs: Gcs,
    /// Wall-clock zero of the client clock.
    wall_origin: Instant,
    /// The Unix time at `wall_origin`, µs: the Unix time later is this plus the client
    /// clock, so a frame's one clock read gives both (SYSTEM_TIME; a step of the system
    /// clock during a run is not followed).
    unix_at_origin_us: u64,
    next_heartbeat: Instant,
    /// Mode, arming and system state the last heartbeat told.
    last_heartbeat_state: Option<(
        autopilot::commander::Mode,
        bool,
        autopilot::status::SystemState,
    )>,
    next_gcs_poll: Instant,
    /// How the frames arrive: back to back, or in bursts (see [`Server::wait_and_read`]).
    runs: FrameRuns,
    hil_frames: Vec<(MavHeader, Message)>,
    /// With `--log`: the ULog, and when the plant's truth last came for it.
    log: Option<FlightLog>,
    truth_heard: Option<Instant>,
    /// The parameters as last logged, to log each change.
    logged_params: Vec<f64>,
}

/// Runs the autopilot until killed.
pub fn run(args: &AutopilotArgs) -> Result<std::convert::Infallible, String> {
    // A stop asked for (the launcher's SIGTERM, Ctrl-C) closes the logs before the exit.
    crate::signals::install().map_err(|e| format!("cannot handle SIGINT/SIGTERM: {e}"))?;
    let mut server = Server::new(args)?;
    tracing::info!(
        target: "autopilot",
        "vehicle {} on HIL {}; GCS 127.0.0.1:{} → {}; API {}:{} → 127.0.0.1:{}",
        server.gcs.system_id(),
        hil_description(args),
        ports::gcs_local_port(args.instance),
        args.links.gcs,
        args.links.bind,
        ports::api_local_port(args.instance),
        ports::api_remote_port(args.instance),
    );
    server.serve()
}

fn hil_description(args: &AutopilotArgs) -> String {
    match args.hil {
        HilTarget::Udp(None) => format!("udp 127.0.0.1:{}", ports::hil_port(args.instance)),
        HilTarget::Udp(Some(a)) => format!("udp {a}"),
        HilTarget::Tcp(a) => format!("tcp {a}"),
    }
}

impl Server {
    fn new(args: &AutopilotArgs) -> Result<Server, String> {
        let airframe = crate::cli::load_airframe(&args.airframe).map_err(|e| e.to_string())?;
        let system_id = ports::system_id(args.instance);
        let params_path =
            args.links.params.clone().unwrap_or_else(|| {
                PathBuf::from(format!("quadsitl-params-{}.toml", args.instance))
            });
        let mut store = ParamStore::for_airframe(&airframe)
            .map_err(|e| format!("{}: [params]: {e}", args.airframe))?;
        for w in params_file::load(&params_path, &mut store).map_err(|e| e.to_string())? {
            tracing::warn!(target: "autopilot::params", "{w}");
        }
        for o in &args.links.param_overrides {
            store
                .set_for_run(&o.name, o.value)
                .map_err(|e| format!("--param {}={}: {e}", o.name, o.value))?;
        }
        let gain = args.links.controller.gain(&airframe, None)?;
        let mut vehicle = Vehicle::new(&airframe, store.params().clone());
        if let Some(gain) = gain {
            vehicle.fly_lqr(gain);
        }
        vehicle.set_excitation(args.links.excite.excitation());

        let seq = || Sequencer::new(system_id, AUTOPILOT_COMPONENT_ID);
        let hil = match args.hil {
            HilTarget::Udp(to) => {
                let to = to.unwrap_or(SocketAddr::new(
                    IpAddr::V4(Ipv4Addr::LOCALHOST),
                    ports::hil_port(args.instance),
                ));
                let local = SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0);
                // Only the plant writes to this socket: connected, its sends skip the route
                // lookup.
                let link = UdpLink::bind(local, seq())
                    .and_then(|l| l.with_remote(to).connect_remote())
                    .map_err(|e| format!("HIL link: {e}"))?;
                Link::Udp(link)
            }
            HilTarget::Tcp(to) => Link::TcpClient(TcpClientLink::new(to, seq())),
        };
        let signing = match &args.links.signing_key {
            Some(hex) => {
                Some(mavlink_io::parse_key_hex(hex).map_err(|e| format!("--signing-key: {e}"))?)
            }
            None => None,
        };
        let bind = |port| SocketAddr::new(args.links.bind, port);
        let api_remote = SocketAddr::new(
            IpAddr::V4(Ipv4Addr::LOCALHOST),
            ports::api_remote_port(args.instance),
        );
        let mut links = vec![
            GcsLink::open(
                "GCS",
                bind(ports::gcs_local_port(args.instance)),
                args.links.gcs,
                seq(),
                signing,
                0,
                args.links
                    .gcs_stream_budget
                    .unwrap_or(args.links.stream_budget),
            )?,
            GcsLink::open(
                "API",
                bind(ports::api_local_port(args.instance)),
                api_remote,
                seq(),
                signing,
                1,
                args.links.stream_budget,
            )?,
        ];
        if let Some(view) = args.view_link {
            // Last, so the logs' per-link tlogs stay the GCS's and the API's.
            let local = SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0);
            let mut link =
                GcsLink::open("VIEW", local, view, seq(), signing, 2, VIEW_STREAM_BUDGET)?;
            // The view draws the motor commands and the plan (its ids); the truth comes from
            // the plant, and the rest would be built and sent for nothing.
            link.streams = crate::gcs::telemetry::Streams::only(&VIEW_STREAMS);
            links.push(link);
        }
        let log = match &args.links.log {
            Some(dir) => Some(open_logs(dir, args, &store, &airframe, &mut links)?),
            None => None,
        };
        let logged_params = (0..store.len()).filter_map(|i| store.get(i)).collect();
        let now = Instant::now();
        let unix_at_origin_us = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as u64);
        Ok(Server {
            vehicle,
            store,
            params_path,
            hil,
            lockstep: LockstepClient::new(),
            frames: FrameAssembler::default(),
            feed: Box::new(NoFeed),
            gcs: Gcs::new(system_id, links),
            wall_origin: now,
            unix_at_origin_us,
            next_heartbeat: now,
            last_heartbeat_state: None,
            next_gcs_poll: now,
            runs: FrameRuns::default(),
            hil_frames: Vec::with_capacity(16),
            log,
            truth_heard: None,
            logged_params,
        })
    }

    /// The client clock at `now`, µs.
    fn wall_us_at(&self, now: Instant) -> u64 {
        now.saturating_duration_since(self.wall_origin).as_micros() as u64
    }

    /// Both wall clocks when the client clock reads `client_us`.
    fn wall_time(&self, client_us: u64) -> WallTime {
        WallTime {
            client_us,
            unix_us: self.unix_at_origin_us.saturating_add(client_us),
        }
    }

    fn serve(&mut self) -> Result<std::convert::Infallible, String> {
        let mut said_hil_error = false;
        let mut idle = false;
        // The previous pass's clock read: what the next wait is measured from.
        let mut now = Instant::now();
        loop {
            if let Some(signal) = crate::signals::requested() {
                self.close_logs();
                // The conventional status of a process ended by a signal.
                std::process::exit(128 + signal);
            }
            let (polled, gcs_spoke) = self.wait_and_read(idle, now);
            let idle_pass = self.hil_frames.is_empty();
            if let Err(e) = polled {
                // Nothing on the wire may stop the autopilot: report once, keep serving.
                if !said_hil_error {
                    tracing::warn!(target: "autopilot::hil", "HIL link: {e} (continuing)");
                    said_hil_error = true;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            // One clock read per pass: the frames it brought are stepped at this wall time.
            now = Instant::now();
            let mut frames = std::mem::take(&mut self.hil_frames);
            for (header, msg) in frames.drain(..) {
                self.on_hil(header, msg, now);
            }
            self.hil_frames = frames;

            if now >= self.next_heartbeat {
                self.send_heartbeats();
                self.next_heartbeat = now + HEARTBEAT_PERIOD;
            }
            if gcs_spoke || idle_pass || now >= self.next_gcs_poll {
                self.poll_gcs(now);
                self.next_gcs_poll = now + GCS_POLL_PERIOD;
            }
            idle = idle_pass;
        }
    }

    /// Waits for the next frame, or for anything, and reads the HIL link into `hil_frames`;
    /// says whether a ground station's socket has something to read. While frames stream
    /// back to back and inside a burst, the wait is on the HIL socket alone (one system call
    /// a frame); after a pass that brought nothing, or between a paced run's bursts (see
    /// [`FrameRuns`]), it is on every socket at once, until one speaks, the next heartbeat or
    /// [`IDLE_WAIT`]: a wait on the HIL socket alone, whose time-out counts scheduler ticks
    /// (8 ms at least at 250 Hz), would wake between bursts for nothing.
    fn wait_and_read(
        &mut self,
        idle: bool,
        now: Instant,
    ) -> (Result<usize, mavlink_io::LinkError>, bool) {
        let mut frames = std::mem::take(&mut self.hil_frames);
        let mut take = |_from, header, msg| frames.push((header, msg));
        // Should a burst end early, the HIL wait's time-out ends the wait.
        let every_socket = idle || self.runs.between_bursts(now);
        let until_heartbeat = self.next_heartbeat.saturating_duration_since(now);
        let mut gcs_spoke = false;
        let result = match self.hil.as_udp() {
            Some(hil) if every_socket => {
                let sockets = std::iter::once(hil).chain(self.gcs.sockets());
                mavlink_io::UdpLink::wait_any(sockets, IDLE_WAIT.min(until_heartbeat)).and_then(
                    |ready| {
                        gcs_spoke = ready > 1;
                        match ready & 1 {
                            0 => Ok(0),
                            _ => self.hil.poll_one(Duration::ZERO, &mut take),
                        }
                    },
                )
            }
            _ => {
                let wait = if idle { IDLE_HIL_WAIT } else { HIL_WAIT };
                self.hil.poll_one(wait.min(until_heartbeat), &mut take)
            }
        };
        self.hil_frames = frames;
        (result, gcs_spoke)
    }

    fn on_hil(&mut self, header: MavHeader, msg: Message, now: Instant) {
        if let Message::COMMAND_ACK(ack) = msg {
            return self.relay_plant_ack(header, ack);
        }
        // The truth is for the log alone: the vehicle never sees it.
        if let Message::HIL_STATE_QUATERNION(truth) = &msg {
            if let Some(log) = &mut self.log {
                log.truth(truth);
                self.truth_heard = Some(now);
            }
            return;
        }
        let Some(frame) = self.frames.push(&msg) else {
            return;
        };
        let time_us = frame.time_us();
        match self.lockstep.on_sensor_frame(time_us) {
            SensorVerdict::New => {
                if let Some(b) = frame.battery {
                    self.vehicle.on_battery(b);
                }
                if let Some(e) = frame.esc {
                    self.vehicle.on_esc(&e);
                }
                self.runs.on_frame(now);
                let wall_us = self.wall_us_at(now);
                crate::diagnostics::set_sim_time_us(time_us);
                let out = self.vehicle.step(&frame.input, wall_us);
                let fed = AutopilotFrame {
                    input: &frame.input,
                    esc: frame.esc.as_ref(),
                    core: self.vehicle.core(),
                    vehicle: Some(&self.vehicle),
                };
                self.feed.autopilot_frame(&fed);
                if let Some(log) = &mut self.log {
                    log.autopilot_frame(&fed);
                }
                let answer = Message::HIL_ACTUATOR_CONTROLS(autopilot_edge::actuator_controls(
                    time_us,
                    out.armed,
                    &out.controls,
                ));
                let _ = self.hil.send(&answer);
                self.lockstep.store_answer(time_us, answer);
                self.after_frame(wall_us);
            }
            SensorVerdict::Repeat(answer) => {
                let _ = self.hil.send(&answer);
            }
            SensorVerdict::Pending | SensorVerdict::Stale => {}
        }
    }

    /// The plant's COMMAND_ACK: the GCS side relays it to whoever asked.
    fn relay_plant_ack(
        &mut self,
        _header: MavHeader,
        ack: mavlink_io::mavlink::dialects::common::COMMAND_ACK_DATA,
    ) {
        self.gcs.on_plant_ack(ack);
    }

    /// Carries out what the GCS side asked for: messages to the plant, the parameters
    /// persisted.
    fn apply(&mut self, effects: Effects) {
        for msg in &effects.to_plant {
            let _ = self.hil.send(msg);
        }
        if effects.params_changed {
            self.save_params();
            self.log_param_changes();
        }
    }

    /// Each parameter whose value differs from the one last logged, as a changed parameter.
    fn log_param_changes(&mut self) {
        let Some(log) = &mut self.log else { return };
        let time_us = self.vehicle.time_us();
        for (i, logged) in self.logged_params.iter_mut().enumerate() {
            let (Some(info), Some(v)) = (self.store.info(i), self.store.get(i)) else {
                continue;
            };
            if v != *logged {
                *logged = v;
                log.param_changed(time_us, info.name, info.ty, v);
            }
        }
    }

    /// Closes the ULog (its writer thread drains and flushes) and says what it holds.
    fn close_logs(&mut self) {
        // The links' tlogs are written through buffers that only dropping them flushes, and
        // the process exits without dropping anything.
        self.gcs.stop_recording();
        let Some(log) = self.log.take() else { return };
        let path = log.path().display().to_string();
        match log.close() {
            Ok(s) => tracing::info!(
                target: "autopilot::log",
                "{path}: {} records written, {} dropped",
                s.written,
                s.dropped
            ),
            Err(e) => tracing::error!(target: "autopilot::log", "{e}"),
        }
    }

    fn send_heartbeats(&mut self) {
        let status = self.vehicle.status();
        let hb = crate::gcs::messages::heartbeat(&status);
        self.gcs.broadcast(&hb);
        // The plant learns its partner from the autopilot's first datagram, a HEARTBEAT: the
        // same one the ground stations get.
        let _ = self.hil.send(&hb);
        // A log wants the plant's truth; asked again until it comes (a restarted plant
        // forgets).
        let quiet = self
            .truth_heard
            .is_none_or(|t| t.elapsed() > 2 * HEARTBEAT_PERIOD);
        if self.log.is_some() && quiet {
            let _ = self.hil.send(&truth_request(self.gcs.system_id()));
        }
    }

    /// After every stepped frame (`wall_us`: the client clock): streams due, events, notices.
    fn after_frame(&mut self, wall_us: u64) {
        let status = self.vehicle.status();
        // A mode or arming change is heard at once, not at the next 1 Hz heartbeat (MAVSDK
        // reads the mode from HEARTBEAT only).
        let state = (status.mode, status.armed, status.system_state);
        if self.last_heartbeat_state != Some(state) {
            self.last_heartbeat_state = Some(state);
            self.send_heartbeats();
        }
        let events = self.vehicle.take_nav_events();
        if let Some(log) = &mut self.log {
            log.nav_events(status.time_us, &events, &status.mission);
        }
        self.gcs
            .after_frame(&status, &events, self.wall_time(wall_us));
        self.flush_notices();
    }

    /// STATUSTEXT for every notice the vehicle raised (also between frames, e.g. a refused
    /// command while the simulation holds).
    fn flush_notices(&mut self) {
        for notice in self.vehicle.take_notices() {
            use autopilot::commander::Severity::*;
            match notice.severity {
                Emergency | Critical => {
                    tracing::error!(target: "autopilot::notice", "{}", notice.text)
                }
                Warning => tracing::warn!(target: "autopilot::notice", "{}", notice.text),
                Notice | Info => tracing::info!(target: "autopilot::notice", "{}", notice.text),
            }
            self.gcs.notice(&notice);
        }
    }

    /// What the ground stations sent since the last poll, answered (`now`: this pass's
    /// clock read).
    fn poll_gcs(&mut self, now: Instant) {
        let at = self.wall_time(self.wall_us_at(now));
        let effects = self.gcs.poll(&mut self.vehicle, &mut self.store, at);
        self.apply(effects);
        self.flush_notices();
    }

    /// Persists the parameters after a change; a failure is said, not fatal.
    fn save_params(&mut self) {
        if let Err(e) = params_file::save(&self.params_path, &self.store) {
            tracing::warn!(target: "autopilot::params", "{e}");
        }
    }
}

/// SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION at the log's truth rate, to the plant.
fn truth_request(system_id: u8) -> Message {
    use mavlink_io::mavlink::MessageData;
    use mavlink_io::mavlink::dialects::common::{
        COMMAND_LONG_DATA, HIL_STATE_QUATERNION_DATA, MavCmd,
    };
    Message::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: system_id,
        target_component: crate::plant_server::PLANT_COMPONENT_ID,
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        confirmation: 0,
        param1: HIL_STATE_QUATERNION_DATA::ID as f32,
        param2: crate::flight_log::TRUTH_INTERVAL_US as f32,
        param3: 0.0,
        param4: 0.0,
        param5: 0.0,
        param6: 0.0,
        param7: 0.0,
    })
}

/// Opens `--log DIR`'s files: the ULog, and a `.tlog` recorder on each link.
fn open_logs(
    dir: &std::path::Path,
    args: &AutopilotArgs,
    store: &ParamStore,
    airframe: &airframe::Airframe,
    links: &mut [GcsLink],
) -> Result<FlightLog, String> {
    let unix_s = crate::flight_log::files::unix_now_s();
    let files = LogFiles::create_in(dir, args.instance, unix_s)?;
    for (link, (name, path)) in links.iter_mut().zip(&files.tlogs) {
        debug_assert_eq!(link.name.to_lowercase(), *name);
        link.set_tap(Some(Box::new(TlogTap::create(path)?)));
    }
    let mut log = FlightLog::create(
        &files.ulog,
        &LogStart {
            system_id: ports::system_id(args.instance),
            airframe_name: &airframe.name,
            rotor_count: airframe.rotors.len(),
            params: store,
            unix_us: unix_s * 1_000_000,
            start_us: 0,
        },
    )?;
    if args.links.excite.excite.is_some() {
        log.log_for_identification();
    }
    tracing::info!(target: "autopilot::log", "logging to {}", files.ulog.display());
    Ok(log)
}
