//! Control allocation: normalized torque and collective thrust → rotor thrust fractions →
//! rotor speeds → the HIL motor commands of SPEC §3.
//!
//! Priorities when the rotors cannot make the whole wrench: roll and pitch first, then
//! collective thrust, then yaw. Roll/pitch are kept whole whenever some collective makes them
//! fit (the collective is moved, even upwards, as PX4's airmode does) and are scaled down
//! together, keeping their direction, only when no collective can; the collective is then the
//! feasible value nearest the request; yaw gets what is left at that collective. What could
//! not be made is reported per axis and sign so the rate integrators stop winding that way.
//!
//! Rotor thrust fraction t ∈ [t_idle, 1] becomes ω = ω_max·√t, then the command u through
//! `airframe::command_from_omega` (the inverse of ω = ω_min + u·(ω_max − ω_min)). t_idle =
//! (ω_min/ω_max)² is the thrust of an armed idle rotor, so t is never below it and the square
//! root never sees a negative.

use airframe::{Airframe, MAX_CHANNELS, MAX_ROTORS, command_from_omega};
use nalgebra::{SVector, Vector3, Vector4};

use super::effectiveness::Effectiveness;

/// Differences below this (normalized units) count as allocated: far above rounding error,
/// far below anything an integrator would notice.
const ALLOCATED_TOLERANCE: f64 = 1e-9;
/// Mix entries below this are treated as "this rotor does not act on that axis".
const NEGLIGIBLE_MIX: f64 = 1e-9;

/// Which axes the last allocation could not deliver, and by how much.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Saturation {
    /// Roll, pitch, yaw: the allocated torque fell short of a more positive request.
    pub torque_positive: [bool; 3],
    /// Roll, pitch, yaw: the allocated torque fell short of a more negative request.
    pub torque_negative: [bool; 3],
    /// The collective fell short of the requested thrust.
    pub thrust_positive: bool,
    /// The collective exceeded the requested thrust.
    pub thrust_negative: bool,
    /// Requested minus allocated torque, normalized.
    pub unallocated_torque_norm: Vector3<f64>,
    /// Requested minus allocated collective thrust, normalized.
    pub unallocated_thrust_norm: f64,
}

/// One allocation's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation {
    /// Motor commands 0..1 by HIL channel (unused channels 0).
    pub controls: [f64; MAX_CHANNELS],
    /// What could not be delivered.
    pub saturation: Saturation,
    /// Thrust fraction per physical rotor M1..Mn (unused 0).
    pub rotor_thrust_norm: [f64; MAX_ROTORS],
    /// What those rotors make: normalized torque (x, y, z) and collective (w), after
    /// saturation.
    pub made_norm: Vector4<f64>,
}

/// The allocator for one airframe; everything per step is fixed-size and precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocator {
    /// The whole airframe's effectiveness.
    all_rotors: Effectiveness,
    /// The effectiveness over the rotors available now.
    effectiveness: Effectiveness,
    /// Rotors the allocation may use, M1..Mn by index.
    available: [bool; MAX_ROTORS],
    /// Yaw left out of the allocation.
    yaw_free: bool,
    /// HIL channel of each physical rotor.
    channels: [usize; MAX_ROTORS],
    /// What each step reads of the mix, divisions precomputed.
    shares: Shares,
    /// Thrust fraction of an armed idle rotor.
    t_idle: f64,
    omega_min_radps: f64,
    omega_max_radps: f64,
}

/// Each rotor's thrust-mix entry (its share of the collective) and yaw-mix entry, with
/// their reciprocals (0 where negligible): the per-step work multiplies only.
#[derive(Debug, Clone, PartialEq)]
struct Shares {
    lift: [f64; MAX_ROTORS],
    inv_lift: [f64; MAX_ROTORS],
    yaw_dir: [f64; MAX_ROTORS],
    inv_yaw_dir: [f64; MAX_ROTORS],
}

impl Shares {
    fn of(effectiveness: &Effectiveness) -> Self {
        let mut lift = [0.0; MAX_ROTORS];
        let mut yaw_dir = [0.0; MAX_ROTORS];
        for i in 0..effectiveness.rotor_count {
            lift[i] = effectiveness.mix[(i, 3)];
            yaw_dir[i] = effectiveness.mix[(i, 2)];
        }
        let reciprocal = |v: &[f64; MAX_ROTORS]| {
            v.map(|m| {
                if m.abs() > NEGLIGIBLE_MIX {
                    1.0 / m
                } else {
                    0.0
                }
            })
        };
        Self {
            inv_lift: reciprocal(&lift),
            inv_yaw_dir: reciprocal(&yaw_dir),
            lift,
            yaw_dir,
        }
    }
}

impl Allocator {
    /// The allocator for `airframe` (effectiveness and pseudo-inverse computed here, once).
    pub fn new(airframe: &Airframe) -> Self {
        let effectiveness = Effectiveness::new(airframe);
        let mut channels = [usize::MAX; MAX_ROTORS];
        for (ch, rotor) in channels.iter_mut().zip(&airframe.rotors) {
            *ch = rotor.channel;
        }
        let spec = &airframe.rotor;
        let ratio = spec.omega_min_radps / spec.omega_max_radps;
        let t_idle = if ratio.is_finite() {
            (ratio * ratio).clamp(0.0, 1.0)
        } else {
            0.0
        };
        Self {
            shares: Shares::of(&effectiveness),
            all_rotors: effectiveness.clone(),
            effectiveness,
            available: [true; MAX_ROTORS],
            yaw_free: false,
            channels,
            t_idle,
            omega_min_radps: spec.omega_min_radps,
            omega_max_radps: spec.omega_max_radps,
        }
    }

    /// The effectiveness matrix, mix and full-scale wrench this allocator uses.
    pub fn effectiveness(&self) -> &Effectiveness {
        &self.effectiveness
    }

    /// Allocate over the rotors `available` marks (M1..Mn by index; a lost motor is false):
    /// the others are commanded stopped and the wrench is made by the rest, as far as they
    /// can. All true restores the whole airframe.
    pub fn set_available(&mut self, available: [bool; MAX_ROTORS]) {
        self.reallocate(available, self.yaw_free);
    }

    /// Leave yaw out of the allocation (a quad on three rotors: roll, pitch and collective
    /// are made exactly, yaw is what it comes to), or take it back.
    pub fn set_yaw_free(&mut self, yaw_free: bool) {
        self.reallocate(self.available, yaw_free);
    }

    fn reallocate(&mut self, available: [bool; MAX_ROTORS], yaw_free: bool) {
        if (available, yaw_free) == (self.available, self.yaw_free) {
            return;
        }
        (self.available, self.yaw_free) = (available, yaw_free);
        self.effectiveness = if available.iter().all(|&a| a) && !yaw_free {
            self.all_rotors.clone()
        } else {
            self.all_rotors.with_available(&available, yaw_free)
        };
        self.shares = Shares::of(&self.effectiveness);
    }

    /// The rotors the allocation uses.
    pub fn available(&self) -> [bool; MAX_ROTORS] {
        self.available
    }

    /// Whether the rotors in use make yaw torque `margin` (normalized) of either sign in a
    /// level hover at collective `thrust_norm`, roll and pitch kept. A hexa-x without one
    /// rotor does not: level, the opposite rotor idles and the four left cancel each other's
    /// yaw, so the idle one's spin gives it yaw of one sign only.
    pub fn makes_yaw_both_ways(&self, thrust_norm: f64, margin: f64) -> bool {
        [margin, -margin].into_iter().all(|yaw| {
            let s = self
                .allocate(Vector3::new(0.0, 0.0, yaw), thrust_norm)
                .saturation;
            !(s.torque_positive[2] || s.torque_negative[2])
        })
    }

    /// Allocate normalized torque (−1..1 per axis) and collective thrust (0..1). Non-finite
    /// inputs count as 0; finite ones are clamped to those ranges first.
    pub fn allocate(&self, torque_norm: Vector3<f64>, thrust_norm: f64) -> Allocation {
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let torque = torque_norm.map(|v| finite(v).clamp(-1.0, 1.0));
        let thrust = finite(thrust_norm).clamp(0.0, 1.0);
        let n = self.effectiveness.rotor_count;
        let mix = &self.effectiveness.mix;
        let (lo, hi) = (self.t_idle, 1.0);

        let mut tilt = [0.0; MAX_ROTORS];
        for (i, a) in tilt.iter_mut().enumerate().take(n) {
            *a = mix[(i, 0)] * torque.x + mix[(i, 1)] * torque.y;
        }
        let shares = &self.shares;
        let (lift, inv_lift) = (&shares.lift[..n], &shares.inv_lift[..n]);
        let tilt_scale = tilt_scale(&tilt[..n], lift, inv_lift, lo, hi);
        let mut t = tilt.map(|a| a * tilt_scale);
        let (c_lo, c_hi) = feasible_gain(&t[..n], inv_lift, lo, hi);
        let collective = if c_lo <= c_hi {
            thrust.clamp(c_lo, c_hi)
        } else {
            // Only rounding can get here (the tilt scale made the range non-empty).
            0.5 * (c_lo + c_hi)
        };
        for (ti, b) in t.iter_mut().zip(lift) {
            *ti += collective * b;
        }
        let (y_lo, y_hi) = feasible_gain(&t[..n], &shares.inv_yaw_dir[..n], lo, hi);
        let yaw = torque.z.clamp(y_lo.min(0.0), y_hi.max(0.0));
        for ((ti, y), &ok) in t.iter_mut().zip(&shares.yaw_dir[..n]).zip(&self.available) {
            // A rotor out of the allocation is commanded stopped.
            *ti = if ok {
                (*ti + yaw * y).clamp(lo, hi)
            } else {
                0.0
            };
        }
        self.finish(&t, torque, thrust)
    }

    /// The commands and report for rotor speeds a law chose itself (an LQR flies rotor
    /// speeds, not a wrench): each speed within the rotors' range; nothing was asked beyond
    /// what they make, so nothing reads as saturated.
    pub fn from_rotor_speeds(&self, omega_radps: &[f64; MAX_ROTORS]) -> Allocation {
        let n = self.effectiveness.rotor_count;
        let mut t = [0.0; MAX_ROTORS];
        for i in 0..n {
            let w = omega_radps[i].clamp(self.omega_min_radps, self.omega_max_radps);
            t[i] = if self.available[i] {
                (w / self.omega_max_radps).powi(2)
            } else {
                0.0
            };
        }
        let made = self.effectiveness.matrix * SVector::<f64, MAX_ROTORS>::from(t);
        self.finish(&t, made.fixed_rows::<3>(0).into_owned(), made[3])
    }

    /// Commands by channel, and the saturation report from what `t` actually makes.
    fn finish(&self, t: &[f64; MAX_ROTORS], torque: Vector3<f64>, thrust: f64) -> Allocation {
        let n = self.effectiveness.rotor_count;
        let mut controls = [0.0; MAX_CHANNELS];
        let mut rotor_thrust_norm = [0.0; MAX_ROTORS];
        for i in 0..n {
            rotor_thrust_norm[i] = t[i];
            let omega = self.omega_max_radps * t[i].sqrt();
            if let Some(u) = controls.get_mut(self.channels[i]) {
                *u = command_from_omega(omega, self.omega_min_radps, self.omega_max_radps);
            }
        }
        let made = self.effectiveness.matrix * SVector::<f64, MAX_ROTORS>::from(*t);
        let unallocated_torque_norm = torque - made.fixed_rows::<3>(0);
        let unallocated_thrust_norm = thrust - made[3];
        let saturation = Saturation {
            torque_positive: unallocated_torque_norm
                .map(|d| d > ALLOCATED_TOLERANCE)
                .into(),
            torque_negative: unallocated_torque_norm
                .map(|d| d < -ALLOCATED_TOLERANCE)
                .into(),
            thrust_positive: unallocated_thrust_norm > ALLOCATED_TOLERANCE,
            thrust_negative: unallocated_thrust_norm < -ALLOCATED_TOLERANCE,
            unallocated_torque_norm,
            unallocated_thrust_norm,
        };
        Allocation {
            controls,
            saturation,
            rotor_thrust_norm,
            made_norm: made,
        }
    }
}

/// The range of k for which every rotor of `base + k·dir` stays in [lo, hi], given the
/// reciprocals of `dir` (0 = the rotor is not moved by it); (−∞, ∞) if `dir` moves none.
/// Empty (lower > upper) if no k works.
fn feasible_gain(base: &[f64], inv_dir: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    let mut lower = f64::NEG_INFINITY;
    let mut upper = f64::INFINITY;
    for (&b, &inv) in base.iter().zip(inv_dir) {
        if inv == 0.0 {
            continue;
        }
        let (k1, k2) = ((lo - b) * inv, (hi - b) * inv);
        lower = lower.max(k1.min(k2));
        upper = upper.min(k1.max(k2));
    }
    (lower, upper)
}

/// The largest s ∈ [0, 1] for which some collective fits `s·tilt` into [lo, hi]. Rotor i
/// needs collective c ∈ [(lo − s·a_i)/b_i, (hi − s·a_i)/b_i] (b_i > 0 its lift); the ranges
/// of rotors i and j overlap iff s·(a_j/b_j − a_i/b_i) ≤ hi/b_j − lo/b_i. Rotors without
/// positive lift cannot be helped by the collective and are left to the final clip.
fn tilt_scale(tilt: &[f64], lift: &[f64], inv_lift: &[f64], lo: f64, hi: f64) -> f64 {
    let (c_lo, c_hi) = feasible_gain(tilt, inv_lift, lo, hi);
    if c_lo <= c_hi {
        return 1.0;
    }
    let mut s = 1.0f64;
    for (i, (&ai, &inv_i)) in tilt.iter().zip(inv_lift).enumerate() {
        for (j, (&aj, &inv_j)) in tilt.iter().zip(inv_lift).enumerate() {
            if i == j || lift[i] <= NEGLIGIBLE_MIX || lift[j] <= NEGLIGIBLE_MIX {
                continue;
            }
            let spread = aj * inv_j - ai * inv_i;
            if spread > 0.0 {
                s = s.min((hi * inv_j - lo * inv_i) / spread);
            }
        }
    }
    s.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use airframe::{Spin, omega_from_command};
    use nalgebra::Vector4;

    fn hexa() -> Airframe {
        airframe::resolve("hexa-x").unwrap().airframe
    }

    /// The wrench the plant's formulas make from `controls`: u → ω (SPEC §3's map) → kT·ω²
    /// at each hub and the spin-signed kQ·ω², normalized by the allocator's full scale.
    fn wrench(af: &Airframe, a: &Allocator, controls: &[f64; MAX_CHANNELS]) -> Vector4<f64> {
        wrench_without(af, a, controls, None)
    }

    /// As [`wrench`], with rotor `lost` (index) making nothing, as a stopped motor.
    fn wrench_without(
        af: &Airframe,
        a: &Allocator,
        controls: &[f64; MAX_CHANNELS],
        lost: Option<usize>,
    ) -> Vector4<f64> {
        let s = &af.rotor;
        let mut w = Vector4::zeros();
        for (i, r) in af.rotors.iter().enumerate() {
            if Some(i) == lost {
                continue;
            }
            let omega = omega_from_command(
                controls[r.channel],
                true,
                s.omega_min_radps,
                s.omega_max_radps,
            );
            let thrust = s.kt * omega * omega;
            w += Vector4::new(
                -r.position_m.y * thrust,
                r.position_m.x * thrust,
                r.spin.yaw_torque_sign() * s.kq * omega * omega,
                thrust,
            );
        }
        w.component_div(&a.effectiveness().full_scale)
    }

    fn request(t: Vector3<f64>, c: f64) -> Vector4<f64> {
        Vector4::new(t.x, t.y, t.z, c)
    }

    #[test]
    fn unsaturated_wrench_round_trips_through_the_physics() {
        for af in [airframe::quad_x(), hexa()] {
            let a = Allocator::new(&af);
            for (t, c) in [
                (Vector3::zeros(), af.hover_thrust_fraction()),
                (Vector3::new(0.05, -0.03, 0.02), 0.3),
                (Vector3::new(-0.1, 0.1, -0.05), 0.5),
                (Vector3::new(0.0, 0.0, 0.15), 0.45),
            ] {
                let out = a.allocate(t, c);
                let made = wrench(&af, &a, &out.controls);
                assert!(
                    (made - request(t, c)).norm() < 1e-9,
                    "{}: {made} vs {t} {c}",
                    af.name
                );
                assert_eq!(out.saturation.torque_positive, [false; 3]);
                assert_eq!(out.saturation.torque_negative, [false; 3]);
                assert!(!out.saturation.thrust_positive && !out.saturation.thrust_negative);
            }
        }
    }

    #[test]
    fn hexa_re_allocates_over_five_rotors_and_back() {
        let af = hexa();
        let mut a = Allocator::new(&af);
        let all = a.clone();
        for lost in 0..af.rotor_count() {
            let mut available = [true; MAX_ROTORS];
            available[lost] = false;
            a.set_available(available);
            for (t, c) in [
                (Vector3::zeros(), af.hover_thrust_fraction()),
                (Vector3::new(0.03, -0.02, 0.0), 0.3),
            ] {
                let out = a.allocate(t, c);
                assert_eq!(
                    out.controls[af.rotors[lost].channel],
                    0.0,
                    "M{} stopped",
                    lost + 1
                );
                let made = wrench_without(&af, &a, &out.controls, Some(lost));
                // What is not made is reported; in hover it is small: the rotor opposite the
                // lost one would have to stop, and armed it idles at t_idle (0.3 % thrust).
                let sat = &out.saturation;
                let reported = Vector4::new(
                    sat.unallocated_torque_norm.x,
                    sat.unallocated_torque_norm.y,
                    sat.unallocated_torque_norm.z,
                    sat.unallocated_thrust_norm,
                );
                assert!(
                    (request(t, c) - made - reported).norm() < 1e-9,
                    "without M{}: made {made}, reported short {reported}",
                    lost + 1
                );
                assert!(
                    t != Vector3::zeros() || reported.amax() < 0.01,
                    "without M{}: short by {reported} (over 1 % of full scale)",
                    lost + 1
                );
            }
        }
        a.set_available([true; MAX_ROTORS]);
        assert_eq!(a, all, "all rotors back: the whole airframe's allocator");
    }

    #[test]
    fn a_hexa_without_a_rotor_makes_yaw_one_way_only() {
        let af = hexa();
        let hover = af.hover_thrust_fraction();
        let mut a = Allocator::new(&af);
        assert!(a.makes_yaw_both_ways(hover, 0.05), "all six");
        for lost in 0..af.rotor_count() {
            let mut available = [true; MAX_ROTORS];
            available[lost] = false;
            a.set_available(available);
            assert!(!a.makes_yaw_both_ways(hover, 0.05), "without M{}", lost + 1);
            // The sign it keeps is the lost rotor's own: without a CCW rotor (reaction +z)
            // it still yaws nose-left, and the other way round.
            let sign = af.rotors[lost].spin.yaw_torque_sign();
            let kept = a.allocate(Vector3::new(0.0, 0.0, -0.05 * sign), hover);
            assert!(
                !kept.saturation.torque_positive[2] && !kept.saturation.torque_negative[2],
                "without M{}: {:?}",
                lost + 1,
                kept.saturation
            );
        }
        let quad = Allocator::new(&airframe::quad_x());
        assert!(quad.makes_yaw_both_ways(airframe::quad_x().hover_thrust_fraction(), 0.05));
    }

    #[test]
    fn quad_x_rotor_and_channel_signs() {
        let af = airframe::quad_x();
        let a = Allocator::new(&af);
        let roll = a.allocate(Vector3::new(0.1, 0.0, 0.0), 0.3).controls;
        // Roll right: the left rotors (M3 on channel 1, M4 on channel 2) push harder.
        assert!(roll[1] > roll[0] && roll[2] > roll[3]);
        let pitch = a.allocate(Vector3::new(0.0, 0.1, 0.0), 0.3).controls;
        // Nose up: front rotors (M1 ch 0, M4 ch 2) harder.
        assert!(pitch[0] > pitch[1] && pitch[2] > pitch[3]);
        let yaw = a.allocate(Vector3::new(0.0, 0.0, 0.1), 0.3);
        // Nose right: the CCW rotors (reaction torque +z) speed up.
        for (i, r) in af.rotors.iter().enumerate() {
            let up = yaw.rotor_thrust_norm[i] > 0.3;
            assert_eq!(up, r.spin == Spin::Ccw, "{}", r.name);
        }
        assert!(yaw.controls[4..].iter().all(|u| *u == 0.0));
    }

    #[test]
    fn yaw_gives_way_first_and_reports_it() {
        let af = airframe::quad_x();
        let a = Allocator::new(&af);
        let hover = af.hover_thrust_fraction();
        let out = a.allocate(Vector3::new(0.1, 0.0, 0.8), hover);
        let made = wrench(&af, &a, &out.controls);
        assert!(
            (made.x - 0.1).abs() < 1e-9 && made.y.abs() < 1e-9,
            "roll/pitch kept: {made}"
        );
        assert!((made.w - hover).abs() < 1e-9, "thrust kept: {made}");
        assert!(made.z > 0.0 && made.z < 0.8, "yaw reduced: {made}");
        assert_eq!(out.saturation.torque_positive, [false, false, true]);
        assert!((out.saturation.unallocated_torque_norm.z - (0.8 - made.z)).abs() < 1e-9);
    }

    #[test]
    fn collective_moves_to_keep_roll_and_pitch() {
        let af = airframe::quad_x();
        let a = Allocator::new(&af);
        // 0.5 roll needs ±0.35 per rotor: at 0.2 collective the low side would go negative.
        let out = a.allocate(Vector3::new(0.5, 0.0, 0.3), 0.2);
        let made = wrench(&af, &a, &out.controls);
        assert!((made.x - 0.5).abs() < 1e-9 && made.y.abs() < 1e-9, "{made}");
        assert!(made.w > 0.2, "collective raised: {made}");
        assert!(out.saturation.thrust_negative && !out.saturation.torque_positive[0]);
        assert!(out.saturation.torque_positive[2], "no room left for yaw");
        // Near full thrust the collective comes down instead.
        let made = wrench(
            &af,
            &a,
            &a.allocate(Vector3::new(0.0, -0.5, 0.0), 0.95).controls,
        );
        assert!((made.y + 0.5).abs() < 1e-9 && made.w < 0.95, "{made}");
    }

    #[test]
    fn impossible_tilt_is_scaled_keeping_its_direction() {
        for af in [airframe::quad_x(), hexa()] {
            let a = Allocator::new(&af);
            let out = a.allocate(Vector3::new(1.0, 0.5, 0.0), 0.5);
            let made = wrench(&af, &a, &out.controls);
            assert!(made.x > 0.1 && made.x < 1.0, "{}: {made}", af.name);
            assert!(
                (made.y / made.x - 0.5).abs() < 1e-9,
                "{}: direction kept {made}",
                af.name
            );
            assert_eq!(out.saturation.torque_positive[..2], [true, true]);
            // The largest tilt torque possible puts some rotor at each limit.
            let t = &out.rotor_thrust_norm[..af.rotor_count()];
            assert!(
                t.iter().any(|v| (*v - 1.0).abs() < 1e-9),
                "{}: {t:?}",
                af.name
            );
            assert!(
                t.iter().any(|v| (*v - a.t_idle).abs() < 1e-9),
                "{}: {t:?}",
                af.name
            );
        }
    }

    #[test]
    fn garbage_in_gives_finite_commands() {
        let a = Allocator::new(&hexa());
        let bad = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            0.0,
        ];
        for &x in &bad {
            for &c in &bad {
                let out = a.allocate(Vector3::new(x, -x, x), c);
                assert!(
                    out.controls
                        .iter()
                        .all(|u| u.is_finite() && (0.0..=1.0).contains(u))
                );
                assert!(out.rotor_thrust_norm.iter().all(|t| t.is_finite()));
                assert!(
                    out.saturation
                        .unallocated_torque_norm
                        .iter()
                        .all(|v| v.is_finite())
                );
            }
        }
        // NaN counts as zero: NaN torque at hover is plain hover; NaN thrust is idle.
        let quad = Allocator::new(&airframe::quad_x());
        let out = quad.allocate(Vector3::repeat(f64::NAN), 0.3);
        assert!(
            out.rotor_thrust_norm[..4]
                .iter()
                .all(|t| (t - 0.3).abs() < 1e-12)
        );
        let out = quad.allocate(Vector3::zeros(), f64::NAN);
        assert!(
            out.controls.iter().all(|u| *u < 1e-12),
            "{:?}",
            out.controls
        );
    }
}
