//! The discrete algebraic Riccati equation
//! P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q and the gain K = (R + BᵀPB)⁻¹BᵀPA.
//!
//! The structure-preserving doubling algorithm (Chu, Fan, Lin & Wang 2004) converges
//! quadratically: A₀ = A, G₀ = BR⁻¹Bᵀ, H₀ = Q; with W = I + GₖHₖ,
//! Aₖ₊₁ = Aₖ·W⁻¹·Aₖ, Gₖ₊₁ = Gₖ + Aₖ·W⁻¹·Gₖ·Aₖᵀ, Hₖ₊₁ = Hₖ + Aₖᵀ·Hₖ·W⁻¹·Aₖ, and Hₖ → P.
//! Hewer's iteration (a Stein solve each) then polishes P, and the residual is checked.

use nalgebra::DMatrix;

use super::checks::{self, Time};
use super::eig::eigenvalues;
use super::error::AnalysisError;
use super::lyapunov::stein;
use super::polish::{improves, polish};
use super::riccati_care::Lqr;

/// ‖AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q‖_F over the sum of the terms' norms.
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let atpa = a.transpose() * p * a;
    let btpa = b.transpose() * p * a;
    let s = r + b.transpose() * p * b;
    let Some(x) = s.lu().solve(&btpa) else {
        return f64::INFINITY;
    };
    let corr = btpa.transpose() * x;
    let res = &atpa - p - &corr + q;
    res.norm() / (atpa.norm() + p.norm() + corr.norm() + q.norm()).max(f64::MIN_POSITIVE)
}

fn gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    (r + b.transpose() * p * b)
        .lu()
        .solve(&(b.transpose() * p * a))
}

fn sda(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    let i = DMatrix::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (a.clone(), g.clone(), q.clone());
    for _ in 0..200 {
        let w = (&i + &gk * &hk).lu();
        let w_ak = w
            .solve(&ak)
            .ok_or(AnalysisError::Singular("doubling step"))?;
        let w_gk = w
            .solve(&gk)
            .ok_or(AnalysisError::Singular("doubling step"))?;
        let h_next = &hk + ak.transpose() * &hk * &w_ak;
        let g_next = &gk + &ak * w_gk * ak.transpose();
        let a_next = &ak * w_ak;
        let change = (&h_next - &hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        hk = (&h_next + h_next.transpose()) * 0.5;
        gk = (&g_next + g_next.transpose()) * 0.5;
        ak = a_next;
        if change < 1e-15 {
            break;
        }
    }
    Ok(hk)
}

/// Solve the DARE for (A, B, Q, R), checked, with its gain and closed-loop eigenvalues.
pub fn dlqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Lqr, AnalysisError> {
    checks::riccati_inputs(a, b, q, r)?;
    checks::stabilizable(a, b, Time::Discrete)?;
    let r_inv = checks::r_inverse(r)?;
    let g = b * &r_inv * b.transpose();
    let first = sda(a, &g, q)?;
    // Hewer: with K from P, (A − BK)ᵀP⁺(A − BK) − P⁺ + Q + KᵀRK = 0.
    let (p, residual) = polish(
        "discrete algebraic Riccati equation",
        first,
        |p| dare_residual(a, b, q, r, p),
        |p| {
            let k = gain(a, b, r, p)?;
            stein(&(a - b * &k), &(q + k.transpose() * r * &k)).ok()
        },
    )?;
    let k = gain(a, b, r, &p).ok_or(AnalysisError::Singular("R + BᵀPB"))?;
    let closed_loop = eigenvalues(&(a - b * &k), "Φ − ΓK")?;
    if let Some(l) = closed_loop.iter().find(|l| !improves(l.norm(), 1.0)) {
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
