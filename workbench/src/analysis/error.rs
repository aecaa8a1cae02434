//! What can go wrong in an analysis, each as one line naming the thing and the reason (the
//! CLI prints it and exits 2).

/// A refusal or failure of the analysis library.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A matrix with a NaN or an infinity in it.
    #[error("{name} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which matrix (A, B, Q, R).
        name: &'static str,
        /// Row of the first bad entry.
        row: usize,
        /// Column of the first bad entry.
        col: usize,
    },
    /// Matrices whose sizes do not fit together.
    #[error("{name} is {rows}×{cols}, expected {expected}")]
    Shape {
        /// Which matrix.
        name: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// What it should have been.
        expected: String,
    },
    /// Q is not symmetric positive semidefinite.
    #[error("Q is not positive semidefinite: {0}")]
    QNotPsd(String),
    /// R is not symmetric positive definite.
    #[error("R is not positive definite: {0}")]
    RNotPd(String),
    /// A mode that is unstable (or on the stability boundary) and that no input reaches.
    #[error(
        "(A, B) is not stabilizable: the mode at λ = {eigenvalue} is not reachable from the inputs"
    )]
    NotStabilizable {
        /// The eigenvalue, printed as `re±imi`.
        eigenvalue: String,
    },
    /// The Riccati solver did not reach its residual.
    #[error(
        "the {equation} did not converge: relative residual {residual:.3e} (needs < {limit:.0e})"
    )]
    RiccatiResidual {
        /// "continuous algebraic Riccati equation" or the discrete one.
        equation: &'static str,
        /// The relative residual reached.
        residual: f64,
        /// The residual required.
        limit: f64,
    },
    /// A linear solve met a singular matrix.
    #[error("{0}: the matrix is singular")]
    Singular(&'static str),
    /// Trim found no equilibrium.
    #[error("no trim at velocity N,E,D = {} m/s: {why}", triple(.velocity_ned_mps))]
    NoTrim {
        /// The velocity asked for.
        velocity_ned_mps: [f64; 3],
        /// Why not.
        why: String,
    },
    /// A weight list of the wrong length or with a bad value.
    #[error("{name}: {why}")]
    BadWeights {
        /// `--q` or `--r`.
        name: &'static str,
        /// What is wrong.
        why: String,
    },
    /// A sample rate that is not a finite positive number.
    #[error("the sample rate {0} Hz is not a finite number above 0")]
    BadRate(f64),
    /// Controller gains a loop cannot be built from.
    #[error("{0}")]
    BadGains(String),
    /// An eigenvalue computation that did not converge.
    #[error("the eigenvalues of {0} did not converge")]
    Eigen(&'static str),
}

/// `n,e,d` as the command line writes a velocity.
fn triple(v: &[f64; 3]) -> String {
    format!("{},{},{}", v[0], v[1], v[2])
}
