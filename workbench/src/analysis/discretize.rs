//! Zero-order-hold discretization: exp([[A, B], [0, 0]]·dt) = [[Φ, Γ], [0, I]], by
//! nalgebra's matrix exponential (scaling and squaring with Padé approximants, Higham's
//! 2005 algorithm as SciPy's `expm`; the fixtures check it against SciPy).

use nalgebra::DMatrix;

use super::error::AnalysisError;
use super::linearize::StateSpace;

/// The controller rate the discrete design is for by default (SPEC §3's sensor rate).
pub const DEFAULT_RATE_HZ: f64 = 250.0;

/// Φ and Γ of x[k+1] = Φ·x[k] + Γ·u[k] with u held over each period of 1/`rate_hz`.
pub fn zoh(ss: &StateSpace, rate_hz: f64) -> Result<StateSpace, AnalysisError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(AnalysisError::BadRate(rate_hz));
    }
    let (phi, gamma) = zoh_matrices(&ss.a, &ss.b, 1.0 / rate_hz);
    Ok(StateSpace {
        a: phi,
        b: gamma,
        states: ss.states.clone(),
        inputs: ss.inputs.clone(),
    })
}

/// Φ, Γ for sample time `dt_s`.
pub fn zoh_matrices(a: &DMatrix<f64>, b: &DMatrix<f64>, dt_s: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut blk = DMatrix::zeros(n + m, n + m);
    blk.view_mut((0, 0), (n, n)).copy_from(&(a * dt_s));
    blk.view_mut((0, n), (n, m)).copy_from(&(b * dt_s));
    let e = blk.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}
