//! The checks a Riccati problem must pass before it is solved: finite entries, fitting
//! sizes, Q symmetric positive semidefinite, R symmetric positive definite (Cholesky), and
//! (A, B) stabilizable by the PBH rank test on each mode outside the stable region.

use nalgebra::{Complex, DMatrix};

use super::eig::eigenvalues;
use super::error::AnalysisError;

/// Where a mode counts as unstable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Time {
    /// Re λ ≥ 0 is unstable.
    Continuous,
    /// |λ| ≥ 1 is unstable.
    Discrete,
}

/// Symmetry is judged to this fraction of the matrix's largest entry.
const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// Every entry finite.
pub fn finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), AnalysisError> {
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            if !m[(r, c)].is_finite() {
                return Err(AnalysisError::NonFinite {
                    name,
                    row: r,
                    col: c,
                });
            }
        }
    }
    Ok(())
}

fn shape(
    name: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), AnalysisError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(AnalysisError::Shape {
            name,
            rows: m.nrows(),
            cols: m.ncols(),
            expected: format!("{rows}×{cols}"),
        });
    }
    Ok(())
}

fn asymmetry(m: &DMatrix<f64>) -> f64 {
    (m - m.transpose()).amax() / m.amax().max(f64::MIN_POSITIVE)
}

/// Sizes and finiteness of (A, B, Q, R), Q ⪰ 0, R ≻ 0.
pub fn riccati_inputs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(), AnalysisError> {
    let n = a.nrows();
    let m = b.ncols();
    shape("A", a, n, n)?;
    shape("B", b, n, m)?;
    shape("Q", q, n, n)?;
    shape("R", r, m, m)?;
    for (name, x) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        finite(name, x)?;
    }
    if asymmetry(q) > SYMMETRY_TOLERANCE {
        return Err(AnalysisError::QNotPsd("it is not symmetric".into()));
    }
    let min_q = q.clone().symmetric_eigen().eigenvalues.min();
    // Rounding in the eigen-solver leaves a PSD matrix's zero eigenvalues at ±ε·‖Q‖.
    if min_q < -1e-12 * q.amax().max(1.0) {
        return Err(AnalysisError::QNotPsd(format!(
            "its smallest eigenvalue is {min_q:.3e}"
        )));
    }
    if asymmetry(r) > SYMMETRY_TOLERANCE {
        return Err(AnalysisError::RNotPd("it is not symmetric".into()));
    }
    if r.clone().cholesky().is_none() {
        let min_r = r.clone().symmetric_eigen().eigenvalues.min();
        return Err(AnalysisError::RNotPd(format!(
            "Cholesky fails (smallest eigenvalue {min_r:.3e})"
        )));
    }
    Ok(())
}

/// R⁻¹ by its Cholesky factor (R was checked positive definite by [`riccati_inputs`]; a
/// factorization that still fails says so).
pub fn r_inverse(r: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    Ok(r.clone()
        .cholesky()
        .ok_or_else(|| AnalysisError::RNotPd("Cholesky fails".into()))?
        .inverse())
}

/// `re±imi`, for messages.
pub fn format_complex(z: Complex<f64>) -> String {
    if z.im == 0.0 {
        format!("{:.6}", z.re)
    } else {
        format!("{:.6}{:+.6}i", z.re, z.im)
    }
}

/// PBH: every eigenvalue λ of A outside the stable region must have rank [A − λI, B] = n.
/// Eigenvalues within √ε·‖A‖ of the boundary's special points (0, or 1 in discrete time)
/// are tested there exactly: a Jordan block's eigenvalues scatter by about that much.
pub fn stabilizable(a: &DMatrix<f64>, b: &DMatrix<f64>, time: Time) -> Result<(), AnalysisError> {
    let n = a.nrows();
    let scale = a.amax().max(b.amax()).max(1.0);
    let snap = f64::EPSILON.sqrt() * scale;
    for lam in eigenvalues(a, "A")? {
        let anchor = match time {
            Time::Continuous => Complex::new(0.0, 0.0),
            Time::Discrete => Complex::new(1.0, 0.0),
        };
        let lam = if (lam - anchor).norm() < snap {
            anchor
        } else {
            lam
        };
        let unstable = match time {
            Time::Continuous => lam.re >= -snap,
            Time::Discrete => lam.norm() >= 1.0 - snap,
        };
        if !unstable {
            continue;
        }
        let mut m = DMatrix::<Complex<f64>>::zeros(n, n + b.ncols());
        for r in 0..n {
            for c in 0..n {
                m[(r, c)] = Complex::new(a[(r, c)], 0.0);
            }
            m[(r, r)] -= lam;
            for c in 0..b.ncols() {
                m[(r, n + c)] = Complex::new(b[(r, c)], 0.0);
            }
        }
        let sv = m.singular_values();
        let (max, min) = (sv.max(), sv.min());
        if min <= 1e-9 * max {
            return Err(AnalysisError::NotStabilizable {
                eigenvalue: format_complex(lam),
            });
        }
    }
    Ok(())
}
