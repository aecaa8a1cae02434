//! Linearization at a trim by central differences of the plant's own derivative.
//!
//! States (12): position NED (m), velocity NED (m/s), attitude error δθ (rad, a rotation
//! vector in body axes: q = q_trim ⊗ exp(δθ/2)), body rates (rad/s). With the motors as
//! states, each rotor's speed follows (16 for a quad, 18 for a hexa). Inputs: the rotor speed
//! commands (rad/s, physical order). Without the motors, each rotor's speed is taken equal
//! to its command — the motor lag folded out — so the 12-state model's input is rotor speed.
//! Everything is a deviation from the trim.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};

use super::plant_point::AnalysisPlant;
use super::trim::Trim;

/// A linear model ẋ = A·x + B·u with its state and input names (units in the names).
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// n×n: the state matrix (or Φ of a discrete model).
    pub a: DMatrix<f64>,
    /// n×m: the input matrix (or Γ).
    pub b: DMatrix<f64>,
    /// The state order, units in the names.
    pub states: Vec<String>,
    /// The input order: `cmd_M1_radps`…, physical rotor order (not HIL channels).
    pub inputs: Vec<String>,
}

/// The rigid-body states, in order.
pub const RIGID_STATES: [&str; 12] = [
    "pn_m",
    "pe_m",
    "pd_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "dtheta_x_rad",
    "dtheta_y_rad",
    "dtheta_z_rad",
    "p_radps",
    "q_radps",
    "r_radps",
];

/// The inverse right Jacobian of SO(3): δθ̇ = J_r⁻¹(δθ)·ω for R = R_trim·Exp(δθ).
fn inverse_right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t = phi.norm();
    let k = phi.cross_matrix();
    // 1/θ² − (1 + cos θ)/(2θ·sin θ), which tends to 1/12 (its series below 1e-4 rad).
    let c = if t < 1e-4 {
        1.0 / 12.0 + t * t / 720.0
    } else {
        1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    Matrix3::identity() + k * 0.5 + k * k * c
}

struct Linearizer<'a> {
    plant: &'a AnalysisPlant,
    trim: &'a Trim,
    motors: bool,
}

impl Linearizer<'_> {
    fn n(&self) -> usize {
        12 + if self.motors {
            self.plant.rotor_count()
        } else {
            0
        }
    }

    /// ẋ of the deviation state at deviation x and input deviation u.
    fn f(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        let nr = self.plant.rotor_count();
        let dtheta = Vector3::new(x[6], x[7], x[8]);
        let att = self.trim.attitude * UnitQuaternion::from_scaled_axis(dtheta);
        let vel_ned = self.trim.velocity_ned_mps + Vector3::new(x[3], x[4], x[5]);
        let rate = Vector3::new(x[9], x[10], x[11]);
        let cmd: Vec<f64> = (0..nr).map(|i| self.trim.rotor_radps[i] + u[i]).collect();
        let rotor: Vec<f64> = if self.motors {
            (0..nr)
                .map(|i| self.trim.rotor_radps[i] + x[12 + i])
                .collect()
        } else {
            cmd.clone()
        };
        let mut s = self.plant.state(&att, &vel_ned, &rate, &rotor);
        s.pos_ned_m += Vector3::new(x[0], x[1], x[2]);
        let d = self.plant.derivative(&s, &cmd);
        let r = att.to_rotation_matrix();
        // d/dt (R·v_B) = R·(v̇_B + ω × v_B).
        let vel_ned_dot = r * (d.vel_body_mps + s.rate_body_radps.cross(&s.vel_body_mps));
        // The body rate the quaternion derivative implies: ω = 2·vec(q̄ ⊗ q̇).
        let omega = (s.att.conjugate() * d.att).vector() * 2.0;
        let dtheta_dot =
            inverse_right_jacobian(&dtheta) * Vector3::new(omega[0], omega[1], omega[2]);
        let mut out = DVector::zeros(self.n());
        out.rows_mut(0, 3).copy_from(&d.pos_ned_m);
        out.rows_mut(3, 3).copy_from(&vel_ned_dot);
        out.rows_mut(6, 3).copy_from(&dtheta_dot);
        out.rows_mut(9, 3).copy_from(&d.rate_body_radps);
        if self.motors {
            out.rows_mut(12, nr).copy_from_slice(&d.rotor_radps[..nr]);
        }
        out
    }
}

/// Central-difference step for each state: each chosen where truncation (h²·f‴/6) and
/// rounding (ε·|f|/h) are both below 1e-10 at a multirotor's magnitudes.
fn state_step(i: usize) -> f64 {
    match i {
        0..=2 => 1e-3,
        3..=5 => 1e-4,
        6..=11 => 1e-5,
        _ => 1e-2,
    }
}

/// A and B at `trim`; `motors` keeps the rotor speeds as states.
pub fn linearize(plant: &AnalysisPlant, trim: &Trim, motors: bool) -> StateSpace {
    let lin = Linearizer {
        plant,
        trim,
        motors,
    };
    let n = lin.n();
    let m = plant.rotor_count();
    let x0 = DVector::zeros(n);
    let u0 = DVector::zeros(m);
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        let h = state_step(j);
        let mut xp = x0.clone();
        let mut xm = x0.clone();
        xp[j] = h;
        xm[j] = -h;
        a.set_column(j, &((lin.f(&xp, &u0) - lin.f(&xm, &u0)) / (2.0 * h)));
    }
    let mut b = DMatrix::zeros(n, m);
    for j in 0..m {
        // Thrust is quadratic in rotor speed, so the central difference is exact but for
        // rounding; 1e-2 rad/s keeps that at 1e-13.
        let h = 1e-2;
        let mut up = u0.clone();
        let mut um = u0.clone();
        up[j] = h;
        um[j] = -h;
        b.set_column(j, &((lin.f(&x0, &up) - lin.f(&x0, &um)) / (2.0 * h)));
    }
    let names = plant.rotor_names();
    let mut states: Vec<String> = RIGID_STATES.iter().map(|s| s.to_string()).collect();
    if motors {
        states.extend(names.iter().map(|r| format!("omega_{r}_radps")));
    }
    StateSpace {
        a,
        b,
        states,
        inputs: names.iter().map(|r| format!("cmd_{r}_radps")).collect(),
    }
}
