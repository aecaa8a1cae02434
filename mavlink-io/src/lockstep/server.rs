//! The plant's side: advance only on the answer to the latest frame, resend on silence.

use std::time::{Duration, Instant};

/// Wall-clock silence after which the latest frame goes out again (SPEC §3), so a lost
/// datagram never wedges the loop.
pub const RESEND_AFTER: Duration = Duration::from_millis(20);

/// What an arriving answer (HIL_ACTUATOR_CONTROLS) means for the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerVerdict {
    /// The first answer to the latest frame: the plant may advance.
    Accepted,
    /// The latest frame was already answered (e.g. the answer to a resend): ignore.
    Duplicate,
    /// Answers no frame we are waiting for (an older frame, or none published): ignore.
    Stale,
}

/// What the plant's side has counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServerCounters {
    /// Frames published (each sent once, plus any resends).
    pub frames: u64,
    /// Resends after silence.
    pub resends: u64,
    /// Answers accepted.
    pub accepted: u64,
    /// Duplicate answers ignored.
    pub duplicates: u64,
    /// Stale answers ignored.
    pub stale: u64,
}

/// The plant's lockstep state: the latest frame, whether it is answered, when it last went out.
#[derive(Debug, Clone, Default)]
pub struct LockstepServer {
    latest: Option<u64>,
    answered: bool,
    last_sent: Option<Instant>,
    counters: ServerCounters,
}

impl LockstepServer {
    /// Nothing published yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records that a new frame with `time_usec` was sent at `now`.
    pub fn publish(&mut self, time_usec: u64, now: Instant) {
        self.latest = Some(time_usec);
        self.answered = false;
        self.last_sent = Some(now);
        self.counters.frames += 1;
    }

    /// Judges an answer carrying `time_usec`; accepts each frame's answer exactly once.
    pub fn on_answer(&mut self, time_usec: u64) -> AnswerVerdict {
        let verdict = match self.latest {
            Some(latest) if latest == time_usec && !self.answered => AnswerVerdict::Accepted,
            Some(latest) if latest == time_usec => AnswerVerdict::Duplicate,
            _ => AnswerVerdict::Stale,
        };
        match verdict {
            AnswerVerdict::Accepted => {
                self.answered = true;
                self.counters.accepted += 1;
            }
            AnswerVerdict::Duplicate => self.counters.duplicates += 1,
            AnswerVerdict::Stale => self.counters.stale += 1,
        }
        verdict
    }

    /// True when the plant may step and publish the next frame: none yet, or the latest answered.
    pub fn can_advance(&self) -> bool {
        self.latest.is_none() || self.answered
    }

    /// The latest frame's `time_usec`.
    pub fn latest(&self) -> Option<u64> {
        self.latest
    }

    /// True once the latest frame has waited [`RESEND_AFTER`] unanswered since it last went out.
    pub fn should_resend(&self, now: Instant) -> bool {
        match self.last_sent {
            Some(sent) if !self.answered => now.saturating_duration_since(sent) >= RESEND_AFTER,
            _ => false,
        }
    }

    /// Records that the latest frame was sent again at `now`.
    pub fn mark_sent(&mut self, now: Instant) {
        self.last_sent = Some(now);
        self.counters.resends += 1;
    }

    /// What has been counted so far.
    pub fn counters(&self) -> ServerCounters {
        self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t0: Instant, ms: u64) -> Instant {
        t0 + Duration::from_millis(ms)
    }

    #[test]
    fn accepts_the_latest_answer_once() {
        let t0 = Instant::now();
        let mut s = LockstepServer::new();
        assert!(s.can_advance());
        assert_eq!(s.on_answer(4000), AnswerVerdict::Stale, "nothing published");
        s.publish(4000, t0);
        assert!(!s.can_advance());
        assert_eq!(s.on_answer(0), AnswerVerdict::Stale);
        assert_eq!(
            s.on_answer(8000),
            AnswerVerdict::Stale,
            "a future frame is not ours"
        );
        assert_eq!(s.on_answer(4000), AnswerVerdict::Accepted);
        assert!(s.can_advance());
        assert_eq!(s.on_answer(4000), AnswerVerdict::Duplicate);
        s.publish(8000, at(t0, 4));
        assert_eq!(
            s.on_answer(4000),
            AnswerVerdict::Stale,
            "answer to the previous frame"
        );
        assert_eq!(s.on_answer(8000), AnswerVerdict::Accepted);
        let c = s.counters();
        assert_eq!((c.frames, c.accepted, c.duplicates, c.stale), (2, 2, 1, 4));
    }

    #[test]
    fn resends_after_20_ms_of_silence_only_while_unanswered() {
        let t0 = Instant::now();
        let mut s = LockstepServer::new();
        assert!(!s.should_resend(at(t0, 100)), "nothing to resend");
        s.publish(4000, t0);
        assert!(!s.should_resend(at(t0, 19)));
        assert!(s.should_resend(at(t0, 20)));
        s.mark_sent(at(t0, 21));
        assert!(
            !s.should_resend(at(t0, 40)),
            "silence counts from the resend"
        );
        assert!(s.should_resend(at(t0, 41)));
        assert_eq!(s.on_answer(4000), AnswerVerdict::Accepted);
        assert!(
            !s.should_resend(at(t0, 500)),
            "answered frames are not resent"
        );
        assert_eq!(s.counters().resends, 1);
    }

    #[test]
    fn an_instant_before_the_send_never_triggers_a_resend() {
        let t0 = Instant::now();
        let mut s = LockstepServer::new();
        s.publish(1, at(t0, 50));
        assert!(!s.should_resend(t0));
    }
}
