//! A wall-clock budget for one link's telemetry streams. Stream rates count simulated
//! seconds (SPEC §4), so at `--speed max` a link would carry 100 × its real-time load —
//! more than pymavlink or MAVSDK-Python can read, and a client that falls behind loses the
//! replies it waits for in the overflowing socket buffer. Like PX4's per-link data-rate
//! limit (MAV_x_RATE), the streams are thinned once the budget is spent; replies, heartbeats,
//! parameters, missions and STATUSTEXT never count against it.

/// Stream messages per wall-clock second a link may carry: ten times the default streams'
/// real-time load (≈ 260 per second), so up to about 10 × real time every stream keeps its
/// rate per simulated second.
pub const STREAM_MSGS_PER_WALL_S: f64 = 2600.0;
/// The burst a link may send at once after a pause, messages.
const BURST_MSGS: f64 = 260.0;

/// A token bucket refilled by the wall clock.
#[derive(Debug, Clone)]
pub struct StreamBudget {
    tokens: f64,
    last_wall_us: Option<u64>,
    skipped: u64,
}

impl Default for StreamBudget {
    fn default() -> Self {
        Self {
            tokens: BURST_MSGS,
            last_wall_us: None,
            skipped: 0,
        }
    }
}

impl StreamBudget {
    /// Whether one more stream message may go out at `wall_us`; a refusal is counted.
    pub fn take(&mut self, wall_us: u64) -> bool {
        if let Some(last) = self.last_wall_us {
            let dt_s = wall_us.saturating_sub(last) as f64 * 1e-6;
            self.tokens = (self.tokens + dt_s * STREAM_MSGS_PER_WALL_S).min(BURST_MSGS);
        }
        self.last_wall_us = Some(wall_us);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            self.skipped += 1;
            false
        }
    }

    /// Stream messages thinned out so far.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_the_budget_per_wall_second_and_thins_the_rest() {
        let mut b = StreamBudget::default();
        // 26,000 messages offered evenly over one wall second (100 × real time).
        let sent = (0..26_000u64)
            .filter(|i| b.take(i * 1_000_000 / 26_000))
            .count();
        // The burst plus one second's refill.
        let expected = BURST_MSGS + STREAM_MSGS_PER_WALL_S;
        assert!((sent as f64 - expected).abs() < 2.0, "{sent}");
        assert_eq!(b.skipped(), 26_000 - sent as u64);
    }

    #[test]
    fn at_real_time_nothing_is_thinned() {
        let mut b = StreamBudget::default();
        // 260 messages per second for 10 s.
        let sent = (0..2600u64).filter(|i| b.take(i * 1_000_000 / 260)).count();
        assert_eq!(sent, 2600);
    }
}
