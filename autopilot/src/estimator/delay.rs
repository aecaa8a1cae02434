//! Past velocities and positions, so a GPS fix that describes the vehicle EKF2_GPS_DELAY ago
//! is compared with the state of that instant.
//!
//! A fixed ring (no allocation per step) written once per covariance prediction (≤ 10 ms
//! apart), read by linear interpolation. Every correction applied to the current state is
//! also owed by the stored past: rather than rewrite the ring, the corrections are summed
//! and added on reading, so the next fix is not compared with a past that no longer
//! agrees with the present (which would fuse the same error twice).

use nalgebra::Vector3;

/// Entries kept: 64 × up to 10 ms covers PX4's largest EKF2_GPS_DELAY (300 ms) with room.
const LEN: usize = 64;

/// One stored instant.
#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    time_us: u64,
    pos: Vector3<f64>,
    vel: Vector3<f64>,
}

/// The ring of past (time, position, velocity).
#[derive(Debug, Clone)]
pub struct DelayBuffer {
    entries: [Entry; LEN],
    /// Index of the newest entry.
    head: usize,
    len: usize,
    /// Corrections applied since the start, subtracted on writing and added on reading.
    corr_pos: Vector3<f64>,
    corr_vel: Vector3<f64>,
}

impl Default for DelayBuffer {
    fn default() -> Self {
        Self {
            entries: [Entry::default(); LEN],
            head: 0,
            len: 0,
            corr_pos: Vector3::zeros(),
            corr_vel: Vector3::zeros(),
        }
    }
}

impl DelayBuffer {
    /// Record the state at `time_us`.
    pub fn push(&mut self, time_us: u64, pos: &Vector3<f64>, vel: &Vector3<f64>) {
        self.head = (self.head + 1) % LEN;
        self.len = (self.len + 1).min(LEN);
        self.entries[self.head] = Entry {
            time_us,
            pos: pos - self.corr_pos,
            vel: vel - self.corr_vel,
        };
    }

    /// A correction (or reset step) applied to the current position and velocity.
    pub fn shift(&mut self, dpos: &Vector3<f64>, dvel: &Vector3<f64>) {
        self.corr_pos += dpos;
        self.corr_vel += dvel;
    }

    /// Position and velocity at `time_us`, interpolated; the oldest entry if `time_us` is
    /// older than the ring; None if it is newer than the newest (use the current state).
    pub fn at(&self, time_us: u64) -> Option<(Vector3<f64>, Vector3<f64>)> {
        if self.len == 0 || time_us >= self.entries[self.head].time_us {
            return None;
        }
        let mut newer = self.entries[self.head];
        for k in 1..self.len {
            let older = self.entries[(self.head + LEN - k) % LEN];
            if older.time_us <= time_us {
                let span = (newer.time_us - older.time_us) as f64;
                let w = (time_us - older.time_us) as f64 / span;
                let pos = older.pos + (newer.pos - older.pos) * w;
                let vel = older.vel + (newer.vel - older.vel) * w;
                return Some((pos + self.corr_pos, vel + self.corr_vel));
            }
            newer = older;
        }
        Some((newer.pos + self.corr_pos, newer.vel + self.corr_vel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_carries_corrections() {
        let mut b = DelayBuffer::default();
        for k in 0..200u64 {
            let x = k as f64;
            b.push(
                k * 8000,
                &Vector3::new(x, 0.0, 0.0),
                &Vector3::new(0.0, x, 0.0),
            );
        }
        let (p, v) = b.at(190 * 8000 + 4000).unwrap();
        assert!((p.x - 190.5).abs() < 1e-12 && (v.y - 190.5).abs() < 1e-12);
        assert!(b.at(199 * 8000).is_none());
        // Older than the ring: the oldest entry (200 − 64 = 136).
        assert!((b.at(0).unwrap().0.x - 136.0).abs() < 1e-12);
        b.shift(&Vector3::new(1.0, 0.0, 0.0), &Vector3::zeros());
        assert!((b.at(190 * 8000).unwrap().0.x - 191.0).abs() < 1e-12);
        b.push(
            200 * 8000,
            &Vector3::new(201.0, 0.0, 0.0),
            &Vector3::zeros(),
        );
        assert!((b.at(199 * 8000 + 4000).unwrap().0.x - 200.5).abs() < 1e-12);
    }
}
