//! A rate- and acceleration-limited follower for quantities whose target moves while they
//! are flown: the heading (rate MPC_YAWRAUTO_MAX) and the landing descent speed (rate = the
//! vertical acceleration limit, acceleration = the jerk limit).

use std::f64::consts::{PI, TAU};

/// The longest internal step, s: any caller's dt gives the same curve to within this.
const MAX_STEP_S: f64 = 0.02;
/// The longest gap integrated at all, s (a caller that stalls longer resumes from where it
/// was rather than replaying the gap).
const MAX_GAP_S: f64 = 1.0;

/// A value and its rate, following a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Follower {
    pub value: f64,
    pub rate: f64,
    /// An angle: the error is wrapped to (−π, π] and the value kept there.
    angle: bool,
}

impl Follower {
    /// A follower of a plain quantity.
    pub fn new(value: f64, rate: f64) -> Self {
        Self {
            value,
            rate,
            angle: false,
        }
    }

    /// A follower of an angle, rad.
    pub fn angle(value: f64, rate: f64) -> Self {
        Self {
            value: wrap(value),
            rate,
            angle: true,
        }
    }

    /// Move toward `target` for `dt_s` with |rate| ≤ `rate_max` and |d rate/dt| ≤
    /// `accel_max`, arriving without overshoot: each internal step asks for the largest
    /// rate from which braking at `accel_max` still stops within the error left after the
    /// step (trapezoidal integration, which is exact for a constant acceleration).
    pub fn update(&mut self, target: f64, dt_s: f64, rate_max: f64, accel_max: f64) {
        if !(target.is_finite() && dt_s > 0.0 && rate_max > 0.0 && accel_max > 0.0) {
            return;
        }
        let a = accel_max;
        let mut left = dt_s.min(MAX_GAP_S);
        while left > 1e-9 {
            let h = left.min(MAX_STEP_S);
            left -= h;
            let mut err = target - self.value;
            if self.angle {
                err = wrap(err);
            }
            if err.abs() <= a * h * h / 2.0 && self.rate.abs() <= a * h {
                // Within one step's reach of resting on the target: settle there (no
                // limit cycle of rounding-sized overshoots).
                self.value = if self.angle { wrap(target) } else { target };
                self.rate = 0.0;
                continue;
            }
            // In the frame where the error is positive: r²/2a + r·h/2 = e − r0·h/2.
            let sigma = if err < 0.0 { -1.0 } else { 1.0 };
            let (e, r0) = (err.abs(), sigma * self.rate);
            let room = (e - r0 * h / 2.0).max(0.0);
            let want = (a * (-h / 2.0 + (h * h / 4.0 + 2.0 * room / a).sqrt())).min(rate_max);
            let r = r0 + (want - r0).clamp(-a * h, a * h);
            self.value += sigma * 0.5 * (r0 + r) * h;
            self.rate = sigma * r;
            if self.angle {
                self.value = wrap(self.value);
            }
        }
    }
}

/// An angle in (−π, π].
pub(crate) fn wrap(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_the_short_way_within_rate_and_acceleration() {
        let mut f = Follower::angle(170f64.to_radians(), 0.0);
        let target = -170f64.to_radians();
        let (rate_max, acc) = (45f64.to_radians(), 60f64.to_radians());
        let mut prev = f;
        for _ in 0..200 {
            f.update(target, 0.01, rate_max, acc);
            assert!(
                f.rate.abs() <= rate_max + 1e-12 && f.rate >= -1e-3,
                "short way: {f:?}"
            );
            assert!((f.rate - prev.rate).abs() <= acc * 0.01 + 1e-12);
            prev = f;
        }
        assert!(wrap(f.value - target).abs() < 1e-6, "{}", f.value);
        assert!(f.rate.abs() < 1e-6);
    }

    #[test]
    fn any_dt_gives_the_same_curve() {
        let (mut a, mut b) = (Follower::new(0.0, 0.0), Follower::new(0.0, 0.0));
        for _ in 0..100 {
            a.update(-1.5, 0.004, 1.0, 3.0);
        }
        for _ in 0..4 {
            b.update(-1.5, 0.1, 1.0, 3.0);
        }
        assert!((a.value - b.value).abs() < 0.02 && (a.rate - b.rate).abs() < 0.05);
        b.update(f64::NAN, 0.1, 1.0, 3.0);
        assert!(b.value.is_finite());
        b.update(-1.5, 1e6, 1.0, 3.0);
        assert!(b.value.is_finite());
    }

    #[test]
    fn wraps_into_the_half_open_interval() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        assert!((wrap(0.5) - 0.5).abs() < 1e-15);
    }
}
