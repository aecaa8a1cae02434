//! One lockstep frame between two processes over loopback: the real plant process on one
//! side, this benchmark acting as the autopilot on the other (SPEC §3). A round trip is
//! "send the answer to the latest HIL_SENSOR → receive the next HIL_SENSOR", i.e. the wall
//! time the HIL link adds to every frame at `--speed max`.
//!
//! Criterion's estimate is mean-based; the target is stated as a median (< 30 µs), so a
//! separate loop of individually timed round trips prints the median, p90 and p99 too.

use std::hint::black_box;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use mavlink_io::mavlink::dialects::common::{
    HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HilActuatorControlsFlags, MavAutopilot, MavMessage,
    MavModeFlag, MavState, MavType,
};
use mavlink_io::{Sequencer, UdpLink};

/// A plant instance of its own, so the bench does not collide with a default SITL.
const INSTANCE: u16 = 180;
/// The plant's HIL port for that instance (4560 + I).
const PLANT_PORT: u16 = 4560 + INSTANCE;
/// Frames flown before anything is measured (sockets, caches and branch predictors warm).
const WARMUP_FRAMES: usize = 500;
/// Round trips timed one by one for the percentiles.
const TIMED_FRAMES: usize = 20_000;
/// Normalized command on channels 0..4: below hover, so the vehicle sinks slowly; the
/// plant's work per frame does not depend on it.
const THROTTLE: f32 = 0.4;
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

/// This process as the plant's autopilot: answers every HIL_SENSOR in lockstep.
struct Autopilot {
    link: UdpLink,
    /// `time_usec` of the latest sensor frame, the one the next answer is for.
    latest_us: u64,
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
        let mut ap = Self { link, latest_us: 0 };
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
                Some((_, _, MavMessage::HIL_SENSOR(s))) => return Some(s.time_usec),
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
        let answer = actuator_controls(self.latest_us);
        loop {
            self.link.send(&answer).expect("send HIL_ACTUATOR_CONTROLS");
            let t = self
                .next_sensor(FRAME_TIMEOUT)
                .unwrap_or_else(|| panic!("no HIL_SENSOR within {FRAME_TIMEOUT:?}"));
            if t > self.latest_us {
                self.latest_us = t;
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

/// The armed lockstep answer to frame `time_usec`. Every field is set: the generated
/// `Default` of a bitflag field is its first flag, not the empty set.
fn actuator_controls(time_usec: u64) -> MavMessage {
    let mut controls = [0.0; 16];
    controls[..4].fill(THROTTLE);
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
    print_percentiles(&mut ap, TIMED_FRAMES);
    c.bench_function("lockstep_round_trip_udp", |b| {
        b.iter_custom(|iters| ap.run(iters))
    });
}

criterion_group!(benches, lockstep_round_trip_udp);
criterion_main!(benches);
