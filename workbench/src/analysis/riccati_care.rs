//! The continuous algebraic Riccati equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0 and the LQR gain
//! K = R⁻¹BᵀP.
//!
//! The stabilizing P spans the stable invariant subspace of the Hamiltonian
//! H = [[A, −G], [−Q, −Aᵀ]], G = BR⁻¹Bᵀ. Its matrix sign function W = sign(H) comes from
//! Newton's iteration Z ← (Z/c + c·Z⁻¹)/2 with determinant scaling c = |det Z|^(1/2n)
//! (Byers 1987); then (W + I)·[I; P] = 0 gives P by least squares. Newton–Kleinman steps
//! (a Lyapunov solve each) polish P to rounding, and the residual is checked.

use nalgebra::{Complex, DMatrix};

use super::checks::{self, Time};
use super::eig::eigenvalues;
use super::error::AnalysisError;
use super::lyapunov::lyapunov;
use super::polish::{improves, polish};

pub use super::polish::RESIDUAL_LIMIT;

/// A solved LQR design.
#[derive(Debug, Clone)]
pub struct Lqr {
    /// The stabilizing solution of the Riccati equation.
    pub p: DMatrix<f64>,
    /// The state-feedback gain, u = −K·x (rows: inputs, columns: states).
    pub k: DMatrix<f64>,
    /// ‖residual‖_F / (sum of the terms' Frobenius norms).
    pub residual: f64,
    /// Eigenvalues of A − BK (continuous) or Φ − ΓK (discrete).
    pub closed_loop: Vec<Complex<f64>>,
}

/// ‖AᵀP + PA − PGP + Q‖_F over ‖AᵀP‖_F + ‖PA‖_F + ‖PGP‖_F + ‖Q‖_F.
pub fn care_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let atp = a.transpose() * p;
    let pa = p * a;
    let pgp = p * g * p;
    let r = &atp + &pa - &pgp + q;
    r.norm() / (atp.norm() + pa.norm() + pgp.norm() + q.norm()).max(f64::MIN_POSITIVE)
}

/// log|det Z| from its LU factors, or None when singular.
fn log_abs_det(z: &DMatrix<f64>) -> Option<f64> {
    let u = z.clone().lu().u();
    let mut s = 0.0;
    for i in 0..u.nrows() {
        let d = u[(i, i)].abs();
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        s += d.ln();
    }
    Some(s)
}

/// sign(H) by the scaled Newton iteration.
fn matrix_sign(h: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n2 = h.nrows();
    let mut z = h.clone();
    for _ in 0..100 {
        let zinv = z
            .clone()
            .try_inverse()
            .ok_or(AnalysisError::Singular("Hamiltonian sign iteration"))?;
        let c = (log_abs_det(&z).ok_or(AnalysisError::Singular("Hamiltonian sign iteration"))?
            / n2 as f64)
            .exp();
        let next = (&z / c + zinv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-13 {
            return Ok(z);
        }
    }
    // Not converged to 1e-13: the refinement and residual check below decide.
    Ok(z)
}

/// P from sign(H): [W12; W22 + I]·P = −[W11 + I; W21].
fn p_from_sign(w: &DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, AnalysisError> {
    let i = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.rows_mut(0, n).copy_from(&w.view((0, n), (n, n)));
    lhs.rows_mut(n, n).copy_from(&(w.view((n, n), (n, n)) + &i));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.rows_mut(0, n)
        .copy_from(&-(w.view((0, 0), (n, n)) + &i));
    rhs.rows_mut(n, n).copy_from(&-w.view((n, 0), (n, n)));
    let p = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|_| AnalysisError::Singular("stable subspace of the Hamiltonian"))?;
    Ok((&p + p.transpose()) * 0.5)
}

/// Solve the CARE for (A, B, Q, R), checked, with its gain and closed-loop eigenvalues.
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Lqr, AnalysisError> {
    checks::riccati_inputs(a, b, q, r)?;
    checks::stabilizable(a, b, Time::Continuous)?;
    let n = a.nrows();
    let r_inv = checks::r_inverse(r)?;
    let g = b * &r_inv * b.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&-&g);
    h.view_mut((n, 0), (n, n)).copy_from(&-q);
    h.view_mut((n, n), (n, n)).copy_from(&-a.transpose());
    let w = matrix_sign(&h)?;
    let first = p_from_sign(&w, n)?;
    // Newton–Kleinman: with K = R⁻¹BᵀP, (A − BK)ᵀP⁺ + P⁺(A − BK) + Q + KᵀRK = 0.
    let (p, residual) = polish(
        "continuous algebraic Riccati equation",
        first,
        |p| care_residual(a, &g, q, p),
        |p| {
            let k = &r_inv * b.transpose() * p;
            lyapunov(&(a - b * &k), &(q + k.transpose() * r * &k)).ok()
        },
    )?;
    let k = &r_inv * b.transpose() * &p;
    let closed_loop = eigenvalues(&(a - b * &k), "A − BK")?;
    if let Some(l) = closed_loop.iter().find(|l| !improves(l.re, 0.0)) {
        return Err(AnalysisError::NotStabilizable {
            eigenvalue: checks::format_complex(*l),
        });
    }
    Ok(Lqr {
        p,
        k,
        residual,
        closed_loop,
    })
}
