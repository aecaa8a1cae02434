//! The autopilot's side: step once per new sensor frame, answer repeats from a cache.

/// What to do with an arriving sensor frame (HIL_SENSOR).
#[derive(Debug, Clone, PartialEq)]
pub enum SensorVerdict<A> {
    /// A new frame: step the core once, then [`LockstepClient::store_answer`] and send it.
    New,
    /// The frame stepped last, sent again (its answer was lost): send this answer again.
    Repeat(A),
    /// The frame being stepped, before its answer was stored: ignore.
    Pending,
    /// Older than the frame stepped last: ignore.
    Stale,
}

/// What the autopilot's side has counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientCounters {
    /// New frames stepped.
    pub stepped: u64,
    /// Repeats answered from the cache.
    pub repeats: u64,
    /// Stale (or pending) frames ignored.
    pub ignored: u64,
}

/// The autopilot's lockstep state: the last frame stepped and the answer it got.
#[derive(Debug, Clone)]
pub struct LockstepClient<A> {
    last: Option<u64>,
    answer: Option<A>,
    counters: ClientCounters,
}

impl<A> Default for LockstepClient<A> {
    fn default() -> Self {
        Self {
            last: None,
            answer: None,
            counters: ClientCounters::default(),
        }
    }
}

impl<A: Clone> LockstepClient<A> {
    /// Nothing stepped yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Judges a sensor frame by its `time_usec` (the autopilot's clock).
    pub fn on_sensor_frame(&mut self, time_usec: u64) -> SensorVerdict<A> {
        match self.last {
            Some(last) if time_usec < last => {
                self.counters.ignored += 1;
                SensorVerdict::Stale
            }
            Some(last) if time_usec == last => match &self.answer {
                Some(answer) => {
                    self.counters.repeats += 1;
                    SensorVerdict::Repeat(answer.clone())
                }
                None => {
                    self.counters.ignored += 1;
                    SensorVerdict::Pending
                }
            },
            _ => {
                self.last = Some(time_usec);
                self.answer = None;
                self.counters.stepped += 1;
                SensorVerdict::New
            }
        }
    }

    /// Caches the answer to the frame stepped last; `false` (and ignored) for any other frame.
    pub fn store_answer(&mut self, time_usec: u64, answer: A) -> bool {
        if self.last != Some(time_usec) {
            return false;
        }
        self.answer = Some(answer);
        true
    }

    /// The `time_usec` of the frame stepped last.
    pub fn last_stepped(&self) -> Option<u64> {
        self.last
    }

    /// Forgets everything, for a plant that restarted its clock.
    pub fn reset(&mut self) {
        self.last = None;
        self.answer = None;
    }

    /// What has been counted so far.
    pub fn counters(&self) -> ClientCounters {
        self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_new_frames_and_replays_repeats() {
        let mut c = LockstepClient::<&str>::new();
        assert_eq!(c.on_sensor_frame(4000), SensorVerdict::New);
        assert_eq!(
            c.on_sensor_frame(4000),
            SensorVerdict::Pending,
            "no answer stored yet"
        );
        assert!(c.store_answer(4000, "a1"));
        assert_eq!(c.on_sensor_frame(4000), SensorVerdict::Repeat("a1"));
        assert_eq!(c.on_sensor_frame(8000), SensorVerdict::New);
        assert!(
            !c.store_answer(4000, "late"),
            "answer to an older frame is refused"
        );
        assert!(c.store_answer(8000, "a2"));
        assert_eq!(c.on_sensor_frame(4000), SensorVerdict::Stale);
        assert_eq!(c.on_sensor_frame(8000), SensorVerdict::Repeat("a2"));
        let k = c.counters();
        assert_eq!((k.stepped, k.repeats, k.ignored), (2, 2, 2));
    }

    #[test]
    fn a_new_frame_drops_the_cached_answer() {
        let mut c = LockstepClient::<u32>::new();
        c.on_sensor_frame(1);
        c.store_answer(1, 11);
        assert_eq!(c.on_sensor_frame(2), SensorVerdict::New);
        assert_eq!(c.on_sensor_frame(2), SensorVerdict::Pending);
    }

    #[test]
    fn reset_accepts_a_restarted_clock() {
        let mut c = LockstepClient::<u32>::new();
        c.on_sensor_frame(1_000_000);
        assert_eq!(c.on_sensor_frame(4000), SensorVerdict::Stale);
        c.reset();
        assert_eq!(c.on_sensor_frame(4000), SensorVerdict::New);
        assert_eq!(c.last_stepped(), Some(4000));
    }
}
