//! The LQR weights: defaults for a multirotor by Bryson's rule (each weight 1/(largest
//! acceptable deviation)²), and lists of diagonal weights as the command line gives them.

use nalgebra::{DMatrix, DVector};

use super::error::AnalysisError;

/// Largest acceptable deviations behind the default Q: 0.5 m of position, 1 m/s of
/// velocity, 0.2 rad (11°) of attitude, 1 rad/s of body rate, and 200 rad/s of rotor speed
/// (a fifth of a 5-inch quad's hover speed) for a motor state.
pub const BRYSON_STATE_MAX: [f64; 5] = [0.5, 1.0, 0.2, 1.0, 200.0];
/// Largest acceptable rotor speed command deviation behind the default R, rad/s.
pub const BRYSON_INPUT_MAX_RADPS: f64 = 200.0;

/// The default Q diagonal for `n` states (12 rigid-body, then the rotor speeds).
pub fn default_q_diag(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let max = BRYSON_STATE_MAX[(i / 3).min(4)];
            1.0 / (max * max)
        })
        .collect()
}

/// The default R diagonal for `m` rotor commands.
pub fn default_r_diag(m: usize) -> Vec<f64> {
    vec![1.0 / (BRYSON_INPUT_MAX_RADPS * BRYSON_INPUT_MAX_RADPS); m]
}

/// A comma-separated list of `expected` numbers (`--q`, `--r`). NaN and infinity parse:
/// the Riccati checks refuse them, naming the matrix and entry.
pub fn parse_diag(
    name: &'static str,
    text: &str,
    expected: usize,
) -> Result<Vec<f64>, AnalysisError> {
    let bad = |why: String| AnalysisError::BadWeights { name, why };
    let values: Vec<f64> = text
        .split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .map_err(|_| bad(format!("{s:?} is not a number")))
        })
        .collect::<Result<_, _>>()?;
    if values.len() != expected {
        return Err(bad(format!(
            "{} values given, the model needs {expected}",
            values.len()
        )));
    }
    Ok(values)
}

/// The diagonal matrix of `d`.
pub fn diag(d: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_column_slice(d))
}
