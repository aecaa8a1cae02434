//! When a slower sensor is due: the k-th due time is k·10⁶/rate µs, computed from the
//! counter k, so integer rounding never accumulates.

/// A fixed-rate schedule in simulated microseconds, first due at t = 0.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Schedule {
    rate_hz: u32,
    n: u64,
    /// due_us(n), cached: a 64-bit division per frame is not free.
    next_due_us: u64,
}

impl Schedule {
    /// Due every 1/`rate_hz` s from t = 0; never due when the rate is 0.
    pub(crate) fn new(rate_hz: u32) -> Self {
        Self {
            rate_hz,
            n: 0,
            next_due_us: if rate_hz == 0 { u64::MAX } else { 0 },
        }
    }

    /// The k-th due time, µs (u64::MAX when never due).
    pub(crate) fn due_us(&self, k: u64) -> u64 {
        if self.rate_hz == 0 {
            u64::MAX
        } else {
            k * 1_000_000 / u64::from(self.rate_hz)
        }
    }

    /// Whether a sample is due at `time_us`.
    pub(crate) fn poll(&mut self, time_us: u64) -> bool {
        self.poll_index(time_us).is_some()
    }

    /// If a sample is due at `time_us`, the index k of the latest due time ≤ `time_us`; the
    /// schedule then moves to the first due time after it (missed ones are skipped, not
    /// bunched, if time jumps).
    pub(crate) fn poll_index(&mut self, time_us: u64) -> Option<u64> {
        if time_us < self.next_due_us {
            return None;
        }
        self.n += 1;
        self.next_due_us = self.due_us(self.n);
        if self.next_due_us <= time_us {
            self.n = self.first_after(time_us);
            self.next_due_us = self.due_us(self.n);
        }
        Some(self.n - 1)
    }

    /// The first k with due_us(k) > `time_us`: k ≥ (t + 1)·rate / 10⁶.
    pub(crate) fn first_after(&self, time_us: u64) -> u64 {
        (u128::from(time_us.saturating_add(1)) * u128::from(self.rate_hz)).div_ceil(1_000_000)
            as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn due_times_do_not_drift_and_jumps_skip() {
        // 3 Hz against 1 ms ticks: due at 0, 333⅓, 666⅔, 1000, … ms, never 1 ms late.
        let mut s = Schedule::new(3);
        let hits: Vec<u64> = (0..=3000).filter(|ms| s.poll(ms * 1000)).collect();
        assert_eq!(
            hits,
            [0, 334, 667, 1000, 1334, 1667, 2000, 2334, 2667, 3000]
        );
        let mut s = Schedule::new(10);
        assert_eq!(s.poll_index(0), Some(0));
        assert_eq!(s.poll_index(99_999), None);
        assert_eq!(s.poll_index(10_050_000), Some(100));
        assert_eq!(s.poll_index(10_099_999), None);
        assert_eq!(s.poll_index(10_100_000), Some(101));
        assert!(!Schedule::new(0).poll(5));
    }
}
