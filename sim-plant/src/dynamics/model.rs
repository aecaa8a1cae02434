//! The equations of motion: forces and moments on the rigid body and the rotor speed lag.
//!
//! Newton in the body frame with the ω×v term, Euler's equations with the full inertia and
//! the rotors' angular momentum h_r = Σ s_i·Jr·Ω_i·z_B (s_i = −1 for CCW, +1 for CW):
//!
//!   m·(v̇ + ω×v) = F_B
//!   I·ω̇ + ω×(I·ω) + ω×h_r + ḣ_r = τ_B
//!
//! so the rotor gyroscopic torque is −ω×h_r and the spin-up reaction torque is −ḣ_r
//! (derived for this spin convention; the seed's §8.3 has the opposite sign's formula).
//! Thrust kT·Ω² along −z_B at each hub, reaction torque kQ·Ω² about z_B with the spin's sign.
//!
//! Rotor drag (blade flapping and induced drag) acts at each hub on that hub's horizontal
//! air-relative velocity, F_i = −c·Ω_i·P(v_air + ω×r_i) (P drops the body-z part), so a
//! spinning body feels it as yaw damping −c·Σ Ω_i·(x_i² + y_i²)·r, as strong as the
//! body's own rotational drag −C·ω once a quad spins on three rotors.

use airframe::{Airframe, Effects, MAX_ROTORS};
use nalgebra::{Matrix3, Quaternion, Rotation3, RowVector3, Vector3};

use super::contact::{ContactLaw, contact_wrench};
use super::state::State;
use airframe::frames::GRAVITY_MPS2;

/// The airframe's data arranged for fast evaluation.
#[derive(Debug, Clone)]
pub struct Model {
    pub mass_kg: f64,
    /// 1/m, so the hot path multiplies.
    pub inv_mass: f64,
    pub inertia: Matrix3<f64>,
    pub inertia_inv: Matrix3<f64>,
    pub linear_drag_n_per_mps: f64,
    pub rotor_count: usize,
    pub hub_m: [Vector3<f64>; MAX_ROTORS],
    /// s_i: sign of rotor i's angular momentum along z_B.
    pub momentum_sign: [f64; MAX_ROTORS],
    /// s_i·Jr: rotor i's angular momentum along z_B per rad/s.
    momentum_per_radps: [f64; MAX_ROTORS],
    /// Each hub's x² + y², z·x, z·y and z², for the rotor drag of a rotating body.
    pub hub_moments: [[f64; 4]; MAX_ROTORS],
    pub kt: f64,
    pub kq: f64,
    pub jr_kgm2: f64,
    pub rotor_radius_m: f64,
    /// 1 / (ground-effect ratio at one diameter), so the effect fades to exactly 1 there.
    pub ground_effect_norm: f64,
    /// The farthest rotor hub from the CG.
    pub hub_reach_m: f64,
    pub inv_tau_motor: f64,
    pub rotor_drag: f64,
    /// Rotational damping per body axis, N·m per rad/s (zero with the effect off).
    pub rotational_drag: Vector3<f64>,
    pub contact: ContactLaw,
    pub effects: Effects,
}

impl Model {
    /// Arrange an airframe; `effects` says which effects beyond the core model run.
    pub fn new(a: &Airframe, effects: Effects) -> Model {
        let mut hub_m = [Vector3::zeros(); MAX_ROTORS];
        let mut momentum_sign = [0.0; MAX_ROTORS];
        let mut hub_moments = [[0.0; 4]; MAX_ROTORS];
        for (i, r) in a.rotors.iter().enumerate() {
            let p = r.position_m;
            hub_m[i] = p;
            momentum_sign[i] = r.spin.momentum_sign();
            hub_moments[i] = [p.x * p.x + p.y * p.y, p.z * p.x, p.z * p.y, p.z * p.z];
        }
        Model {
            mass_kg: a.mass_kg,
            inv_mass: 1.0 / a.mass_kg,
            inertia: a.inertia_kgm2,
            inertia_inv: a
                .inertia_kgm2
                .try_inverse()
                .unwrap_or_else(Matrix3::identity),
            linear_drag_n_per_mps: a.linear_drag_n_per_mps,
            rotor_count: a.rotor_count(),
            hub_m,
            momentum_sign,
            momentum_per_radps: momentum_sign.map(|s| s * a.rotor.jr_kgm2),
            hub_moments,
            kt: a.rotor.kt,
            kq: a.rotor.kq,
            jr_kgm2: a.rotor.jr_kgm2,
            rotor_radius_m: 0.5 * a.rotor.diameter_m,
            hub_reach_m: a
                .rotors
                .iter()
                .map(|r| r.position_m.norm())
                .fold(0.0, f64::max),
            ground_effect_norm: 1.0
                / ground_effect_ratio(0.5 * a.rotor.diameter_m, a.rotor.diameter_m),
            inv_tau_motor: 1.0 / a.rotor.tau_motor_s,
            rotor_drag: a.rotor.rotor_drag_ns_per_m_rad,
            rotational_drag: if effects.rotational_drag {
                a.rotational_drag_nm_s_per_rad
            } else {
                Vector3::zeros()
            },
            contact: ContactLaw::from_gear(&a.gear),
            effects,
        }
    }
}

/// What the derivative holds constant over one step.
#[derive(Debug, Clone, Copy)]
pub struct Inputs {
    /// Commanded rotor speeds, physical order (after the command map and faults).
    pub rotor_cmd_radps: [f64; MAX_ROTORS],
    /// Per-rotor efficiency 0..1 (1 = healthy; a fault lowers it).
    pub rotor_efficiency: [f64; MAX_ROTORS],
    /// The air's velocity, NED.
    pub wind_ned_mps: Vector3<f64>,
    /// ρ/ρ₀ at the vehicle (1 when density scaling is off).
    pub density_ratio: f64,
}

impl Inputs {
    /// Rotors commanded to `cmd`, healthy, still air, sea-level density.
    pub fn new(cmd: [f64; MAX_ROTORS]) -> Inputs {
        Inputs {
            rotor_cmd_radps: cmd,
            rotor_efficiency: [1.0; MAX_ROTORS],
            wind_ned_mps: Vector3::zeros(),
            density_ratio: 1.0,
        }
    }
}

/// Forces and moments at one instant, body axes, and the derivative they imply.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation {
    pub deriv: State,
    /// All forces except gravity: what an accelerometer feels, times the mass.
    pub non_gravity_force_body_n: Vector3<f64>,
}

/// Ground-effect thrust factor for a rotor `height_m` above the ground (Cheeseman & Bennett
/// 1955: T/T∞ = 1/(1 − (R/4z)²)), divided by its value at one diameter so the effect fades
/// to exactly 1 there; z is floored at R/2 where the formula leaves its range.
fn ground_effect(m: &Model, height_m: f64) -> f64 {
    if height_m >= 2.0 * m.rotor_radius_m {
        return 1.0;
    }
    ground_effect_ratio(m.rotor_radius_m, height_m.max(0.5 * m.rotor_radius_m))
        * m.ground_effect_norm
}

/// 1/(1 − (R/4z)²) = 16z²/(16z² − R²).
fn ground_effect_ratio(radius_m: f64, z_m: f64) -> f64 {
    let a = 16.0 * z_m * z_m;
    a / (a - radius_m * radius_m)
}

/// The rows of the body → NED rotation of the unit quaternion `q`, term for term as
/// nalgebra's `to_rotation_matrix` builds them, without its matrix types on the hot path.
#[inline(always)]
fn rotation_rows(q: &Quaternion<f64>) -> [[f64; 3]; 3] {
    let (ww, ii, jj, kk) = (q.w * q.w, q.i * q.i, q.j * q.j, q.k * q.k);
    let ij = q.i * q.j * 2.0;
    let wk = q.w * q.k * 2.0;
    let wj = q.w * q.j * 2.0;
    let ik = q.i * q.k * 2.0;
    let jk = q.j * q.k * 2.0;
    let wi = q.w * q.i * 2.0;
    [
        [ww + ii - jj - kk, ij - wk, wj + ik],
        [wk + ij, ww - ii + jj - kk, jk - wi],
        [ik - wj, wi + jk, ww - ii - jj + kk],
    ]
}

/// R·v, each row summed left to right as nalgebra's matrix-vector product sums it.
#[inline(always)]
fn mul(r: &[[f64; 3]; 3], v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::from_fn(|i, _| r[i][0] * v.x + r[i][1] * v.y + r[i][2] * v.z)
}

/// Rᵀ·v, summed as [`mul`] sums.
#[inline(always)]
fn mul_transposed(r: &[[f64; 3]; 3], v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::from_fn(|i, _| r[0][i] * v.x + r[1][i] * v.y + r[2][i] * v.z)
}

/// q ⊗ (0, h): the quaternion product with a pure quaternion, nalgebra's terms without
/// the ones that multiply its zero scalar part.
#[inline(always)]
fn times_pure(q: &Quaternion<f64>, h: &Vector3<f64>) -> Quaternion<f64> {
    Quaternion::new(
        -(q.i * h.x) - q.j * h.y - q.k * h.z,
        q.w * h.x + q.j * h.z - q.k * h.y,
        q.w * h.y - q.i * h.z + q.k * h.x,
        q.w * h.z + q.i * h.y - q.j * h.x,
    )
}

/// Evaluate the equations of motion at state `x` under `u`.
pub fn evaluate(m: &Model, x: &State, u: &Inputs) -> Evaluation {
    let mut deriv = State::zero();
    let non_gravity_force_body_n = derivative(m, x, u, &mut deriv);
    Evaluation {
        deriv,
        non_gravity_force_body_n,
    }
}

/// The equations of motion at `x` under `u`, written into `deriv` (every component);
/// returns the non-gravitational force in body axes. The integrators' hot path.
#[inline]
pub fn derivative(m: &Model, x: &State, u: &Inputs, deriv: &mut State) -> Vector3<f64> {
    // The common rotor counts get their own copies, whose rotor loops have a fixed length
    // the compiler unrolls; the sums keep their order, so every count gives the same bits.
    match m.rotor_count {
        4 => derivative_for::<4>(m, x, u, deriv),
        6 => derivative_for::<6>(m, x, u, deriv),
        8 => derivative_for::<8>(m, x, u, deriv),
        _ => derivative_for::<0>(m, x, u, deriv),
    }
}

/// [`derivative`] for `R` rotors (`R` = 0: the model's own count).
#[inline(always)]
fn derivative_for<const R: usize>(
    m: &Model,
    x: &State,
    u: &Inputs,
    deriv: &mut State,
) -> Vector3<f64> {
    let rotor_count = if R == 0 { m.rotor_count } else { R };
    let r = rotation_rows(&x.att);
    let v = x.vel_body_mps;
    let w = x.rate_body_radps;
    let fx = &m.effects;

    let mut force = Vector3::zeros();
    let mut torque = Vector3::zeros();
    let mut h_rotor_z = 0.0;
    let mut h_rotor_dot_z = 0.0;
    let mut omega_sum = 0.0;

    let kt = m.kt * u.density_ratio;
    let kq = m.kq * u.density_ratio;
    // z of the body z axis in NED, to find each hub's height above the ground plane (pd = 0).
    let row_z = RowVector3::from(r[2]);
    // No hub can be within one diameter of the ground while the CG is this high.
    let near_ground = fx.ground_effect && x.pos_ned_m.z > -(2.0 * m.rotor_radius_m + m.hub_reach_m);
    for unused in deriv.rotor_radps.iter_mut().skip(rotor_count) {
        *unused = 0.0;
    }
    // Ground-effect factors first, in their own pass, so the divisions overlap instead of
    // stalling the thrust sums one rotor at a time.
    let mut ground = [1.0; MAX_ROTORS];
    if near_ground {
        for (g, hub) in ground.iter_mut().zip(&m.hub_m[..rotor_count]) {
            *g = ground_effect(m, -(x.pos_ned_m.z + row_z.dot(&hub.transpose())));
        }
    }
    for (i, &ground_factor) in ground[..rotor_count].iter().enumerate() {
        let omega = x.rotor_radps[i];
        let omega_dot = (u.rotor_cmd_radps[i] - omega) * m.inv_tau_motor;
        deriv.rotor_radps[i] = omega_dot;
        let thrust = u.rotor_efficiency[i] * kt * omega * omega * ground_factor;
        let hub = &m.hub_m[i];
        // r × (0, 0, −T) = (−y·T, x·T, 0).
        torque.x -= hub.y * thrust;
        torque.y += hub.x * thrust;
        force.z -= thrust;
        let s = m.momentum_sign[i];
        // The drag torque on a rotor opposes its spin: −s·kQ·Ω² about z_B.
        torque.z -= s * u.rotor_efficiency[i] * kq * omega * omega;
        h_rotor_z += m.momentum_per_radps[i] * omega;
        h_rotor_dot_z += m.momentum_per_radps[i] * omega_dot;
        omega_sum += omega;
    }

    let v_air = v - mul_transposed(&r, &u.wind_ned_mps);
    force -= v_air * m.linear_drag_n_per_mps;
    if fx.rotor_drag {
        // Σ Ω_i·r_i and the hub moments (x²+y², zx, zy, z²) weighted by Ω_i, in their own pass
        // so the thrust loop above stays as tight as it was.
        let mut omega_hub = Vector3::zeros();
        let mut moments = [0.0; 4];
        for ((hub, m4), &omega) in m.hub_m[..rotor_count]
            .iter()
            .zip(&m.hub_moments)
            .zip(&x.rotor_radps[..rotor_count])
        {
            omega_hub += hub * omega;
            for (acc, k) in moments.iter_mut().zip(m4) {
                *acc += omega * k;
            }
        }
        let [omega_rxy2, omega_zx, omega_zy, omega_zz] = moments;
        // Σ F_i = −c·P(Σ Ω_i·v_air + ω × Σ Ω_i·r_i).
        let spin = w.cross(&omega_hub);
        let fx_sum = -m.rotor_drag * (omega_sum * v_air.x + spin.x);
        let fy_sum = -m.rotor_drag * (omega_sum * v_air.y + spin.y);
        force.x += fx_sum;
        force.y += fy_sum;
        // Σ r_i × F_i: the air-velocity part is (Σ Ω_i·r_i) × P·v_air; the spin part,
        // r × P(ω × r) summed with the hub moments, is written out.
        let c = m.rotor_drag;
        let pv = Vector3::new(v_air.x, v_air.y, 0.0);
        torque -= omega_hub.cross(&pv) * c;
        torque.x -= c * (w.x * omega_zz - w.z * omega_zx);
        torque.y -= c * (w.y * omega_zz - w.z * omega_zy);
        torque.z -= c * (w.z * omega_rxy2 - w.x * omega_zx - w.y * omega_zy);
    }
    torque -= m.rotational_drag.component_mul(&w);

    // Only a gear point within reach of the ground can touch it.
    if fx.ground_contact && x.pos_ned_m.z + m.contact.reach_m >= 0.0 {
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_fn(|i, j| r[i][j]));
        let c = contact_wrench(&m.contact, &x.pos_ned_m, &r, &v, &w);
        force += c.force_body_n;
        torque += c.torque_body_nm;
    }

    // R^T·(0, 0, m·g) is m·g times the third row of R.
    let gravity_body = row_z.transpose() * (m.mass_kg * GRAVITY_MPS2);
    deriv.pos_ned_m = mul(&r, &v);
    deriv.vel_body_mps = (force + gravity_body) * m.inv_mass - w.cross(&v);

    let h_rotor = Vector3::new(0.0, 0.0, h_rotor_z);
    let net = torque - w.cross(&(m.inertia * w + h_rotor)) - Vector3::new(0.0, 0.0, h_rotor_dot_z);
    deriv.rate_body_radps = m.inertia_inv * net;
    deriv.att = times_pure(&x.att, &(w * 0.5));

    force
}
