//! One-dimensional jerk-limited motion: a start state and a list of constant-jerk pieces,
//! evaluated exactly (piecewise cubic), so any dt sees the same curve. Every along-track
//! motion the navigator flies (a leg, a brake) is one of these.

/// A stretch of constant jerk.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    dt_s: f64,
    jerk: f64,
}

/// Acceleration and jerk bounds of one motion, both > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub acc: f64,
    pub jerk: f64,
}

/// Distance, velocity, acceleration and jerk at one instant (along the motion's axis).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Kin {
    pub s: f64,
    pub v: f64,
    pub a: f64,
    pub j: f64,
}

impl Kin {
    /// This state `dt_s` later under constant `jerk`.
    fn after(self, dt_s: f64, jerk: f64) -> Kin {
        let (t, t2, t3) = (dt_s, dt_s * dt_s, dt_s * dt_s * dt_s);
        Kin {
            s: self.s + self.v * t + self.a * t2 / 2.0 + jerk * t3 / 6.0,
            v: self.v + self.a * t + jerk * t2 / 2.0,
            a: self.a + jerk * t,
            j: jerk,
        }
    }
}

/// A motion from `start` through its pieces; after the last piece it coasts at its final
/// velocity with no acceleration.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Profile {
    start: Kin,
    pieces: Vec<Piece>,
    end: Kin,
    duration_s: f64,
    /// How long the speed-up at the start and the slow-down at the end last, s.
    accel_s: f64,
    decel_s: f64,
}

impl Profile {
    fn new(start: Kin, pieces: Vec<Piece>, accel_s: f64, decel_s: f64) -> Profile {
        let pieces: Vec<Piece> = pieces
            .into_iter()
            .filter(|p| p.dt_s > 0.0 && p.dt_s.is_finite())
            .collect();
        let mut end = start;
        for p in &pieces {
            end = end.after(p.dt_s, p.jerk);
        }
        // What is left of the acceleration is rounding; a motion ends at rest or cruising.
        end.a = 0.0;
        end.j = 0.0;
        if end.v.abs() < 1e-9 {
            end.v = 0.0;
        }
        let duration_s = pieces.iter().map(|p| p.dt_s).sum();
        Profile {
            start,
            pieces,
            end,
            duration_s,
            accel_s: accel_s.min(duration_s),
            decel_s: decel_s.min(duration_s),
        }
    }

    /// From rest at 0, reach `v_peak`, cruise, stop after `length_m`; the speed-up obeys
    /// `accel`, the slow-down `decel`. The peak is the cruise speed if the leg is long enough.
    pub fn rest_to_rest(length_m: f64, v_cruise: f64, accel: Bounds, decel: Bounds) -> Profile {
        let rest = Kin::default();
        if !(length_m > 1e-9 && v_cruise > 1e-9) {
            return Profile::new(rest, Vec::new(), 0.0, 0.0);
        }
        // From rest the slowest motion (none at all) always fits.
        Profile::moving_to_rest(0.0, 0.0, length_m, v_cruise, accel, decel)
            .unwrap_or_else(|| Profile::new(rest, Vec::new(), 0.0, 0.0))
    }

    /// From velocity `v0` and acceleration `a0` at 0, change speed to `v_cruise`, cruise, and
    /// stop after `length_m`; the change obeys `accel`, the stop `decel`. The cruise speed is
    /// lowered when the length is too short for it; None when even stopping at once (within
    /// `accel`) runs past `length_m`.
    pub fn moving_to_rest(
        v0: f64,
        a0: f64,
        length_m: f64,
        v_cruise: f64,
        accel: Bounds,
        decel: Bounds,
    ) -> Option<Profile> {
        if !(length_m.is_finite() && v0.is_finite() && a0.is_finite() && v_cruise > 1e-9) {
            return None;
        }
        let ramps = |v: f64| {
            let change = velocity_change(v0, a0, v, accel);
            let down = velocity_change(v, 0.0, 0.0, decel);
            let d = distance_from(&change, v0, a0) + distance(&down, v);
            (change, down, d)
        };
        if ramps(0.0).2 > length_m + 1e-9 {
            return None;
        }
        let (mut change, mut down, mut d) = ramps(v_cruise);
        let mut v_peak = v_cruise;
        if d > length_m {
            // The distance grows with the speed cruised at; the slowest (0: stop at once) fits.
            let (mut lo, mut hi) = (0.0, v_cruise);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if ramps(mid).2 > length_m {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            v_peak = lo;
            (change, down, d) = ramps(lo);
        }
        let accel_s: f64 = change.iter().map(|p| p.dt_s).sum();
        let decel_s: f64 = down.iter().map(|p| p.dt_s).sum();
        let mut pieces = change;
        if v_peak > 1e-9 && length_m > d {
            pieces.push(Piece {
                dt_s: (length_m - d) / v_peak,
                jerk: 0.0,
            });
        }
        pieces.extend(down);
        let start = Kin {
            s: 0.0,
            v: v0,
            a: a0,
            j: 0.0,
        };
        Some(Profile::new(start, pieces, accel_s, decel_s))
    }

    /// From velocity `v0` and acceleration `a0` at 0, come to rest as fast as `bounds` allow.
    pub fn stop(v0: f64, a0: f64, bounds: Bounds) -> Profile {
        let start = Kin {
            s: 0.0,
            v: v0,
            a: a0,
            j: 0.0,
        };
        let pieces = velocity_change(v0, a0, 0.0, bounds);
        let decel_s = pieces.iter().map(|p| p.dt_s).sum();
        Profile::new(start, pieces, 0.0, decel_s)
    }

    /// The state `t_s` after the start (before it: the start state, at rest in time).
    pub fn at(&self, t_s: f64) -> Kin {
        if t_s.is_nan() || t_s <= 0.0 {
            return Kin {
                j: 0.0,
                ..self.start
            };
        }
        let mut k = self.start;
        let mut left = t_s;
        for p in &self.pieces {
            if left <= p.dt_s {
                return k.after(left, p.jerk);
            }
            k = k.after(p.dt_s, p.jerk);
            left -= p.dt_s;
        }
        if self.end.v == 0.0 {
            return self.end;
        }
        Kin {
            s: self.end.s + self.end.v * left,
            ..self.end
        }
    }

    /// How long the pieces last, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The state after the last piece.
    pub fn end(&self) -> Kin {
        self.end
    }

    /// How long the speed-up at the start lasts, s.
    pub fn accel_time_s(&self) -> f64 {
        self.accel_s
    }

    /// How long the slow-down at the end lasts, s.
    pub fn decel_time_s(&self) -> f64 {
        self.decel_s
    }
}

/// Distance covered by `pieces` from velocity `v0` at zero acceleration.
fn distance(pieces: &[Piece], v0: f64) -> f64 {
    distance_from(pieces, v0, 0.0)
}

/// Distance covered by `pieces` from velocity `v0` and acceleration `a0`.
fn distance_from(pieces: &[Piece], v0: f64, a0: f64) -> f64 {
    let mut k = Kin {
        v: v0,
        a: a0,
        ..Kin::default()
    };
    for p in pieces {
        k = k.after(p.dt_s, p.jerk);
    }
    k.s
}

/// The time-optimal jerk-limited pieces from (`v0`, `a0`) to velocity `v1` at zero
/// acceleration: jerk toward a peak acceleration, hold it, jerk back to zero. When the
/// present acceleration alone already carries past `v1`, it is first taken to zero and the
/// overshoot is then undone.
fn velocity_change(v0: f64, a0: f64, v1: f64, bounds: Bounds) -> Vec<Piece> {
    let mut out = Vec::with_capacity(4);
    push_velocity_change(&mut out, v0, a0, v1, bounds, true);
    out
}

fn push_velocity_change(
    out: &mut Vec<Piece>,
    v0: f64,
    a0: f64,
    v1: f64,
    bounds: Bounds,
    may_recurse: bool,
) {
    let (a_max, j) = (bounds.acc, bounds.jerk);
    let dv = v1 - v0;
    let sigma = if dv > 0.0 {
        1.0
    } else if dv < 0.0 {
        -1.0
    } else if a0 != 0.0 {
        -a0.signum()
    } else {
        return;
    };
    // In the frame where the velocity must grow: b0 is the acceleration helping.
    let b0 = (sigma * a0).clamp(-a_max, a_max);
    let delta = dv.abs();
    if b0 > 0.0 && b0 * b0 / (2.0 * j) >= delta {
        let t = b0 / j;
        out.push(Piece {
            dt_s: t,
            jerk: -sigma * j,
        });
        let v_mid = v0 + sigma * b0 * b0 / (2.0 * j);
        if may_recurse && (v_mid - v1).abs() > 1e-12 {
            push_velocity_change(out, v_mid, 0.0, v1, bounds, false);
        }
        return;
    }
    // Without a hold the gain is (2·bp² − b0²)/(2j).
    let mut bp = ((2.0 * j * delta + b0 * b0) / 2.0).sqrt();
    let mut hold = 0.0;
    if bp > a_max {
        bp = a_max;
        hold = (delta - (a_max * a_max - b0 * b0) / (2.0 * j) - a_max * a_max / (2.0 * j)) / a_max;
    }
    out.push(Piece {
        dt_s: (bp - b0) / j,
        jerk: sigma * j,
    });
    out.push(Piece {
        dt_s: hold.max(0.0),
        jerk: 0.0,
    });
    out.push(Piece {
        dt_s: bp / j,
        jerk: -sigma * j,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: Bounds = Bounds {
        acc: 3.0,
        jerk: 4.0,
    };

    /// Samples every ms: (max |a|, max |jerk| of the pieces, max velocity and acceleration
    /// jumps between samples).
    fn sample(p: &Profile) -> (f64, f64, f64, f64) {
        let (mut a_max, mut j_max, mut dv, mut da) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut prev = p.at(0.0);
        let n = ((p.duration_s() + 1.0) * 1000.0) as usize;
        for i in 1..=n {
            let k = p.at(i as f64 * 1e-3);
            a_max = a_max.max(k.a.abs());
            j_max = j_max.max(k.j.abs());
            dv = dv.max((k.v - prev.v).abs());
            da = da.max((k.a - prev.a).abs());
            prev = k;
        }
        (a_max, j_max, dv, da)
    }

    #[test]
    fn a_long_leg_cruises_and_stops_at_its_end_within_its_limits() {
        let p = Profile::rest_to_rest(20.0, 5.0, B, B);
        let end = p.at(p.duration_s() + 3.0);
        assert!((end.s - 20.0).abs() < 1e-9 && end.v == 0.0 && end.a == 0.0);
        let mid = p.at(p.duration_s() / 2.0);
        assert!((mid.v - 5.0).abs() < 1e-9, "cruising at {}", mid.v);
        let (a, j, dv, da) = sample(&p);
        assert!(a <= 3.0 + 1e-9 && j <= 4.0 + 1e-9, "a {a} j {j}");
        // Continuous: over 1 ms the velocity moves by at most a·dt, the acceleration by j·dt.
        assert!(dv <= 3.0e-3 + 1e-9 && da <= 4.0e-3 + 1e-9);
        // Speeding up 0 → 5 m/s at 3 m/s² and 4 m/s³ takes 5/3 + 3/4 s.
        assert!((p.accel_time_s() - (5.0 / 3.0 + 0.75)).abs() < 1e-9);
    }

    #[test]
    fn a_short_leg_peaks_below_cruise_and_still_ends_exactly() {
        for length in [0.01, 0.5, 2.0, 5.0] {
            let p = Profile::rest_to_rest(
                length,
                5.0,
                B,
                Bounds {
                    acc: 2.0,
                    jerk: 3.0,
                },
            );
            let end = p.end();
            assert!((end.s - length).abs() < 1e-7, "{length}: {}", end.s);
            let v_peak = (0..1000)
                .map(|i| p.at(p.duration_s() * i as f64 / 1000.0).v)
                .fold(0.0, f64::max);
            assert!(v_peak < 5.0 && v_peak > 0.0);
            let (a, j, _, _) = sample(&p);
            assert!(a <= 3.0 + 1e-9 && j <= 4.0 + 1e-9);
        }
    }

    #[test]
    fn stops_from_any_velocity_and_acceleration_without_jumps() {
        for (v0, a0) in [
            (5.0, 0.0),
            (5.0, 2.5),
            (5.0, -2.5),
            (0.2, 2.0),
            (0.2, -2.0),
            (-3.0, 1.0),
        ] {
            let p = Profile::stop(v0, a0, B);
            let end = p.end();
            assert_eq!(end.v, 0.0, "({v0}, {a0})");
            let k0 = p.at(1e-6);
            assert!((k0.v - v0).abs() < 1e-5 && (k0.a - a0).abs() < 1e-4);
            let (a, j, dv, da) = sample(&p);
            assert!(a <= 3.0 + 1e-9 && j <= 4.0 + 1e-9 && dv < 4e-3 && da < 5e-3);
        }
    }

    #[test]
    fn time_outside_the_profile_is_harmless() {
        let p = Profile::rest_to_rest(10.0, 3.0, B, B);
        assert_eq!(p.at(-1.0).s, 0.0);
        assert_eq!(p.at(f64::NAN).s, 0.0);
        assert!((p.at(f64::INFINITY).s - 10.0).abs() < 1e-9);
        let empty = Profile::rest_to_rest(f64::NAN, 3.0, B, B);
        assert_eq!(empty.duration_s(), 0.0);
        assert_eq!(empty.at(5.0).s, 0.0);
    }
}
