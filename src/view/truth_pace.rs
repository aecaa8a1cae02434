//! When a live view asks the plant for its truth, and at what interval: 25 Hz of simulated
//! time at real time, longer when the simulation runs faster, so the truth reaches the
//! launcher at about [`WALL_PERIOD_US`] of wall clock whatever the speed; asked again while
//! it does not come.
//!
//! The page is sent the latest state every 33 ms of wall clock and nothing between, so at
//! `--speed max` (some 130 × real time) a truth at 25 Hz of simulated time was 3,000
//! datagrams a second the plant sent, and the launcher read, for one in a hundred to be
//! drawn. What the page draws is unchanged: a fresh sample at each of its updates.

use std::time::{Duration, Instant};

/// The truth's shortest interval, simulated µs: 25 Hz of simulated time, the replay's rate.
pub const BASE_INTERVAL_US: u64 = 40_000;
/// About how often the truth should arrive, wall µs: under the page's 33 ms, so each of its
/// updates has a new sample.
pub const WALL_PERIOD_US: u64 = 20_000;
/// The speed is measured over this much wall clock.
const PROBE: Duration = Duration::from_millis(50);
/// No truth for this long while the interval is stretched: the simulation slowed (or the
/// plant restarted), and the interval goes back to the base.
const SILENCE: Duration = Duration::from_millis(250);
/// The truth counts as missing after this much wall-clock silence (a plant starting, or
/// restarted, knows no stream yet)…
const MISSING: Duration = Duration::from_secs(1);
/// …and is asked for this often while it is: at `--speed max` a whole flight may take a
/// second or two.
const ASK_AGAIN: Duration = Duration::from_millis(100);

/// The interval asked, the measurement of the simulation's speed, and when the truth was
/// last heard and asked for.
#[derive(Debug, Clone)]
pub struct TruthPace {
    interval_us: u64,
    /// The wall instant and simulated time the current measurement started at.
    probe: Option<(Instant, u64)>,
    last_heard: Option<Instant>,
    last_asked: Option<Instant>,
}

impl Default for TruthPace {
    fn default() -> Self {
        TruthPace {
            interval_us: BASE_INTERVAL_US,
            probe: None,
            last_heard: None,
            last_asked: None,
        }
    }
}

impl TruthPace {
    /// The interval to ask for, simulated µs.
    pub fn interval_us(&self) -> u64 {
        self.interval_us
    }

    /// At `now`, between truths: `Some(interval)` when the truth should be asked for now.
    /// A stretched interval that went silent goes back to the base at once; a truth missing
    /// (never heard, or silent for [`MISSING`]) is asked for every [`ASK_AGAIN`].
    pub fn ask_now(&mut self, now: Instant) -> Option<u64> {
        let silent_for = |d| {
            self.last_heard
                .is_none_or(|t| now.saturating_duration_since(t) > d)
        };
        if self.last_heard.is_some() && silent_for(SILENCE) && self.interval_us > BASE_INTERVAL_US {
            self.interval_us = BASE_INTERVAL_US;
            self.probe = None;
        } else if !silent_for(MISSING)
            || self
                .last_asked
                .is_some_and(|t| now.saturating_duration_since(t) < ASK_AGAIN)
        {
            return None;
        }
        self.last_asked = Some(now);
        Some(self.interval_us)
    }

    /// A truth stamped `sim_us` arrived at `wall`. `Some(interval)` when the truth should be
    /// asked for anew at that interval: shorter at once when the simulation slowed, longer
    /// only once it is at least four times too short (a speed that wavers asks nothing).
    pub fn on_truth(&mut self, wall: Instant, sim_us: u64) -> Option<u64> {
        self.last_heard = Some(wall);
        let Some((wall0, sim0)) = self.probe else {
            self.probe = Some((wall, sim_us));
            return None;
        };
        let span = wall.saturating_duration_since(wall0);
        if span < PROBE || sim_us <= sim0 {
            if sim_us < sim0 {
                self.probe = Some((wall, sim_us)); // a restarted plant
            }
            return None;
        }
        self.probe = Some((wall, sim_us));
        let factor = (sim_us - sim0) as f64 / (span.as_secs_f64() * 1e6);
        let wanted = interval_at(factor);
        let ask = wanted < self.interval_us || wanted >= 4 * self.interval_us;
        ask.then(|| {
            self.interval_us = wanted;
            wanted
        })
    }
}

/// The interval that brings the truth at about [`WALL_PERIOD_US`] at `factor` × real time:
/// the base times the largest power of two that keeps it at or under that period.
fn interval_at(factor: f64) -> u64 {
    let stretch = factor * WALL_PERIOD_US as f64 / BASE_INTERVAL_US as f64;
    if stretch < 2.0 {
        return BASE_INTERVAL_US;
    }
    let k = stretch.log2().floor().min(20.0) as u32;
    BASE_INTERVAL_US << k
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Truths at `interval_us` of a simulation at `factor` × real time for `wall_s`, from
    /// `pace`'s own interval (re-asked as it says): the intervals asked, in order.
    fn fly(pace: &mut TruthPace, t0: Instant, factor: f64, wall_s: f64) -> Vec<u64> {
        let mut asked = Vec::new();
        let (mut sim_us, mut wall) = (0u64, t0);
        while wall - t0 < Duration::from_secs_f64(wall_s) {
            sim_us += pace.interval_us();
            wall += Duration::from_secs_f64(pace.interval_us() as f64 * 1e-6 / factor);
            asked.extend(pace.on_truth(wall, sim_us));
        }
        asked
    }

    #[test]
    fn at_real_time_the_truth_stays_at_25_hz_of_simulated_time() {
        let mut pace = TruthPace::default();
        assert!(fly(&mut pace, Instant::now(), 1.0, 5.0).is_empty());
        assert_eq!(pace.interval_us(), BASE_INTERVAL_US);
        assert_eq!(interval_at(1.9), BASE_INTERVAL_US);
    }

    #[test]
    fn at_130_times_real_time_the_truth_comes_about_every_20_ms_of_wall_clock() {
        let mut pace = TruthPace::default();
        let asked = fly(&mut pace, Instant::now(), 130.0, 3.0);
        // 130 × 20 ms / 40 ms = 65: 64 × the base, asked once.
        assert_eq!(asked, vec![64 * BASE_INTERVAL_US]);
        let wall_period_us = pace.interval_us() as f64 / 130.0;
        assert!((10_000.0..=WALL_PERIOD_US as f64).contains(&wall_period_us));
    }

    #[test]
    fn a_wavering_speed_asks_nothing_new_and_a_slower_one_shortens_at_once() {
        let mut pace = TruthPace::default();
        let t0 = Instant::now();
        fly(&mut pace, t0, 130.0, 2.0);
        assert_eq!(pace.interval_us(), 64 * BASE_INTERVAL_US);
        // Just over a power of two, then just under: shorter at once, never back up.
        let t1 = t0 + Duration::from_secs(3);
        assert_eq!(fly(&mut pace, t1, 127.0, 2.0), vec![32 * BASE_INTERVAL_US]);
        let t2 = t1 + Duration::from_secs(3);
        assert!(fly(&mut pace, t2, 135.0, 2.0).is_empty());
    }

    #[test]
    fn a_silence_brings_the_base_interval_back() {
        let mut pace = TruthPace::default();
        let t0 = Instant::now();
        fly(&mut pace, t0, 130.0, 2.0);
        let last = t0 + Duration::from_secs(2);
        assert_eq!(pace.ask_now(last + Duration::from_millis(100)), None);
        assert_eq!(
            pace.ask_now(last + Duration::from_millis(400)),
            Some(BASE_INTERVAL_US)
        );
        assert_eq!(pace.interval_us(), BASE_INTERVAL_US);
        assert_eq!(pace.ask_now(last + Duration::from_millis(450)), None);
    }

    #[test]
    fn a_missing_truth_is_asked_for_every_100_ms_and_not_while_it_comes() {
        let mut pace = TruthPace::default();
        let t0 = Instant::now();
        let ms = |n| t0 + Duration::from_millis(n);
        assert_eq!(pace.ask_now(t0), Some(BASE_INTERVAL_US), "never heard");
        assert_eq!(pace.ask_now(ms(50)), None);
        assert_eq!(pace.ask_now(ms(150)), Some(BASE_INTERVAL_US));
        pace.on_truth(ms(200), 1_000_000);
        assert_eq!(pace.ask_now(ms(900)), None, "heard 0.7 s ago");
        assert_eq!(
            pace.ask_now(ms(1_300)),
            Some(BASE_INTERVAL_US),
            "silent 1.1 s"
        );
    }
}
