//! Ground contact: each landing-gear point below the ground plane (pd > 0 at that point)
//! pushes back with a unilateral spring-damper, and the ground holds it tangentially with a
//! stiff viscous stick capped by Coulomb friction. Stiffness and damping are chosen per
//! airframe (ω ≈ 300 rad/s, three times critical damping) so a resting vehicle sinks a
//! fraction of a millimetre, lands without bouncing and stays inside RK4's stability at 1 kHz.

use airframe::Gear;
use nalgebra::{Rotation3, Vector3};

/// At most this many gear points (fixed so contact evaluation never allocates).
pub const MAX_GEAR_POINTS: usize = 8;

/// The gear and its contact law.
#[derive(Debug, Clone, Copy)]
pub struct ContactLaw {
    pub points_m: [Vector3<f64>; MAX_GEAR_POINTS],
    pub count: usize,
    pub stiffness_n_per_m: f64,
    pub damping_ns_per_m: f64,
    pub friction_coeff: f64,
    pub tangential_damping_ns_per_m: f64,
    /// The lowest point's depth below the CG when level: skip the loop well above ground.
    pub reach_m: f64,
}

impl ContactLaw {
    /// From the airframe's gear (extra points beyond the maximum are ignored).
    pub fn from_gear(g: &Gear) -> ContactLaw {
        let mut points_m = [Vector3::zeros(); MAX_GEAR_POINTS];
        let count = g.points_m.len().min(MAX_GEAR_POINTS);
        points_m[..count].copy_from_slice(&g.points_m[..count]);
        let reach_m = g.points_m.iter().map(|p| p.norm()).fold(0.0, f64::max);
        ContactLaw {
            points_m,
            count,
            stiffness_n_per_m: g.stiffness_n_per_m,
            damping_ns_per_m: g.damping_ns_per_m,
            friction_coeff: g.friction_coeff,
            tangential_damping_ns_per_m: g.tangential_damping_ns_per_m,
            reach_m,
        }
    }

    /// The CG's down-position at which the level vehicle rests in equilibrium on its gear
    /// under weight `weight_n` (every point loaded equally: the gear is symmetric about the CG).
    pub fn resting_pd_m(&self, weight_n: f64) -> f64 {
        let depth = self.points_m[..self.count]
            .iter()
            .map(|p| p.z)
            .fold(f64::MIN, f64::max);
        let loaded = self.points_m[..self.count]
            .iter()
            .filter(|p| p.z == depth)
            .count()
            .max(1);
        -depth + weight_n / (loaded as f64 * self.stiffness_n_per_m)
    }
}

impl ContactLaw {
    /// True when any gear point is at or below the ground plane.
    pub fn touching(&self, pos_ned_m: &Vector3<f64>, r: &Rotation3<f64>) -> bool {
        pos_ned_m.z + self.reach_m >= 0.0
            && self.points_m[..self.count]
                .iter()
                .any(|p| pos_ned_m.z + point_down_m(r, p) > 0.0)
    }
}

/// The NED down-offset of body point `p` from the CG: the z row of R only.
#[inline]
fn point_down_m(r: &Rotation3<f64>, p: &Vector3<f64>) -> f64 {
    let m = r.matrix();
    m[(2, 0)] * p.x + m[(2, 1)] * p.y + m[(2, 2)] * p.z
}

/// The ground's force and moment on the body, body axes.
#[derive(Debug, Clone, Copy)]
pub struct ContactWrench {
    pub force_body_n: Vector3<f64>,
    pub torque_body_nm: Vector3<f64>,
}

/// Evaluate the contact law at a pose and body velocity (ground plane at pd = 0).
#[inline]
pub fn contact_wrench(
    law: &ContactLaw,
    pos_ned_m: &Vector3<f64>,
    r: &Rotation3<f64>,
    vel_body_mps: &Vector3<f64>,
    rate_body_radps: &Vector3<f64>,
) -> ContactWrench {
    let mut out = ContactWrench {
        force_body_n: Vector3::zeros(),
        torque_body_nm: Vector3::zeros(),
    };
    if pos_ned_m.z + law.reach_m < 0.0 {
        return out;
    }
    let r_bi = r.transpose();
    for p in &law.points_m[..law.count] {
        let depth = pos_ned_m.z + point_down_m(r, p);
        if depth <= 0.0 {
            continue;
        }
        let v_point = r * (vel_body_mps + rate_body_radps.cross(p));
        // Unilateral: the ground pushes, never pulls.
        let normal = (law.stiffness_n_per_m * depth + law.damping_ns_per_m * v_point.z).max(0.0);
        let mut tangential =
            -law.tangential_damping_ns_per_m * Vector3::new(v_point.x, v_point.y, 0.0);
        let limit = law.friction_coeff * normal;
        let t = tangential.norm();
        if t > limit {
            tangential *= limit / t;
        }
        let f_body = r_bi * (tangential + Vector3::new(0.0, 0.0, -normal));
        out.force_body_n += f_body;
        out.torque_body_nm += p.cross(&f_body);
    }
    out
}
