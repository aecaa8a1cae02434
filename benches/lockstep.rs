//! One lockstep frame between two processes over loopback: the real plant process on one
//! side, this benchmark acting as the autopilot on the other (SPEC §3). A round trip is
//! "send the answer to the latest HIL_SENSOR → receive the next HIL_SENSOR", i.e. the wall
//! time the HIL link adds to every frame at `--speed max`.
//!
//! The vehicle hovers 10 m up for every timed frame: the bench holds the height with one
//! collective command, so the plant's frames are those of a flight, not of a vehicle on its
//! gear (ground contact costs the plant more). The bench panics if fewer than 99 % of the
//! timed frames were hovering.
//!
//! Criterion's estimate is mean-based; the target is stated as a median (< 30 µs), so a
//! separate loop of individually timed round trips prints the median, p90 and p99 too.

use std::hint::black_box;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use mavlink_io::hil::SensorGroup;
use mavlink_io::mavlink::dialects::common::{
    HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_SENSOR_DATA, HilActuatorControlsFlags,
    MavAutopilot, MavMessage, MavModeFlag, MavState, MavType,
};
use mavlink_io::{Sequencer, UdpLink};
use nalgebra::Vector3;
use sim_plant::{Plant, PlantConfig};

/// A plant instance of its own, so the bench does not collide with a default SITL.
const INSTANCE: u16 = 180;
/// The plant's HIL port for that instance (4560 + I).
const PLANT_PORT: u16 = 4560 + INSTANCE;
/// Frames flown before anything is measured (sockets, caches and branch predictors warm).
const WARMUP_FRAMES: usize = 500;
/// Round trips timed one by one for the percentiles.
const TIMED_FRAMES: usize = 20_000;
/// Height above home the plant starts at (`--init pd=-10`) and the bench holds, m.
const HOVER_M: f64 = 10.0;
/// A frame is hovering when the baro's height is within this of [`HOVER_M`], m.
const HOVER_BAND_M: f64 = 1.0;
/// The least share of the timed frames that must be hovering.
const HOVERING_SHARE: f64 = 0.99;
/// The collective's PID on the baro's height (normalized command per m, per m·s, per m/s).
/// For quad-x a command of 0.01 is about 0.4 m/s², so these place the poles near
/// s³ + 4s² + 6s + 2: slow, damped, and the integrator takes up the pack's sag.
const KP_PER_M: f64 = 0.15;
const KI_PER_M_S: f64 = 0.05;
const KD_PER_MPS: f64 = 0.1;
/// How long to wait for a frame before declaring the plant wedged or dead. Longer than the
/// plant's 20 ms resend, so a lost datagram is recovered rather than reported.
const FRAME_TIMEOUT: Duration = Duration::from_secs(2);
/// How long the plant may take to start and bind its port.
const STARTUP_TIMEOUT: Duration = Duration::from_secs(10);

/// The plant process; killed by PID when dropped, also when the bench panics.
struct PlantProcess(Child);

impl PlantProcess {
    fn spawn() -> Self {
        let child = Command::new(env!("CARGO_BIN_EXE_quadsitl"))
            .args(["plant", "--instance", &INSTANCE.to_string()])
            .args(["--speed", "max", "--sensors", "ideal", "--init", "pd=-10"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn the quadsitl plant process");
        Self(child)
    }
}

impl Drop for PlantProcess {
    fn drop(&mut self) {
        // Child::kill signals this child's PID only; wait reaps it so no zombie remains.
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Holds the height with one command on every rotor: the plant's own hover speed fed
/// forward, a PID on the (ideal) baro's height around it. No attitude loop: with equal
/// rotors the level vehicle stays level.
struct HeightHold {
    hover_command: f64,
    /// The baro altitude of home, from the first sample (taken at [`HOVER_M`]).
    ground_alt_m: Option<f64>,
    height_m: f64,
    climb_mps: f64,
    integral_m_s: f64,
    /// The latest baro sample: its time and height.
    last_baro: Option<(u64, f64)>,
    /// Frames counted, of those the ones hovering, and the lowest and highest height seen.
    frames: u64,
    hovering: u64,
    range_m: (f64, f64),
}

impl HeightHold {
    fn new() -> Self {
        let config = PlantConfig::new(airframe::quad_x());
        let hover = Plant::hovering_state(&config, Vector3::new(0.0, 0.0, -HOVER_M));
        let rotor = &config.airframe.rotor;
        Self {
            hover_command: airframe::command_from_omega(
                hover.rotor_radps[0],
                rotor.omega_min_radps,
                rotor.omega_max_radps,
            ),
            ground_alt_m: None,
            height_m: HOVER_M,
            climb_mps: 0.0,
            integral_m_s: 0.0,
            last_baro: None,
            frames: 0,
            hovering: 0,
            range_m: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Takes a frame's baro sample, if it has one.
    fn on_sensor(&mut self, s: &HIL_SENSOR_DATA) {
        if !SensorGroup::Baro.updated_in(s.fields_updated) {
            return;
        }
        let alt = f64::from(s.pressure_alt);
        let h = alt - *self.ground_alt_m.get_or_insert(alt - HOVER_M);
        if let Some((t, h0)) = self.last_baro {
            if s.time_usec <= t {
                return;
            }
            let dt = (s.time_usec - t) as f64 * 1e-6;
            self.climb_mps = (h - h0) / dt;
            self.integral_m_s += (HOVER_M - h) * dt;
        }
        self.last_baro = Some((s.time_usec, h));
        self.height_m = h;
    }

    /// Counts one new frame, hovering or not.
    fn count(&mut self) {
        self.frames += 1;
        self.range_m = (
            self.range_m.0.min(self.height_m),
            self.range_m.1.max(self.height_m),
        );
        if (self.height_m - HOVER_M).abs() <= HOVER_BAND_M {
            self.hovering += 1;
        }
    }

    /// The collective command for the next answer.
    fn command(&self) -> f32 {
        let u = self.hover_command
            + KP_PER_M * (HOVER_M - self.height_m)
            + KI_PER_M_S * self.integral_m_s
            - KD_PER_MPS * self.climb_mps;
        u.clamp(0.0, 1.0) as f32
    }
}

/// This process as the plant's autopilot: answers every HIL_SENSOR in lockstep.
struct Autopilot {
    link: UdpLink,
    /// `time_usec` of the latest sensor frame, the one the next answer is for.
    latest_us: u64,
    hold: HeightHold,
}

impl Autopilot {
    /// Pairs with the plant: HEARTBEAT first (SPEC §3), repeated until the first sensor
    /// frame arrives, since the plant may not have bound its port yet.
    fn pair() -> Self {
        let plant = SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, PLANT_PORT));
        let local = SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 0));
        let link = UdpLink::bind(local, Sequencer::new(1 + INSTANCE as u8, 1))
            .expect("bind the autopilot's UDP socket")
            .with_remote(plant);
        let mut ap = Self {
            link,
            latest_us: 0,
            hold: HeightHold::new(),
        };
        let deadline = Instant::now() + STARTUP_TIMEOUT;
        loop {
            ap.link
                .send_to(plant, &heartbeat())
                .expect("send HEARTBEAT");
            if let Some(t) = ap.next_sensor(Duration::from_millis(100)) {
                ap.latest_us = t;
                return ap;
            }
            assert!(
                Instant::now() < deadline,
                "the plant on 127.0.0.1:{PLANT_PORT} sent no HIL_SENSOR within {STARTUP_TIMEOUT:?}"
            );
        }
    }

    /// The next HIL_SENSOR's `time_usec` within `timeout`, skipping HIL_GPS and the rest.
    fn next_sensor(&mut self, timeout: Duration) -> Option<u64> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.link.recv(left).expect("receive on the HIL link") {
                Some((_, _, MavMessage::HIL_SENSOR(s))) => {
                    self.hold.on_sensor(&s);
                    return Some(s.time_usec);
                }
                Some(_) => {}
                None => return None,
            }
            if left.is_zero() {
                return None;
            }
        }
    }

    /// One lockstep frame: answer the latest frame, then wait for the next one. A resend
    /// of the frame already answered (our answer was lost) gets the same answer again.
    fn round_trip(&mut self) {
        let answer = actuator_controls(self.latest_us, self.hold.command());
        loop {
            self.link.send(&answer).expect("send HIL_ACTUATOR_CONTROLS");
            let t = self
                .next_sensor(FRAME_TIMEOUT)
                .unwrap_or_else(|| panic!("no HIL_SENSOR within {FRAME_TIMEOUT:?}"));
            if t > self.latest_us {
                self.latest_us = t;
                self.hold.count();
                return;
            }
        }
    }

    /// `n` round trips, timed together.
    fn run(&mut self, n: u64) -> Duration {
        let start = Instant::now();
        for _ in 0..n {
            self.round_trip();
        }
        black_box(self.latest_us);
        start.elapsed()
    }
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
            | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// The armed lockstep answer to frame `time_usec`, `command` on channels 0..4. Every field
/// is set: the generated `Default` of a bitflag field is its first flag, not the empty set.
fn actuator_controls(time_usec: u64, command: f32) -> MavMessage {
    let mut controls = [0.0; 16];
    controls[..4].fill(command);
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        controls,
        mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
            | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    })
}

/// The nearest-rank `p`-th percentile of sorted samples.
fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let rank = (p / 100.0 * (sorted.len() - 1) as f64).round() as usize;
    sorted[rank.min(sorted.len() - 1)]
}

/// Median, p90 and p99 of `n` individually timed round trips, on stderr.
fn print_percentiles(ap: &mut Autopilot, n: usize) {
    let mut samples: Vec<Duration> = (0..n)
        .map(|_| {
            let start = Instant::now();
            ap.round_trip();
            start.elapsed()
        })
        .collect();
    samples.sort_unstable();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    eprintln!(
        "lockstep_round_trip_udp: {n} round trips timed one by one: median {:.1} µs, \
         p90 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        us(percentile(&samples, 50.0)),
        us(percentile(&samples, 90.0)),
        us(percentile(&samples, 99.0)),
        us(samples[n - 1]),
    );
}

fn lockstep_round_trip_udp(c: &mut Criterion) {
    let _plant = PlantProcess::spawn();
    let mut ap = Autopilot::pair();
    ap.run(WARMUP_FRAMES as u64);
    // Only the timed frames are judged.
    let untimed = HeightHold::new();
    (ap.hold.frames, ap.hold.hovering, ap.hold.range_m) =
        (untimed.frames, untimed.hovering, untimed.range_m);
    print_percentiles(&mut ap, TIMED_FRAMES);
    c.bench_function("lockstep_round_trip_udp", |b| {
        b.iter_custom(|iters| ap.run(iters))
    });
    let HeightHold {
        frames,
        hovering,
        range_m: (low_m, high_m),
        ..
    } = ap.hold;
    let share = hovering as f64 / frames as f64;
    eprintln!(
        "lockstep_round_trip_udp: {hovering} of {frames} timed frames hovering \
         ({:.2} %, within {HOVER_BAND_M} m of {HOVER_M} m; heights {low_m:.3} to {high_m:.3} m)",
        share * 100.0
    );
    assert!(
        share >= HOVERING_SHARE,
        "only {hovering} of {frames} timed frames were hovering"
    );
}

criterion_group!(benches, lockstep_round_trip_udp);
criterion_main!(benches);
