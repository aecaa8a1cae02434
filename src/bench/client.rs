//! The bench's ground station: a small MAVLink client on the autopilot's API link that flies
//! takeoff → hold → land the way a MAVSDK script does, while it drains the GCS link too, so
//! both links carry their default telemetry and are really received.
//!
//! The client only listens and answers; the plant runs at `--speed max` and never waits for
//! it (the autopilot's telemetry sends never block). Simulated time is what the telemetry's
//! `time_boot_ms` says.
//!
//! At `--speed max` the autopilot thins each link's default streams to a wall-clock budget
//! (at 120 × real time EXTENDED_SYS_STATE comes about every five simulated seconds), so
//! while the flight waits on the landed state and the height after takeoff the client asks
//! for EXTENDED_SYS_STATE and GLOBAL_POSITION_INT with REQUEST_MESSAGE every few
//! milliseconds, as a script that cannot wait would (replies are outside the budget). The disarm needs no asking: a
//! HEARTBEAT goes out on every arming change.

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};

use mavlink_io::Message;
use mavlink_io::mavlink::MessageData;
use mavlink_io::mavlink::dialects::common::{
    EXTENDED_SYS_STATE_DATA, GLOBAL_POSITION_INT_DATA, MavCmd, MavLandedState, MavModeFlag,
    MavResult, MavSysStatusSensor,
};

use crate::mavlink_client::{self, CommandRetry, Connection};
use crate::ports;

/// Longest wait on the API socket per loop; the stream is dense, so it rarely waits at all.
const POLL_WAIT: Duration = Duration::from_millis(5);
/// How often the children are checked for life.
const SUPERVISE_PERIOD: Duration = Duration::from_millis(100);
/// Height above home that counts as airborne, m (MIS_TAKEOFF_ALT is 2.5 m).
pub const AIRBORNE_M: f64 = 2.0;
/// While the flight waits on a thinned stream's message, it is requested this often.
const REQUEST_PERIOD: Duration = Duration::from_millis(5);

/// The client's two sockets: its connection to the vehicle's API link, and a sink that
/// drains the GCS link's stream.
pub struct Endpoints {
    api: Connection,
    gcs: UdpSocket,
    gcs_buf: Box<[u8]>,
}

impl Endpoints {
    /// Binds the API stream's remote port of `instance` (where the autopilot streams before a
    /// client writes) and a free port for the GCS stream, returned for `--gcs`.
    pub fn bind(instance: u16) -> Result<(Endpoints, SocketAddr), String> {
        let local = |port| SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port));
        let api = Connection::open(
            local(ports::api_remote_port(instance)),
            local(ports::api_local_port(instance)),
            ports::system_id(instance),
        )
        .map_err(|e| format!("the API client port: {e}"))?;
        let gcs = UdpSocket::bind(local(0)).map_err(|e| format!("the GCS sink: {e}"))?;
        gcs.set_nonblocking(true)
            .map_err(|e| format!("the GCS sink: {e}"))?;
        let gcs_addr = gcs.local_addr().map_err(|e| format!("the GCS sink: {e}"))?;
        let ends = Endpoints {
            api,
            gcs,
            gcs_buf: vec![0; 65_536].into_boxed_slice(),
        };
        Ok((ends, gcs_addr))
    }

    /// Reads whatever waits on the GCS socket; returns the messages (a datagram may carry
    /// several).
    fn drain_gcs(&mut self) -> u64 {
        let mut n = 0;
        let mut stats = mavlink_io::RxStats::default();
        while let Ok((len, _)) = self.gcs.recv_from(&mut self.gcs_buf) {
            mavlink_io::decode_datagram(&self.gcs_buf[..len], &mut stats, &mut |_, _| n += 1);
        }
        n
    }
}

/// What the flight needs from whoever runs the processes being measured.
pub trait Processes {
    /// An error naming the process, when one has exited.
    fn check_alive(&mut self) -> Result<(), String>;
    /// CPU seconds each measured process has used so far (plant, autopilot).
    fn cpu_s(&self) -> Result<[f64; 2], String>;
}

/// One instant of the flight as the client saw it.
#[derive(Debug, Clone, Copy)]
pub struct Mark {
    pub wall: Instant,
    /// The latest `time_boot_ms` received.
    pub sim_ms: u32,
    /// CPU seconds of each process then.
    pub cpu_s: [f64; 2],
    /// CPU seconds of this process then: the client and the children's launcher.
    pub bench_cpu_s: f64,
    /// Messages received by then on the API link and the GCS link.
    pub messages: [u64; 2],
}

/// The measured window of a flight: from the first telemetry to the HEARTBEAT that shows
/// the vehicle disarmed after landing.
#[derive(Debug, Clone, Copy)]
pub struct Flown {
    pub start: Mark,
    pub end: Mark,
}

/// What the client waits for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Heartbeat,
    Prearm,
    Arm,
    Takeoff,
    Climb,
    Hold { until_ms: u32 },
    Land,
    Descend,
    Done,
}

impl Phase {
    /// What the flight is waiting for, for a time-out's message.
    fn waiting_for(&self) -> &'static str {
        match self {
            Phase::Heartbeat => "a HEARTBEAT",
            Phase::Prearm => "SYS_STATUS with the PREARM_CHECK health bit",
            Phase::Arm => "COMMAND_ACK ACCEPTED to the arm command",
            Phase::Takeoff => "COMMAND_ACK ACCEPTED to NAV_TAKEOFF",
            Phase::Climb => "landed state IN_AIR at 2 m above home",
            Phase::Hold { .. } => "the end of the hold (simulated time)",
            Phase::Land => "COMMAND_ACK ACCEPTED to NAV_LAND",
            Phase::Descend => "a HEARTBEAT showing the vehicle disarmed after landing",
            Phase::Done => "nothing",
        }
    }
}

/// The latest of everything the client reads from the vehicle.
#[derive(Debug, Default)]
struct Seen {
    /// SAFETY_ARMED of the latest HEARTBEAT (`None`: none since the last reset).
    armed: Option<bool>,
    prearm: bool,
    landed: Option<MavLandedState>,
    relative_alt_m: Option<f64>,
    sim_ms: Option<u32>,
    /// COMMAND_ACKs addressed to the client since the last look (REQUEST_MESSAGE's aside).
    acks: Vec<(MavCmd, MavResult)>,
    api_messages: u64,
    gcs_messages: u64,
}

impl Seen {
    /// The state as last seen, for an error message.
    fn summary(&self) -> String {
        let opt = |v: Option<String>| v.unwrap_or_else(|| "none".into());
        format!(
            "time_boot_ms {}, armed {}, landed state {}, relative_alt {} m, {} API messages",
            opt(self.sim_ms.map(|t| t.to_string())),
            opt(self.armed.map(|a| a.to_string())),
            opt(self.landed.map(|l| format!("{l:?}"))),
            opt(self.relative_alt_m.map(|h| format!("{h:.2}"))),
            self.api_messages
        )
    }

    /// A message from the vehicle (the connection hands over no other).
    fn on_message(&mut self, msg: &Message) {
        self.api_messages += 1;
        let time_ms = match msg {
            Message::HEARTBEAT(h) => {
                self.armed = Some(
                    h.base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                );
                None
            }
            Message::SYS_STATUS(s) => {
                self.prearm = s
                    .onboard_control_sensors_health
                    .contains(MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK);
                None
            }
            Message::EXTENDED_SYS_STATE(s) => {
                self.landed = Some(s.landed_state);
                None
            }
            Message::COMMAND_ACK(a)
                if mavlink_client::answers_us(a)
                    && a.command != MavCmd::MAV_CMD_REQUEST_MESSAGE =>
            {
                self.acks.push((a.command, a.result));
                None
            }
            Message::GLOBAL_POSITION_INT(g) => {
                self.relative_alt_m = Some(mavlink_io::units::m_from_mm(g.relative_alt));
                Some(g.time_boot_ms)
            }
            Message::SYSTEM_TIME(t) => Some(t.time_boot_ms),
            Message::ATTITUDE(a) => Some(a.time_boot_ms),
            Message::LOCAL_POSITION_NED(l) => Some(l.time_boot_ms),
            _ => None,
        };
        if let Some(t) = time_ms {
            self.sim_ms = Some(self.sim_ms.map_or(t, |s| s.max(t)));
        }
    }
}

/// The client flying one flight.
struct Client<'a> {
    ends: &'a mut Endpoints,
    seen: Seen,
    phase: Phase,
    hold_ms: u32,
    /// The command of the current phase, once it has been sent.
    retry: Option<CommandRetry>,
    /// When the message the current phase waits on is requested next.
    next_request: Instant,
    start: Option<Mark>,
    end: Option<Mark>,
}

/// Flies takeoff → hold `hold_s` simulated seconds → land, until the vehicle disarms itself
/// (COM_DISARM_LAND), against the autopilot behind `ends`, by `deadline` (wall clock).
pub fn fly(
    ends: &mut Endpoints,
    procs: &mut dyn Processes,
    hold_s: f64,
    deadline: Instant,
) -> Result<Flown, String> {
    let mut c = Client {
        ends,
        seen: Seen::default(),
        phase: Phase::Heartbeat,
        hold_ms: (hold_s * 1000.0).round() as u32,
        retry: None,
        next_request: Instant::now(),
        start: None,
        end: None,
    };
    let mut next_supervise = Instant::now();
    while c.phase != Phase::Done {
        let now = Instant::now();
        if now >= deadline {
            return Err(format!(
                "the flight did not complete in time (waiting for {}; last seen: {})",
                c.phase.waiting_for(),
                c.seen.summary()
            ));
        }
        if now >= next_supervise {
            procs.check_alive()?;
            next_supervise = now + SUPERVISE_PERIOD;
        }
        c.ends
            .api
            .heartbeat_if_due(now)
            .map_err(|e| format!("the API link: {e}"))?;
        c.receive()?;
        if c.start.is_none() && c.seen.sim_ms.is_some() {
            c.start = Some(c.mark(procs)?);
        }
        c.advance(procs)?;
        c.request_thinned()?;
    }
    match (c.start, c.end) {
        (Some(start), Some(end)) => Ok(Flown { start, end }),
        _ => Err("internal: the flight ended without its window".into()),
    }
}

impl Client<'_> {
    fn receive(&mut self) -> Result<(), String> {
        let Client { ends, seen, .. } = self;
        ends.api
            .poll(POLL_WAIT, &mut |_header, msg| seen.on_message(msg))
            .map_err(|e| format!("the API link: {e}"))?;
        seen.gcs_messages += ends.drain_gcs();
        Ok(())
    }

    fn send(&mut self, msg: &Message) -> Result<(), String> {
        self.ends
            .api
            .send(msg)
            .map_err(|e| format!("the API link: {e}"))
    }

    fn mark(&self, procs: &dyn Processes) -> Result<Mark, String> {
        Ok(Mark {
            wall: Instant::now(),
            sim_ms: self.seen.sim_ms.unwrap_or(0),
            cpu_s: procs.cpu_s()?,
            bench_cpu_s: super::cpu::self_cpu_s(),
            messages: [self.seen.api_messages, self.seen.gcs_messages],
        })
    }

    /// Moves to the next phase when what the current one waits for has come.
    fn advance(&mut self, procs: &dyn Processes) -> Result<(), String> {
        let seen = &self.seen;
        let next = match self.phase {
            Phase::Heartbeat => seen.armed.is_some().then_some(Phase::Prearm),
            Phase::Prearm => seen.prearm.then_some(Phase::Arm),
            Phase::Arm => self
                .command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM_PARAMS)?
                .then_some(Phase::Takeoff),
            // All NaN: MIS_TAKEOFF_ALT above the present position, as MAVSDK sends it.
            Phase::Takeoff => self
                .command(MavCmd::MAV_CMD_NAV_TAKEOFF, [f32::NAN; 7])?
                .then_some(Phase::Climb),
            Phase::Climb => {
                let airborne = seen.landed == Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)
                    && seen.relative_alt_m.is_some_and(|h| h >= AIRBORNE_M);
                match seen.sim_ms {
                    Some(now_ms) if airborne => Some(Phase::Hold {
                        until_ms: now_ms.saturating_add(self.hold_ms),
                    }),
                    _ => None,
                }
            }
            Phase::Hold { until_ms } => seen
                .sim_ms
                .is_some_and(|t| t >= until_ms)
                .then_some(Phase::Land),
            Phase::Land => {
                let params = [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN];
                self.command(MavCmd::MAV_CMD_NAV_LAND, params)?.then(|| {
                    // Only heartbeats sent after the landing began count from here on.
                    self.seen.armed = None;
                    Phase::Descend
                })
            }
            Phase::Descend => {
                if seen.armed == Some(false) {
                    self.end = Some(self.mark(procs)?);
                    Some(Phase::Done)
                } else {
                    None
                }
            }
            Phase::Done => None,
        };
        if let Some(p) = next {
            self.phase = p;
            self.retry = None;
        }
        Ok(())
    }

    /// Asks for the messages the current phase waits on, when they are due again.
    fn request_thinned(&mut self) -> Result<(), String> {
        let ids: &[u32] = match self.phase {
            Phase::Climb => &[EXTENDED_SYS_STATE_DATA::ID, GLOBAL_POSITION_INT_DATA::ID],
            _ => return Ok(()),
        };
        let now = Instant::now();
        if now < self.next_request {
            return Ok(());
        }
        for &id in ids {
            self.ends
                .api
                .request_message(id)
                .map_err(|e| format!("the API link: {e}"))?;
        }
        self.next_request = now + REQUEST_PERIOD;
        Ok(())
    }

    /// Sends `command` when due and reads its answers: `true` once ACCEPTED; sent again after
    /// TEMPORARILY_REJECTED or no answer ([`CommandRetry`]); any other result is an error.
    fn command(&mut self, command: MavCmd, params: [f32; 7]) -> Result<bool, String> {
        let now = Instant::now();
        let retry = self
            .retry
            .get_or_insert_with(|| CommandRetry::new(command, params));
        for (cmd, result) in std::mem::take(&mut self.seen.acks) {
            if cmd != command {
                continue;
            }
            match retry.on_answer(result, now) {
                Some(MavResult::MAV_RESULT_ACCEPTED) => return Ok(true),
                Some(other) => return Err(format!("{command:?} was answered {other:?}")),
                None => {}
            }
        }
        if retry.due(now) {
            let msg = self.ends.api.command_long(command, params);
            self.send(&msg)?;
        }
        Ok(false)
    }
}

/// COMPONENT_ARM_DISARM's parameters: arm (1) without force.
const ARM_PARAMS: [f32; 7] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
