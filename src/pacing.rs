//! Pacing frames against the wall clock at `--speed N`, in bursts.
//!
//! Paced one by one, every frame at real time wakes the plant and then the autopilot on its
//! own 4 ms boundary, each with cold caches for one small datagram: `perf` puts most of a
//! vehicle's real-time CPU in those wake-ups, not in the physics or the control. So frames go
//! in bursts: a burst holds the frames due within [`BURST`] of its first, and goes when the
//! middle of that span is due, every frame in lockstep at once as at `--speed max`; the
//! autopilot's telemetry of the burst shares its wake-ups. A frame is thus at most half a
//! burst late (its first) or early (its last, less one frame period), plus what the
//! scheduler adds. What each frame computes is unchanged: only when it is computed moves.
//!
//! The lag of every paced frame — when it went out less when it was due, never below zero —
//! is kept in a histogram for the plant to report.

use std::time::{Duration, Instant};

/// Frames due within this much wall time of a burst's first go out with it: frames stay
/// within 16 ms of the wall clock, inside the 20 ms a frame may lag.
pub const BURST: Duration = Duration::from_millis(32);
/// The lag histogram's bin width, µs, and its range (longer lags count in the last bin).
const LAG_BIN_US: u64 = 100;
const LAG_BINS: usize = 2000;

/// The pace of one run: its origin, the current burst, the lags so far.
#[derive(Debug, Clone)]
pub struct Pace {
    /// The wall instant and the simulated time pacing counts from.
    origin: Option<(Instant, u64)>,
    /// Frames stamped up to this simulated time go without waiting (the current burst).
    burst_end_us: u64,
    lags: LagHistogram,
}

impl Default for Pace {
    fn default() -> Self {
        Pace {
            origin: None,
            burst_end_us: 0,
            lags: LagHistogram::new(),
        }
    }
}

impl Pace {
    /// Counts from `sim_us` at `wall` from now on (the lags kept so far stay).
    pub fn restart(&mut self, wall: Instant, sim_us: u64) {
        self.origin = Some((wall, sim_us));
        self.burst_end_us = 0;
    }

    /// The simulated time pacing counts from, once started.
    pub fn origin_us(&self) -> Option<u64> {
        self.origin.map(|(_, t)| t)
    }

    /// When the frame stamped `time_us` is due at `factor` × real time.
    fn due(&self, time_us: u64, factor: f64) -> Option<Instant> {
        let (wall, from_us) = self.origin?;
        let ahead_us = time_us.saturating_sub(from_us);
        Some(wall + Duration::from_secs_f64(ahead_us as f64 * 1e-6 / factor))
    }

    /// How long the frame stamped `time_us` must wait: with `bursts`, zero inside the
    /// current burst, else until half a burst after it is due (it starts the next); without,
    /// until it is due.
    pub fn wait(&self, time_us: u64, factor: f64, bursts: bool, now: Instant) -> Duration {
        if bursts && time_us <= self.burst_end_us {
            return Duration::ZERO;
        }
        let hold = if bursts { BURST / 2 } else { Duration::ZERO };
        self.due(time_us, factor).map_or(Duration::ZERO, |due| {
            (due + hold).saturating_duration_since(now)
        })
    }

    /// The frame stamped `time_us` goes out at `now`: its lag is counted, and outside the
    /// current burst it starts the next (frames of `period_us` each).
    pub fn on_publish(&mut self, time_us: u64, period_us: u64, factor: f64, now: Instant) {
        if let Some(due) = self.due(time_us, factor) {
            self.lags.add(now.saturating_duration_since(due));
        }
        if time_us > self.burst_end_us {
            let burst_us = (BURST.as_secs_f64() * factor * 1e6) as u64;
            self.burst_end_us = time_us + burst_us.saturating_sub(period_us);
        }
    }

    /// The lags counted so far.
    pub fn lags(&self) -> &LagHistogram {
        &self.lags
    }

    /// Forgets the lags counted so far (a measurement window starts).
    pub fn clear_lags(&mut self) {
        self.lags = LagHistogram::new();
    }
}

/// Frame lags in bins of [`LAG_BIN_US`].
#[derive(Debug, Clone)]
pub struct LagHistogram {
    bins: Vec<u64>,
    count: u64,
    max: Duration,
}

impl LagHistogram {
    fn new() -> Self {
        LagHistogram {
            bins: vec![0; LAG_BINS],
            count: 0,
            max: Duration::ZERO,
        }
    }

    fn add(&mut self, lag: Duration) {
        let bin = (lag.as_micros() as u64 / LAG_BIN_US).min(LAG_BINS as u64 - 1) as usize;
        self.bins[bin] += 1;
        self.count += 1;
        self.max = self.max.max(lag);
    }

    /// Frames counted.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The longest lag.
    pub fn max(&self) -> Duration {
        self.max
    }

    /// The lag `q` (0..1) of the frames are at most: the upper edge of its bin (of the last,
    /// open bin: the longest lag).
    pub fn quantile(&self, q: f64) -> Duration {
        let rank = (q * self.count as f64).ceil() as u64;
        let mut seen = 0;
        for (i, n) in self.bins.iter().enumerate() {
            seen += n;
            if seen >= rank.max(1) && i + 1 < LAG_BINS {
                let edge = Duration::from_micros((i as u64 + 1) * LAG_BIN_US);
                return edge.min(self.max);
            }
        }
        self.max
    }
}

/// Frames closer together than this stream back to back (`--speed max`, and inside a
/// burst).
const BACK_TO_BACK: Duration = Duration::from_millis(1);
/// Gaps between frames that come again within this long mark a paced run (`--speed N`,
/// a gap every burst), which lasts this long after the latest gap. A lone gap at `--speed
/// max` (the host busy elsewhere) changes nothing.
const PACED_GAPS: Duration = Duration::from_millis(250);

/// The plant's pacing as the autopilot sees it, from when its frames arrive: runs of frames
/// back to back, and whether the gaps between them recur (a paced run, in bursts).
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameRuns {
    last_frame_at: Option<Instant>,
    last_gap_at: Option<Instant>,
    paced_until: Option<Instant>,
    /// Frames since the latest gap, and how many the run before it held.
    frames: u32,
    last_frames: u32,
}

impl FrameRuns {
    /// A frame arrived at `now`.
    pub fn on_frame(&mut self, now: Instant) {
        if self.last_frame_at.is_some_and(|t| now - t >= BACK_TO_BACK) {
            if self.last_gap_at.is_some_and(|t| now - t < PACED_GAPS) {
                self.paced_until = Some(now + PACED_GAPS);
            }
            self.last_gap_at = Some(now);
            self.last_frames = self.frames;
            self.frames = 0;
        }
        self.frames = self.frames.saturating_add(1);
        self.last_frame_at = Some(now);
    }

    /// Whether, in a paced run, the burst is over: it is as long as the one before (the
    /// plant's bursts hold the same number of frames while it keeps up). Inside a burst, and
    /// whenever frames stream back to back, the next frame is a hand-over away.
    pub fn between_bursts(&self, now: Instant) -> bool {
        self.paced_until.is_some_and(|t| now < t) && self.frames >= self.last_frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD_US: u64 = 4000;

    /// Frames at 250 Hz from `t0`, each sent as soon as `wait` allows (the work takes no
    /// time): when each goes out.
    fn run(pace: &mut Pace, frames: u64, t0: Instant) -> Vec<Instant> {
        let mut now = t0;
        let mut sent = Vec::new();
        for k in 1..=frames {
            let time_us = k * PERIOD_US;
            now += pace.wait(time_us, 1.0, true, now);
            pace.on_publish(time_us, PERIOD_US, 1.0, now);
            sent.push(now);
        }
        sent
    }

    #[test]
    fn frames_go_eight_at_a_time_at_real_time_within_16_ms_of_the_wall_clock() {
        let t0 = Instant::now();
        let mut pace = Pace::default();
        pace.restart(t0, 0);
        let sent = run(&mut pace, 40, t0);
        // Bursts of 32 ms at 250 Hz, each when its middle is due: frames 1..8 (due 4..32 ms)
        // at 20 ms, 9..16 at 52 ms, ...
        for (k, at) in sent.iter().enumerate() {
            let burst = k as u64 / 8;
            let expected = t0 + Duration::from_micros(20_000 + burst * 32_000);
            assert_eq!(*at, expected, "frame {}", k + 1);
        }
        assert_eq!(pace.lags().count(), 40);
        // A burst's first frame is the latest, half a burst; its last the earliest.
        assert_eq!(pace.lags().max(), Duration::from_millis(16));
        let last_due = t0 + Duration::from_micros(40 * PERIOD_US);
        assert_eq!(last_due - sent[39], Duration::from_millis(12));
        // Over the run, simulated time keeps the wall's pace.
        for (k, at) in sent.iter().enumerate() {
            let due = t0 + Duration::from_micros((k as u64 + 1) * PERIOD_US);
            let off = if *at > due { *at - due } else { due - *at };
            assert!(off <= Duration::from_millis(16), "frame {}: {off:?}", k + 1);
        }
    }

    #[test]
    fn without_bursts_every_frame_waits_for_its_own_due_time() {
        let t0 = Instant::now();
        let mut pace = Pace::default();
        pace.restart(t0, 0);
        let now = t0 + Duration::from_millis(4);
        pace.on_publish(PERIOD_US, PERIOD_US, 1.0, now);
        assert_eq!(
            pace.wait(2 * PERIOD_US, 1.0, false, now),
            Duration::from_millis(4)
        );
        assert_eq!(pace.wait(2 * PERIOD_US, 1.0, true, now), Duration::ZERO);
    }

    #[test]
    fn a_late_frame_counts_its_lag() {
        let t0 = Instant::now();
        let mut pace = Pace::default();
        pace.restart(t0, 0);
        for k in 1..=99 {
            pace.on_publish(
                k * PERIOD_US,
                PERIOD_US,
                1.0,
                t0 + Duration::from_micros(k * PERIOD_US),
            );
        }
        // The 100th frame goes out 25 ms after it was due.
        let late = t0 + Duration::from_micros(100 * PERIOD_US + 25_000);
        pace.on_publish(100 * PERIOD_US, PERIOD_US, 1.0, late);
        let lags = pace.lags();
        assert_eq!(lags.count(), 100);
        assert_eq!(lags.max(), Duration::from_millis(25));
        // 99 of 100 were on time: at most one bin's width, the histogram's resolution.
        assert_eq!(lags.quantile(0.99), Duration::from_micros(LAG_BIN_US));
        assert_eq!(lags.quantile(1.0), Duration::from_millis(25));
        // Past the histogram's range, the longest lag is the bound.
        let mut pace = Pace::default();
        pace.restart(t0, 0);
        pace.on_publish(PERIOD_US, PERIOD_US, 1.0, t0 + Duration::from_secs(2));
        assert_eq!(pace.lags().quantile(0.99), Duration::from_micros(1_996_000));
    }

    #[test]
    fn at_twice_real_time_a_burst_holds_twice_the_frames() {
        let t0 = Instant::now();
        let mut pace = Pace::default();
        pace.restart(t0, 0);
        let mut now = t0;
        let mut first_wait = Vec::new();
        for k in 1..=32 {
            let wait = pace.wait(k * PERIOD_US, 2.0, true, now);
            first_wait.push(!wait.is_zero());
            now += wait;
            pace.on_publish(k * PERIOD_US, PERIOD_US, 2.0, now);
        }
        // 32 ms of wall at 2 × is 64 ms simulated: sixteen frames a burst.
        let starts: Vec<usize> = (0..32).filter(|&k| first_wait[k]).collect();
        assert_eq!(starts, vec![0, 16]);
    }

    /// Frames in bursts of `per_burst`, 10 µs apart inside one, `gap` between bursts' first
    /// frames, from `t0`: whether the burst is over after each frame.
    fn runs(bursts: u32, per_burst: u32, gap: Duration, t0: Instant) -> (FrameRuns, Vec<bool>) {
        let mut runs = FrameRuns::default();
        let mut over = Vec::new();
        for b in 0..bursts {
            for k in 0..per_burst {
                let at = t0 + gap * b + Duration::from_micros(10) * k;
                runs.on_frame(at);
                over.push(runs.between_bursts(at));
            }
        }
        (runs, over)
    }

    #[test]
    fn a_paced_runs_bursts_end_when_as_long_as_the_last() {
        let t0 = Instant::now();
        let (_, over) = runs(4, 8, BURST, t0);
        // The first two bursts show the gaps recur; from the third on, each is over at its
        // eighth frame, and not before.
        assert!(over[..16].iter().all(|&o| !o), "{over:?}");
        for burst in over[16..].chunks(8) {
            assert_eq!(
                burst,
                [false, false, false, false, false, false, false, true]
            );
        }
    }

    #[test]
    fn frames_back_to_back_or_a_lone_gap_are_no_paced_run() {
        let t0 = Instant::now();
        // `--speed max`: one long run.
        let (_, over) = runs(1, 1000, BURST, t0);
        assert!(over.iter().all(|&o| !o));
        // A lone gap of the host's: a second apart, no run of bursts.
        let (runs, over) = runs(3, 100, Duration::from_secs(1), t0);
        assert!(over.iter().all(|&o| !o));
        assert!(!runs.between_bursts(t0 + Duration::from_secs(3)));
    }

    #[test]
    fn a_shorter_burst_is_over_at_the_next_gap() {
        let t0 = Instant::now();
        let (mut runs, _) = runs(3, 8, BURST, t0);
        // The plant's next burst holds five frames: the autopilot still expects more...
        let start = t0 + BURST * 3;
        for k in 0..5 {
            runs.on_frame(start + Duration::from_micros(10) * k);
        }
        assert!(!runs.between_bursts(start + Duration::from_micros(50)));
        // ... and the burst after it, as long as that one, ends at its fifth.
        let next = start + BURST;
        for k in 0..5 {
            runs.on_frame(next + Duration::from_micros(10) * k);
        }
        assert!(runs.between_bursts(next + Duration::from_micros(40)));
    }
}
