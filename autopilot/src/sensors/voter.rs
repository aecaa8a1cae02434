//! Voting between redundant IMUs, as PX4's sensors module does: every frame the gyro and
//! the accelerometer each fly on one instance, the *selected* one, and an instance is
//! judged failed — and the selection moves to a healthy one — from what the instances show:
//!
//! - **three or more**: the majority. An instance that agrees with no other while two
//!   others agree ([`Limits::agree`]) is outvoted on that frame.
//! - **two** that disagree: the one with evidence against it (stuck: repeating itself bit
//!   for bit; erratic: jumping or reading beyond what the airframe can do; or already
//!   excluded on the frame before) is excluded; with evidence against both or neither,
//!   the selected one stays (nothing says the other is better).
//! - **one**, in the air clear of the ground (gear contact makes jumps no flight does):
//!   the same evidence, the same stuck run, and stuck only while the commands would have
//!   moved its reading (the instance is all there is).
//! - any number: an instance repeating itself for [`STALE_FRAMES`] while another of its kind
//!   does not is stuck, even while it still agrees (a stuck gyro in a steady hover).
//!
//! An excluded instance is not flown on for that frame; excluded on [`FAIL_FRAMES`] frames in
//! a row it is failed, said once, and not used again until it has agreed (or, alone, been
//! plausible) for [`BACK_AFTER_US`]. An instance that delivered and then went silent for
//! [`SILENT_US`] is failed too. Pure: the time comes with each frame; never the plant's truth.

use airframe::MAX_IMUS;
use nalgebra::Vector3;

use super::watch::{Limits, Watch};
use crate::hysteresis::Sustained;

/// Excluded on this many frames in a row: failed (12 ms at 250 Hz).
pub const FAIL_FRAMES: u32 = 3;
/// Repeating itself on this many frames while another instance does not: stuck (40 ms at
/// 250 Hz; a healthy default-noise gyro repeats on 1 % of frames, ten in a row never).
pub const STALE_FRAMES: u32 = 10;
/// Two instances that disagree: repeating itself this often counts against one.
const REPEATS_SUSPECT: u32 = 2;
/// Delivered, then nothing for this long: failed, µs.
pub const SILENT_US: u64 = 20_000;
/// A failed instance that agrees again for this long is taken back (not re-selected), µs.
pub const BACK_AFTER_US: u64 = 1_000_000;

/// Why an instance was judged failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuFault {
    /// Its samples stopped coming.
    Silent,
    /// It repeats one reading.
    Stuck,
    /// Jumps or readings no flight makes.
    Erratic,
    /// It disagreed with the others, who agreed.
    Outvoted,
}

impl ImuFault {
    /// The word a notice uses.
    pub fn word(self) -> &'static str {
        match self {
            ImuFault::Silent => "silent",
            ImuFault::Stuck => "stuck",
            ImuFault::Erratic => "erratic",
            ImuFault::Outvoted => "outvoted",
        }
    }
}

/// Something the voter decided, for the commander to say.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VoteEvent {
    /// Instance `instance` (0-based) failed; `now_using` is the instance flown on from now
    /// (`None`: none left).
    Failed {
        instance: usize,
        why: ImuFault,
        now_using: Option<usize>,
    },
    /// A failed instance agrees again (it stays a spare; the selection does not move back).
    Back { instance: usize },
}

/// What the vehicle is doing, for the evidence that depends on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VoteContext {
    /// In the air and clear of the ground.
    pub airborne: bool,
    /// What the vehicle commanded since the reading flown on last changed would have
    /// changed it: what tells a stuck instance from a vehicle truly holding still (a
    /// noise-free gyro in a level climb reads exactly zero for as long as it lasts), when it
    /// is alone.
    pub expects_change: bool,
}

/// The vote of one kind of triad (the gyros, or the accelerometers) across the IMUs.
#[derive(Debug, Clone)]
pub struct GroupVoter {
    limits: Limits,
    watch: [Watch; MAX_IMUS],
    /// Instances that have sent a message.
    seen: [bool; MAX_IMUS],
    failed: [Option<ImuFault>; MAX_IMUS],
    /// Consecutive frames excluded, and why the latest exclusion was.
    excluded_run: [u32; MAX_IMUS],
    excluded_why: [ImuFault; MAX_IMUS],
    /// A failed instance's present run of agreement.
    good: [Sustained; MAX_IMUS],
    selected: usize,
    events: Vec<VoteEvent>,
}

impl GroupVoter {
    /// A voter judging by `limits`, flying on instance 0 until told otherwise.
    pub fn new(limits: Limits) -> Self {
        Self {
            limits,
            watch: [Watch::default(); MAX_IMUS],
            seen: [false; MAX_IMUS],
            failed: [None; MAX_IMUS],
            excluded_run: [0; MAX_IMUS],
            excluded_why: [ImuFault::Outvoted; MAX_IMUS],
            good: [Sustained::default(); MAX_IMUS],
            selected: 0,
            events: Vec::new(),
        }
    }

    /// Take this frame's samples: `samples[i]` is `None` when instance i's message did not
    /// come, `Some(None)` when it came without this kind's sample.
    pub fn observe(&mut self, now_us: u64, samples: &[Option<Option<Vector3<f64>>>; MAX_IMUS]) {
        for (i, s) in samples.iter().enumerate() {
            self.seen[i] |= s.is_some();
            // An instance never heard from has nothing to judge: its watch stays empty.
            if self.seen[i] {
                self.watch[i].sample(now_us, s.flatten(), &self.limits);
            }
        }
    }

    /// Whether the reading flown on changed on the latest frame.
    pub fn changed(&self) -> bool {
        self.watch[self.selected].repeats == 0
    }

    /// The instance flown on (0-based).
    pub fn selected(&self) -> usize {
        self.selected
    }

    /// How many instances have sent a message.
    pub fn count(&self) -> usize {
        self.seen.iter().rposition(|&s| s).map_or(0, |i| i + 1)
    }

    /// Whether instance `i` has delivered a sample and is not failed.
    pub fn healthy(&self, i: usize) -> bool {
        i < MAX_IMUS && self.watch[i].silent_us(0).is_some() && self.failed[i].is_none()
    }

    /// Whether every instance that delivered has failed.
    pub fn all_failed(&self) -> bool {
        (0..MAX_IMUS).all(|i| !self.healthy(i)) && self.count() > 0
    }

    /// What the voter decided since the last call, oldest first.
    pub fn take_events(&mut self) -> std::vec::Drain<'_, VoteEvent> {
        self.events.drain(..)
    }

    /// The vote on the frame at `now_us` (after [`GroupVoter::observe`]): the sample to fly
    /// on, `None` when no instance has one it can trust.
    pub fn vote(&mut self, now_us: u64, ctx: VoteContext) -> Option<Vector3<f64>> {
        // Instances past the last one heard from have no sample, cannot be excluded or
        // failed, and are skipped (a vehicle with one IMU votes on one).
        let n = self.count();
        self.fail_silent(now_us, n);
        let mut value = [None; MAX_IMUS];
        for (i, v) in value.iter_mut().enumerate().take(n) {
            if self.healthy(i) {
                *v = self.watch[i].value_at(now_us);
            }
        }
        let excluded = self.exclusions(&value, ctx);
        for (i, excluded) in excluded.iter().enumerate().take(n) {
            match *excluded {
                Some(why) => {
                    self.excluded_run[i] += 1;
                    self.excluded_why[i] = why;
                    if self.excluded_run[i] >= FAIL_FRAMES {
                        self.fail(i, why);
                    }
                }
                None => self.excluded_run[i] = 0,
            }
        }
        let flown = self.flown(&value, &excluded);
        self.take_back(now_us, &flown, n);
        flown
    }

    /// Fail every instance of the first `n` silent for too long.
    fn fail_silent(&mut self, now_us: u64, n: usize) {
        for i in 0..n {
            let silent = self.watch[i]
                .silent_us(now_us)
                .is_some_and(|us| us >= SILENT_US);
            if self.healthy(i) && silent {
                self.fail(i, ImuFault::Silent);
            }
        }
    }

    /// Which of this frame's samples not to fly on, and why.
    fn exclusions(
        &self,
        value: &[Option<Vector3<f64>>; MAX_IMUS],
        ctx: VoteContext,
    ) -> [Option<ImuFault>; MAX_IMUS] {
        let mut out = [None; MAX_IMUS];
        let (mut present, mut n) = ([0; MAX_IMUS], 0);
        for i in (0..MAX_IMUS).filter(|&i| value[i].is_some()) {
            present[n] = i;
            n += 1;
        }
        let present = &present[..n];
        let agree = |i: usize, j: usize| match (value[i], value[j]) {
            (Some(a), Some(b)) => (a - b).amax() <= self.limits.agree,
            _ => false,
        };
        let w = &self.watch;
        let evidence = |i: usize| {
            if w[i].repeats >= REPEATS_SUSPECT {
                Some(ImuFault::Stuck)
            } else if w[i].jumped || w[i].wild {
                Some(ImuFault::Erratic)
            } else if self.excluded_run[i] > 0 {
                Some(self.excluded_why[i])
            } else {
                None
            }
        };
        match present {
            [] => {}
            [i] => {
                let i = *i;
                let stuck = w[i].repeats >= STALE_FRAMES && ctx.expects_change;
                if ctx.airborne && (stuck || w[i].jumped || w[i].wild) {
                    out[i] = Some(if stuck {
                        ImuFault::Stuck
                    } else {
                        ImuFault::Erratic
                    });
                }
            }
            [a, b] => {
                let (a, b) = (*a, *b);
                if !agree(a, b) {
                    match (evidence(a), evidence(b)) {
                        (Some(why), None) => out[a] = Some(why),
                        (None, Some(why)) => out[b] = Some(why),
                        _ => {}
                    }
                }
            }
            many => {
                for &i in many {
                    let alone = many.iter().all(|&j| j == i || !agree(i, j));
                    let others_agree = many
                        .iter()
                        .any(|&j| j != i && many.iter().any(|&k| k != i && k != j && agree(j, k)));
                    if alone && others_agree {
                        out[i] = Some(evidence(i).unwrap_or(ImuFault::Outvoted));
                    }
                }
            }
        }
        // Stuck while another moves, agreeing or not.
        for &i in present {
            let other_moves = present
                .iter()
                .any(|&j| j != i && w[j].repeats < REPEATS_SUSPECT);
            if w[i].repeats >= STALE_FRAMES && other_moves {
                out[i] = Some(ImuFault::Stuck);
            }
        }
        out
    }

    /// Instance `i` failed: said, and the selection moved off it.
    fn fail(&mut self, i: usize, why: ImuFault) {
        if self.failed[i].is_some() {
            return;
        }
        self.failed[i] = Some(why);
        self.good[i].reset();
        if self.selected == i
            && let Some(j) = (0..MAX_IMUS).find(|&j| self.healthy(j))
        {
            self.selected = j;
        }
        let now_using = self.healthy(self.selected).then_some(self.selected);
        self.events.push(VoteEvent::Failed {
            instance: i,
            why,
            now_using,
        });
    }

    /// The sample to fly on: the selected instance's, else the first other one not excluded.
    fn flown(
        &self,
        value: &[Option<Vector3<f64>>; MAX_IMUS],
        excluded: &[Option<ImuFault>; MAX_IMUS],
    ) -> Option<Vector3<f64>> {
        let usable = |i: usize| excluded[i].is_none() && self.healthy(i);
        std::iter::once(self.selected)
            .chain(0..MAX_IMUS)
            .find(|&i| usable(i) && value[i].is_some())
            .and_then(|i| value[i])
    }

    /// Take back a failed instance of the first `n` once it has agreed with what is flown
    /// (or, with nothing else flown, been plausible) without repeating itself for
    /// [`BACK_AFTER_US`].
    fn take_back(&mut self, now_us: u64, flown: &Option<Vector3<f64>>, n: usize) {
        for i in 0..n {
            if self.failed[i].is_none() {
                continue;
            }
            let w = &self.watch[i];
            let fits = match (w.value_at(now_us), flown) {
                (Some(v), Some(f)) => (v - f).amax() <= self.limits.agree,
                (Some(_), None) => true,
                (None, _) => false,
            };
            let clean = fits && w.repeats < REPEATS_SUSPECT && !w.jumped && !w.wild;
            if self.good[i].update(clean, now_us, BACK_AFTER_US) {
                self.failed[i] = None;
                self.excluded_run[i] = 0;
                self.good[i].reset();
                if !self.healthy(self.selected) {
                    self.selected = i;
                }
                self.events.push(VoteEvent::Back { instance: i });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::watch::{ACCEL_LIMITS, GYRO_LIMITS};
    use super::*;

    const FRAME_US: u64 = 4000;
    const FLYING: VoteContext = VoteContext {
        airborne: true,
        expects_change: true,
    };

    /// A healthy reading at frame `k`: a slow manoeuvre with a little noise of its own per
    /// instance.
    fn truth(k: u64, instance: usize) -> Vector3<f64> {
        let s = k as f64 * 0.004;
        let wobble = 1e-3 * ((k * 7 + instance as u64 * 13) % 11) as f64;
        Vector3::new(0.5 * (3.0 * s).sin() + wobble, 0.2 * s.cos(), -0.1 - wobble)
    }

    /// Run `frames` frames of `n` instances, instance 0 broken by `broken` from frame 100:
    /// the frame each event came on, and every flown value's largest error.
    fn run(
        n: usize,
        frames: u64,
        broken: impl Fn(u64, Vector3<f64>, Vector3<f64>) -> Option<Vector3<f64>>,
        ctx: VoteContext,
    ) -> (Vec<(u64, VoteEvent)>, f64, GroupVoter) {
        let mut v = GroupVoter::new(GYRO_LIMITS);
        let (mut events, mut worst) = (Vec::new(), 0.0f64);
        let mut stuck = Vector3::zeros();
        for k in 0..frames {
            let mut samples = [None; MAX_IMUS];
            for (i, s) in samples.iter_mut().enumerate().take(n) {
                let healthy = truth(k, i);
                *s = Some(if i == 0 && k >= 100 {
                    broken(k, healthy, stuck)
                } else {
                    if i == 0 {
                        stuck = healthy;
                    }
                    Some(healthy)
                });
            }
            v.observe(k * FRAME_US, &samples);
            let flown = v.vote(k * FRAME_US, ctx);
            if let Some(f) = flown {
                worst = worst.max((f - truth(k, 0)).amax());
            }
            events.extend(v.take_events().map(|e| (k, e)));
        }
        (events, worst, v)
    }

    fn garbage(k: u64) -> Vector3<f64> {
        // A fixed, wide scatter standing in for the plant's uniform draws.
        let u = |m: u64| ((k * m) % 1000) as f64 / 1000.0 * 70.0 - 35.0;
        Vector3::new(u(7919), u(104_729), u(1_299_709))
    }

    #[test]
    fn healthy_instances_never_fail_whatever_their_number() {
        for n in 1..=MAX_IMUS {
            let (events, worst, v) = run(n, 2000, |_, h, _| Some(h), FLYING);
            assert!(events.is_empty(), "{n} IMUs: {events:?}");
            assert!(worst < 0.02 && v.selected() == 0 && v.count() == n);
        }
    }

    #[test]
    fn a_stuck_or_garbage_first_instance_is_voted_out_within_0_1_s() {
        let stuck = |_, _, s| Some(s);
        let wild = |k, _, _| Some(garbage(k));
        for n in [2, 3, 4] {
            for (name, why) in [("stuck", ImuFault::Stuck), ("garbage", ImuFault::Erratic)] {
                let (events, worst, v) = if name == "stuck" {
                    run(n, 400, stuck, FLYING)
                } else {
                    run(n, 400, wild, FLYING)
                };
                let Some((
                    k,
                    VoteEvent::Failed {
                        instance,
                        why: got,
                        now_using,
                    },
                )) = events.first().copied()
                else {
                    panic!("{n} IMUs, {name}: failed: {events:?}");
                };
                assert_eq!((instance, now_using), (0, Some(1)), "{n} {name}");
                // Garbage is never flown: the error stays a stuck reading's few frames.
                let after_ms = (k - 100) * 4;
                println!(
                    "{n} IMUs, {name}: failed after {after_ms} ms ({got:?}), worst {worst:.3}"
                );
                assert!(after_ms <= 100, "{n} {name}: {after_ms} ms");
                assert!(worst < 0.1, "{n} {name}: flown error {worst}");
                assert!(n > 2 || got == why, "{n} {name}: {got:?}");
                assert_eq!(events.len(), 1);
                assert!(!v.healthy(0) && v.selected() == 1);
            }
        }
    }

    #[test]
    fn a_silent_instance_fails_and_one_that_agrees_again_is_taken_back() {
        let (events, _, v) = run(2, 700, |k, h, _| (k >= 400).then_some(h), FLYING);
        assert_eq!(
            events,
            vec![
                (
                    104,
                    VoteEvent::Failed {
                        instance: 0,
                        why: ImuFault::Silent,
                        now_using: Some(1)
                    }
                ),
                (650, VoteEvent::Back { instance: 0 })
            ]
        );
        assert_eq!(v.selected(), 1, "a spare again, not flown on");
    }

    #[test]
    fn one_instance_is_judged_only_in_the_air() {
        let wild = |k, _, _| Some(garbage(k));
        let (events, _, _) = run(1, 300, wild, FLYING);
        assert!(
            matches!(
                events.first(),
                Some((
                    102,
                    VoteEvent::Failed {
                        instance: 0,
                        why: ImuFault::Erratic,
                        now_using: None
                    }
                ))
            ),
            "{events:?}"
        );
        let ground = VoteContext {
            airborne: false,
            expects_change: true,
        };
        assert!(run(1, 300, wild, ground).0.is_empty());
        // Stuck alone: only while the commands would have moved it.
        let stuck = |_, _, s| Some(s);
        let (events, _, _) = run(1, 300, stuck, FLYING);
        let k = events.first().map(|e| e.0).expect("stuck alone fails");
        assert!((k - 100) * 4 <= 200, "{k}");
        let still = VoteContext {
            airborne: true,
            expects_change: false,
        };
        assert!(run(1, 300, stuck, still).0.is_empty());
    }

    #[test]
    fn accelerometer_limits_hold_a_garbage_accelerometer_out() {
        let mut v = GroupVoter::new(ACCEL_LIMITS);
        for k in 0..50u64 {
            let g = Vector3::new(0.0, 0.01 * k as f64, -9.8);
            let bad = if k >= 10 { garbage(k) * 4.5 } else { g };
            v.observe(k * FRAME_US, &[Some(Some(bad)), Some(Some(g)), None, None]);
            let flown = v.vote(k * FRAME_US, FLYING).unwrap();
            assert!((flown - g).amax() < 1e-9, "frame {k}: {flown:?}");
        }
        assert!(!v.healthy(0) && v.healthy(1));
    }
}
