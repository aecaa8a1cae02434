//! Lyapunov and Stein equations by their Kronecker form: for the n ≤ 18 of a multirotor a
//! dense n²×n² LU (324² at most) is exact to rounding and costs milliseconds.
//!
//! vec is column-major, as nalgebra stores: vec(A·X·B) = (Bᵀ ⊗ A)·vec(X).

use nalgebra::{DMatrix, DVector};

use super::error::AnalysisError;

fn unvec(v: DVector<f64>, n: usize) -> DMatrix<f64> {
    let x = DMatrix::from_column_slice(n, n, v.as_slice());
    // The exact solution of a symmetric right-hand side is symmetric; keep it so.
    (&x + x.transpose()) * 0.5
}

/// X with Aᵀ·X + X·A + M = 0.
pub fn lyapunov(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    let i = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    let k = i.kronecker(&at) + at.kronecker(&i);
    let rhs = -DVector::from_column_slice(m.as_slice());
    let v = k
        .lu()
        .solve(&rhs)
        .ok_or(AnalysisError::Singular("Lyapunov equation"))?;
    Ok(unvec(v, n))
}

/// X with Aᵀ·X·A − X + M = 0.
pub fn stein(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    let at = a.transpose();
    let k = DMatrix::<f64>::identity(n * n, n * n) - at.kronecker(&at);
    let rhs = DVector::from_column_slice(m.as_slice());
    let v = k
        .lu()
        .solve(&rhs)
        .ok_or(AnalysisError::Singular("Stein equation"))?;
    Ok(unvec(v, n))
}
