//! Levenberg–Marquardt least squares with a forward-difference Jacobian, and each fitted
//! parameter's confidence interval from the Jacobian at the solution.
//!
//! Written here rather than taken from the `levenberg-marquardt` crate: its current release
//! (0.15) is built on nalgebra 0.34, and the workspace is on 0.35 — two nalgebras would mean
//! converting every vector at the seam. The method is Marquardt's (1963) with Nielsen's
//! damping update (ν doubling on a rejected step, the gain ratio shrinking μ on an accepted
//! one), the scaling `diag(JᵀJ)` making the damping unit-free per parameter.

use nalgebra::{DMatrix, DVector};

/// Iterations before giving up.
const MAX_ITERATIONS: usize = 100;
/// Converged when a step changes no parameter by more than this fraction of its size.
const STEP_TOLERANCE: f64 = 1e-10;
/// Converged when the linear model promises less than this fraction of the cost.
const COST_TOLERANCE: f64 = 1e-14;
/// Relative forward-difference step for the Jacobian.
const JACOBIAN_STEP: f64 = 1e-6;
/// Two-sided 95 % normal quantile.
pub const Z95: f64 = 1.959_964;

/// A converged fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The parameters at the minimum.
    pub x: DVector<f64>,
    /// Each parameter's 95 % confidence half-width.
    pub ci95: DVector<f64>,
    /// RMS of the residuals at the minimum.
    pub rms: f64,
    /// Residuals used.
    pub n: usize,
    pub iterations: usize,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LmError {
    #[error("the residuals are not finite at the starting point")]
    NonFiniteStart,
    #[error("fewer residuals ({residuals}) than parameters ({params})")]
    TooFewResiduals { residuals: usize, params: usize },
    #[error("the parameters cannot be told apart by these signals (singular normal matrix)")]
    Singular,
    #[error("no convergence in {0} iterations")]
    NoConvergence(usize),
}

/// Minimizes ‖r(x)‖² from `x0`. `scale[i]` is a typical size of parameter i (its
/// finite-difference step is `JACOBIAN_STEP·max(|x_i|, scale_i)`). `samples_per_residual`
/// is how many residuals carry one independent sample's information (a low-pass filter
/// correlates neighbours): the confidence intervals are widened by its square root.
pub fn minimize(
    residuals: impl Fn(&DVector<f64>) -> DVector<f64>,
    x0: DVector<f64>,
    scale: &DVector<f64>,
    samples_per_residual: f64,
) -> Result<Fit, LmError> {
    let p = x0.len();
    let mut x = x0;
    let mut r = residuals(&x);
    if !r.iter().all(|v| v.is_finite()) {
        return Err(LmError::NonFiniteStart);
    }
    if r.len() <= p {
        return Err(LmError::TooFewResiduals {
            residuals: r.len(),
            params: p,
        });
    }
    let mut cost = r.norm_squared();
    let mut j = jacobian(&residuals, &x, &r, scale);
    // Dimensionless: the damping is scaled by diag(JᵀJ).
    let mut mu = 1e-3;
    let mut nu = 2.0;
    for it in 1..=MAX_ITERATIONS {
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        let mut a = jtj.clone();
        for i in 0..p {
            a[(i, i)] += mu * jtj[(i, i)].max(1e-300);
        }
        let Some(step) = a.cholesky().map(|c| c.solve(&(-&g))) else {
            return Err(LmError::Singular);
        };
        let trial = &x + &step;
        let r_trial = residuals(&trial);
        let cost_trial = r_trial.norm_squared();
        // The gain ratio: actual over the linear model's predicted decrease.
        let predicted = -(step.dot(&g) * 2.0 + (&j * &step).norm_squared());
        if predicted <= COST_TOLERANCE * cost {
            // Nothing left to gain at this damping: at the minimum to rounding.
            return finish(x, &r, &j, samples_per_residual, it);
        }
        let rho = (cost - cost_trial) / predicted.max(1e-300);
        if cost_trial.is_finite() && rho > 0.0 {
            let small = step
                .iter()
                .zip(trial.iter().zip(scale.iter()))
                .all(|(s, (x, sc))| s.abs() <= STEP_TOLERANCE * x.abs().max(*sc));
            x = trial;
            r = r_trial;
            cost = cost_trial;
            j = jacobian(&residuals, &x, &r, scale);
            mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
            nu = 2.0;
            if small {
                return finish(x, &r, &j, samples_per_residual, it);
            }
        } else {
            mu *= nu;
            nu *= 2.0;
            if !mu.is_finite() {
                return Err(LmError::NoConvergence(it));
            }
        }
    }
    Err(LmError::NoConvergence(MAX_ITERATIONS))
}

fn jacobian(
    residuals: &impl Fn(&DVector<f64>) -> DVector<f64>,
    x: &DVector<f64>,
    r: &DVector<f64>,
    scale: &DVector<f64>,
) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(r.len(), x.len());
    for i in 0..x.len() {
        let h = JACOBIAN_STEP * x[i].abs().max(scale[i]);
        let mut xh = x.clone();
        xh[i] += h;
        let rh = residuals(&xh);
        j.set_column(i, &((rh - r) / h));
    }
    j
}

/// The covariance σ²(JᵀJ)⁻¹, σ² from the residuals, widened for correlated residuals.
fn finish(
    x: DVector<f64>,
    r: &DVector<f64>,
    j: &DMatrix<f64>,
    samples_per_residual: f64,
    iterations: usize,
) -> Result<Fit, LmError> {
    let (n, p) = (r.len(), x.len());
    let sigma2 = r.norm_squared() / (n - p) as f64;
    let cov = (j.transpose() * j).try_inverse().ok_or(LmError::Singular)?
        * (sigma2 * samples_per_residual.max(1.0));
    let ci95 = DVector::from_iterator(p, (0..p).map(|i| Z95 * cov[(i, i)].max(0.0).sqrt()));
    Ok(Fit {
        x,
        ci95,
        rms: (r.norm_squared() / n as f64).sqrt(),
        n,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_an_exponential_decay_and_brackets_the_truth() {
        // y = a·exp(−t/τ) + noise-free: the fit lands on (a, τ) to the solver's tolerance.
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let (a, tau) = (3.0, 0.35);
        let y: Vec<f64> = t.iter().map(|t| a * (-t / tau).exp()).collect();
        let fit = minimize(
            |x| {
                DVector::from_iterator(
                    t.len(),
                    t.iter().zip(&y).map(|(t, y)| x[0] * (-t / x[1]).exp() - y),
                )
            },
            DVector::from_vec(vec![1.0, 1.0]),
            &DVector::from_vec(vec![1.0, 0.1]),
            1.0,
        )
        .expect("converges");
        assert!(
            (fit.x[0] - a).abs() < 1e-8 && (fit.x[1] - tau).abs() < 1e-8,
            "{:?}",
            fit.x
        );
    }

    #[test]
    fn a_parameter_the_residuals_ignore_is_singular() {
        let fit = minimize(
            |x| DVector::from_vec(vec![x[0] - 1.0, x[0] + 1.0, 2.0 * x[0]]),
            DVector::from_vec(vec![0.5, 0.5]),
            &DVector::from_vec(vec![1.0, 1.0]),
            1.0,
        );
        assert_eq!(fit.err(), Some(LmError::Singular));
    }
}
