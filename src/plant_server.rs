//! `quadsitl plant`: the plant process. Serves the HIL link on 127.0.0.1:4560+I (UDP, or TCP
//! with `--tcp`) in lockstep per SPEC §3: one sensor frame out, exactly one matching actuator
//! answer in, then the plant advances one frame. The start is the one PX4's simulators give:
//! simulated time starts one frame period above 0 (nothing integrated in between), and until
//! the autopilot's first answer the plant runs free at real time (slower if `--speed` asks)
//! with zero commands, since PX4 answers only once its modules run on advancing time. Over UDP the 20 ms resend keeps a lost datagram
//! from wedging the loop without integrating any frame twice; over TCP, which loses nothing,
//! there is no resend, so the peer never sees a timestamp twice.

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::time::{Duration, Instant};

use mavlink_io::mavlink::MavHeader;
use mavlink_io::mavlink::MessageData;
use mavlink_io::mavlink::dialects::common::{
    COMMAND_ACK_DATA, COMMAND_LONG_DATA, ESC_STATUS_DATA, HIL_STATE_QUATERNION_DATA, MavCmd,
    MavMessage, MavResult,
};
use mavlink_io::{AnswerVerdict, Link, LockstepServer, Sequencer, TcpServerLink, UdpLink};
use sim_plant::Plant;

use crate::cli::Speed;
use crate::feed::{FrameSink, NoFeed, PlantFrame};
use crate::pacing::Pace;
use crate::plant_edge::{self, FrameBuilder};

/// The plant's MAVLink component id on the HIL link (the autopilot ignores it).
pub(crate) const PLANT_COMPONENT_ID: u8 = 51;
/// Wall-clock silence after which the latest frame is sent again.
const RESEND_AFTER: Duration = Duration::from_millis(20);
/// A new peer's HEARTBEAT takes over the pairing once the old autopilot was silent this long.
const PARTNER_TIMEOUT: Duration = Duration::from_secs(1);
/// HIL_STATE_QUATERNION rate when SET_MESSAGE_INTERVAL asks for "the default" (0).
const DEFAULT_TRUTH_INTERVAL_US: u64 = 20_000;
/// At most this many peers may stream ground truth at once.
const MAX_TRUTH_STREAMS: usize = 8;

/// How the plant process runs.
pub struct ServeOptions {
    pub instance: u16,
    pub tcp: bool,
    pub speed: Speed,
    /// HIL_SENSOR period, µs.
    pub frame_period_us: u64,
}

/// A peer asking for ground truth.
struct TruthStream {
    peer: SocketAddr,
    /// HIL_STATE_QUATERNION's or ESC_STATUS's id.
    msg_id: u32,
    interval_us: u64,
    next_us: u64,
}

struct Server {
    link: Link,
    plant: Plant,
    opts: ServeOptions,
    lockstep: LockstepServer,
    partner: Option<SocketAddr>,
    partner_heard: Instant,
    truth_streams: Vec<TruthStream>,
    /// The wall clock frames are paced against (`--speed N`, and the free run): from the
    /// first frame, then from the first answer; in bursts once in lockstep.
    pace: Pace,
    /// Sending frames at real time until the autopilot's first answer.
    free_running: bool,
    pending: Vec<(SocketAddr, MavHeader, MavMessage)>,
    said_silent: bool,
    said_link_error: bool,
    frames: FrameBuilder,
    /// The latest published frame's messages, sent again verbatim on a resend.
    frame: Vec<MavMessage>,
    /// Fed each published frame (logs and views attach here).
    feed: Box<dyn FrameSink>,
}

/// Run the plant process until it is killed.
pub fn serve(mut plant: Plant, opts: ServeOptions) -> Result<std::convert::Infallible, String> {
    // A stop asked for (the launcher's SIGTERM, Ctrl-C) reports the pacing before the exit.
    crate::signals::install().map_err(|e| format!("cannot handle SIGINT/SIGTERM: {e}"))?;
    crate::signals::install_window().map_err(|e| format!("cannot handle SIGUSR1: {e}"))?;
    let port = crate::ports::hil_port(opts.instance);
    let addr = SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port));
    let seq = Sequencer::new(crate::ports::system_id(opts.instance), PLANT_COMPONENT_ID);
    let link = if opts.tcp {
        Link::TcpServer(TcpServerLink::bind(addr, seq).map_err(|e| format!("tcp {addr}: {e}"))?)
    } else {
        Link::Udp(UdpLink::bind(addr, seq).map_err(|e| format!("udp {addr}: {e}"))?)
    };
    tracing::info!(
        target: "plant",
        "{} on {} {addr}, waiting for an autopilot (it runs free at real time from its first heartbeat until its first answer, then in lockstep)",
        plant.airframe().name,
        if opts.tcp { "tcp" } else { "udp" }
    );
    log_scheduled_faults(&mut plant);
    let mut server = Server {
        link,
        plant,
        opts,
        lockstep: LockstepServer::new(),
        partner: None,
        partner_heard: Instant::now(),
        truth_streams: Vec::new(),
        pace: Pace::default(),
        free_running: false,
        pending: Vec::with_capacity(16),
        said_silent: false,
        said_link_error: false,
        frames: FrameBuilder::default(),
        frame: Vec::with_capacity(4),
        feed: Box::new(NoFeed),
    };
    server.run()
}

impl Server {
    fn run(&mut self) -> ! {
        loop {
            if let Some(signal) = crate::signals::requested() {
                self.report_pacing();
                // The conventional status of a process ended by a signal.
                std::process::exit(128 + signal);
            }
            if crate::signals::window_started() {
                self.pace.clear_lags();
            }
            // A pacing wait is on the wall clock and ends on time; a wait for the answer
            // ends when it comes (one system call a frame).
            let (timeout, paced) = match (self.partner, self.lockstep.latest()) {
                (Some(_), None) => (Duration::ZERO, false),
                (Some(_), Some(_)) if self.lockstep.can_advance() || self.free_running => {
                    (self.pace_wait(), true)
                }
                (Some(_), Some(_)) => (RESEND_AFTER, false),
                (None, _) => (Duration::from_millis(100), false),
            };
            let mut pending = std::mem::take(&mut self.pending);
            let mut take = |from, header, msg| pending.push((from, header, msg));
            let polled = if paced {
                self.link.poll_one_on_time(timeout, &mut take)
            } else {
                self.link.poll_one(timeout, &mut take)
            };
            if let Err(e) = polled {
                // Nothing on the wire may stop the plant: report once and keep serving.
                if !self.said_link_error {
                    tracing::warn!(target: "plant::hil", "HIL link: {e} (continuing)");
                    self.said_link_error = true;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            // One clock read per pass (at `--speed max` the only one).
            let now = Instant::now();
            for (from, header, msg) in pending.drain(..) {
                self.handle(from, header, msg, now);
            }
            self.pending = pending;

            match self.lockstep.latest() {
                None if self.partner.is_some() => {
                    // Time starts above 0 (PX4 rejects a sample stamped 0).
                    self.plant.start_clock_at(self.opts.frame_period_us);
                    log_scheduled_faults(&mut self.plant);
                    self.pace.restart(now, self.plant.time_us());
                    self.free_running = true;
                    self.publish(now);
                }
                Some(_) if self.lockstep.can_advance() && self.pace_wait().is_zero() => {
                    self.advance_frame();
                    self.publish(now);
                }
                Some(_) if self.lockstep.can_advance() => {}
                Some(_) if self.free_running && self.pace_wait().is_zero() => {
                    self.advance_frame();
                    self.publish(now);
                }
                // Running free: the next frame is not due yet, and nothing is resent.
                Some(_) if self.free_running => {}
                // TCP loses nothing: the frame is never sent twice.
                Some(_) if self.opts.tcp => self.watch_silence(now),
                Some(_) if self.lockstep.should_resend(now) => {
                    self.resend(now);
                    self.watch_silence(now);
                }
                _ => {}
            }
        }
    }

    /// Time left before the next frame is due: under `--speed N` (in bursts, see
    /// [`crate::pacing`]), and while running free at real time or slower (`--speed` below
    /// 1), frame by frame, never faster. Zero in lockstep at `max`, where the clock is not
    /// read.
    fn pace_wait(&self) -> Duration {
        let Some(factor) = self.pace_factor() else {
            return Duration::ZERO;
        };
        let next_us = self.plant.time_us() + self.opts.frame_period_us;
        self.pace
            .wait(next_us, factor, !self.free_running, Instant::now())
    }

    /// The factor frames are paced at now: `None` in lockstep at `max`.
    fn pace_factor(&self) -> Option<f64> {
        match (self.opts.speed, self.free_running) {
            (Speed::Max, false) => None,
            (Speed::Max, true) => Some(1.0),
            (Speed::Factor(f), true) => Some(f.min(1.0)),
            (Speed::Factor(f), false) => Some(f),
        }
    }

    /// The frames' wall-clock lags, when they were paced in lockstep (`--speed N`).
    fn report_pacing(&self) {
        let lags = self.pace.lags();
        if lags.count() == 0 {
            return;
        }
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        tracing::info!(
            target: "plant::pace",
            "{} frames paced; wall-clock lag p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
            lags.count(),
            ms(lags.quantile(0.5)),
            ms(lags.quantile(0.99)),
            ms(lags.max())
        );
    }

    /// Say once that the paired autopilot has gone silent.
    fn watch_silence(&mut self, now: Instant) {
        if now.duration_since(self.partner_heard) > PARTNER_TIMEOUT && !self.said_silent {
            tracing::warn!(target: "plant::hil", "the autopilot went silent; holding the simulation");
            self.said_silent = true;
        }
    }

    fn handle(&mut self, from: SocketAddr, header: MavHeader, msg: MavMessage, now: Instant) {
        match msg {
            MavMessage::HEARTBEAT(_) => self.on_heartbeat(from, now),
            MavMessage::HIL_ACTUATOR_CONTROLS(m) if Some(from) == self.partner => {
                self.partner_heard = now;
                self.said_silent = false;
                let verdict = self.lockstep.on_answer(m.time_usec);
                if verdict == AnswerVerdict::Accepted {
                    self.plant.command(plant_edge::rotor_command(&m));
                }
                // The first answer ends the free run, even one to a frame the free run has
                // passed since (a peer slower than a frame period): the plant then waits for
                // the answer to its latest frame, and paces from here.
                let free_run_from = self.pace.origin_us().filter(|_| self.free_running);
                let latest = self.lockstep.latest().unwrap_or(0);
                if free_run_from.is_some_and(|t0| (t0..=latest).contains(&m.time_usec)) {
                    self.free_running = false;
                    self.pace.restart(now, self.plant.time_us());
                    self.pace.clear_lags();
                }
            }
            MavMessage::COMMAND_LONG(c) => self.on_command(from, header, &c),
            _ => {}
        }
    }

    fn on_heartbeat(&mut self, from: SocketAddr, now: Instant) {
        match self.partner {
            Some(p) if p == from => self.partner_heard = now,
            Some(_) if now.duration_since(self.partner_heard) < PARTNER_TIMEOUT => {}
            _ => {
                tracing::info!(target: "plant::hil", "paired with the autopilot at {from}");
                self.partner = Some(from);
                self.partner_heard = now;
                self.said_silent = false;
                if self.lockstep.latest().is_some() {
                    // A restarted autopilot gets the pending frame at once.
                    self.resend(now);
                }
            }
        }
    }

    fn on_command(&mut self, from: SocketAddr, header: MavHeader, c: &COMMAND_LONG_DATA) {
        let result = match c.command {
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                self.set_truth_interval(from, c.param1, c.param2)
            }
            MavCmd::MAV_CMD_INJECT_FAILURE => self.inject_failure(c),
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        };
        let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command: c.command,
            result,
            progress: 0,
            result_param2: 0,
            target_system: header.system_id as u8,
            target_component: header.component_id,
        });
        let _ = self.link.send_to(from, &ack);
    }

    fn inject_failure(&mut self, c: &COMMAND_LONG_DATA) -> MavResult {
        let airframe = self.plant.airframe();
        let faults = match plant_edge::inject_failure(airframe, c.param1, c.param2, c.param3) {
            Ok(faults) => faults,
            Err(refusal) => return refusal,
        };
        // Each was checked against the airframe: none is refused here.
        let mut result = MavResult::MAV_RESULT_ACCEPTED;
        for fault in faults {
            match self.plant.apply_fault(fault) {
                Ok(()) => log_fault(self.plant.time_us(), &fault, ""),
                Err(_) => result = MavResult::MAV_RESULT_DENIED,
            }
        }
        result
    }

    fn set_truth_interval(&mut self, peer: SocketAddr, id: f32, interval: f32) -> MavResult {
        let msg_id = match id {
            x if x == HIL_STATE_QUATERNION_DATA::ID as f32 => HIL_STATE_QUATERNION_DATA::ID,
            x if x == ESC_STATUS_DATA::ID as f32 && self.plant.airframe().rotor.esc_telemetry => {
                ESC_STATUS_DATA::ID
            }
            _ => return MavResult::MAV_RESULT_UNSUPPORTED,
        };
        if !interval.is_finite() {
            return MavResult::MAV_RESULT_DENIED;
        }
        self.truth_streams
            .retain(|s| !(s.peer == peer && s.msg_id == msg_id));
        if interval < 0.0 {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        if self.truth_streams.len() >= MAX_TRUTH_STREAMS {
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        let interval_us = if interval == 0.0 {
            DEFAULT_TRUTH_INTERVAL_US
        } else {
            (interval as u64).max(1)
        };
        self.truth_streams.push(TruthStream {
            peer,
            msg_id,
            interval_us,
            next_us: self.plant.time_us(),
        });
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Integrate one frame period (the answer to the latest frame has arrived).
    fn advance_frame(&mut self) {
        let target = self.plant.time_us() + self.opts.frame_period_us;
        self.plant.advance_to(target);
        log_scheduled_faults(&mut self.plant);
    }

    /// Sample and send the frame for the present simulated time, as one datagram: one
    /// wake-up of the autopilot per frame instead of one per message.
    fn publish(&mut self, now: Instant) {
        let Some(partner) = self.partner else { return };
        let sensors = self.frames.build(&mut self.plant, &mut self.frame);
        let time_us = sensors.time_us;
        // The paired autopilot's own truth streams (it logs them) ride in the frame's
        // datagram, after the frame's messages: no wake-up of their own.
        self.send_truth(time_us, Some(partner));
        let _ = self.link.send_batch_to(partner, &self.frame);
        self.feed.plant_frame(&PlantFrame {
            plant: &self.plant,
            sensors: &sensors,
        });
        self.lockstep.publish(time_us, now);
        if let (Some(factor), false) = (self.pace_factor(), self.free_running) {
            let period_us = self.opts.frame_period_us;
            self.pace.on_publish(time_us, period_us, factor, now);
        }
        self.send_truth(time_us, None);
    }

    fn resend(&mut self, now: Instant) {
        let Some(partner) = self.partner else { return };
        if !self.frame.is_empty() {
            let _ = self.link.send_batch_to(partner, &self.frame);
            self.lockstep.mark_sent(now);
        }
    }

    /// The truth streams due at `time_us`: with `into_frame`, only the paired autopilot's,
    /// appended to the frame about to go out; without, every other peer's, each sent now.
    fn send_truth(&mut self, time_us: u64, into_frame: Option<SocketAddr>) {
        if self.truth_streams.iter().all(|s| s.next_us > time_us) {
            return;
        }
        let mut state = None;
        let mut escs = Vec::new();
        for s in &mut self.truth_streams {
            let partners = Some(s.peer) == self.partner;
            if s.next_us > time_us || partners != into_frame.is_some() {
                continue;
            }
            if s.msg_id == ESC_STATUS_DATA::ID {
                if escs.is_empty() {
                    plant_edge::esc_status(&self.plant, time_us, &mut escs);
                }
                if into_frame.is_some() {
                    self.frame.extend(escs.iter().cloned());
                } else {
                    let _ = self.link.send_batch_to(s.peer, &escs);
                }
            } else {
                let msg = state.get_or_insert_with(|| {
                    MavMessage::HIL_STATE_QUATERNION(plant_edge::hil_state_quaternion(
                        &self.plant.truth(),
                    ))
                });
                if into_frame.is_some() {
                    self.frame.push(msg.clone());
                } else {
                    let _ = self.link.send_to(s.peer, msg);
                }
            }
            s.next_us = time_us + s.interval_us - (time_us - s.next_us) % s.interval_us;
        }
    }
}

/// One line per fault change, as it takes effect in simulated time.
fn log_fault(time_us: u64, fault: &sim_plant::faults::Fault, how: &str) {
    tracing::info!(
        target: "plant::fault",
        "fault applied at t = {:.3} s: {fault:?}{how}",
        time_us as f64 * 1e-6
    );
}

/// Log what the fault schedule changed since the last call.
fn log_scheduled_faults(plant: &mut Plant) {
    for fired in plant.take_fired_faults() {
        match fired.result {
            Ok(()) => log_fault(fired.time_us, &fired.fault, " (scheduled)"),
            Err(e) => tracing::warn!(
                target: "plant::fault",
                "scheduled fault refused at t = {:.3} s: {:?}: {e}",
                fired.time_us as f64 * 1e-6,
                fired.fault
            ),
        }
    }
}
