//! The last stage of both Riccati solvers: Newton steps from a first solution while each
//! lowers the residual, then the residual check every solution must pass.

use nalgebra::DMatrix;

use super::error::AnalysisError;

/// The residual the solution must reach, relative to the sizes of its terms.
pub const RESIDUAL_LIMIT: f64 = 1e-9;
/// Below this the residual is at rounding level and another step cannot help.
const ROUNDING_RESIDUAL: f64 = 1e-15;
/// Newton converges quadratically from the first solution: a handful of steps is plenty.
const MAX_STEPS: usize = 6;

/// `new < old`, false for a NaN: the one comparison every acceptance test here makes.
pub(crate) fn improves(new: f64, old: f64) -> bool {
    new < old
}

/// Polish `p` by `step` (one Newton step: Newton–Kleinman or Hewer) while `residual` falls;
/// the polished P and its residual, or the `equation`'s refusal when above the limit.
pub(crate) fn polish(
    equation: &'static str,
    mut p: DMatrix<f64>,
    residual: impl Fn(&DMatrix<f64>) -> f64,
    step: impl Fn(&DMatrix<f64>) -> Option<DMatrix<f64>>,
) -> Result<(DMatrix<f64>, f64), AnalysisError> {
    let mut res = residual(&p);
    for _ in 0..MAX_STEPS {
        if res < ROUNDING_RESIDUAL {
            break;
        }
        let Some(next) = step(&p) else { break };
        let next_res = residual(&next);
        if !improves(next_res, res) {
            break;
        }
        p = next;
        res = next_res;
    }
    if !improves(res, RESIDUAL_LIMIT) {
        return Err(AnalysisError::RiccatiResidual {
            equation,
            residual: res,
            limit: RESIDUAL_LIMIT,
        });
    }
    Ok((p, res))
}
