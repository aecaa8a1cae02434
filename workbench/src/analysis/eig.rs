//! Eigenvalues, the modes they belong to, and the controllability rank.

use nalgebra::{Complex, DMatrix};

use super::error::AnalysisError;

/// The eigenvalues of a square matrix (real Schur form), sorted by real part then imaginary.
pub fn eigenvalues(
    a: &DMatrix<f64>,
    name: &'static str,
) -> Result<Vec<Complex<f64>>, AnalysisError> {
    let schur = a
        .clone()
        .try_schur(f64::EPSILON, 10_000)
        .ok_or(AnalysisError::Eigen(name))?;
    let mut v: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(v)
}

/// One eigenvalue with what it means.
#[derive(Debug, Clone)]
pub struct Mode {
    pub eigenvalue: Complex<f64>,
    /// The states its eigenvector lives in, most first (each with ≥ 5 % participation).
    pub states: Vec<String>,
    /// A reading of it: "integrator", "pole, τ = … s", "oscillation, ωn … ζ …".
    pub meaning: String,
}

/// The squared magnitudes, per state, of the null space of `m` (right singular vectors
/// whose singular value is below 1e-7 of the largest, or at least the smallest one).
fn null_weights(m: DMatrix<Complex<f64>>) -> Vec<f64> {
    let n = m.ncols();
    let svd = m.svd(false, true);
    let (Some(vt), sv) = (svd.v_t, svd.singular_values) else {
        return vec![0.0; n];
    };
    let tol = 1e-7 * sv.max().max(1.0);
    let imin = sv.imin();
    let mut w = vec![0.0; n];
    for (k, &s) in sv.iter().enumerate() {
        if s <= tol || k == imin {
            for (j, wj) in w.iter_mut().enumerate() {
                *wj += vt[(k, j)].norm_sqr();
            }
        }
    }
    w
}

/// Each state's participation in the mode at λ: |right eigenvector|·|left eigenvector| per
/// state (Pérez-Arriaga's participation factors), normalized; the right eigenvector alone
/// where the two are orthogonal (a Jordan block).
fn participation(a: &DMatrix<f64>, lam: Complex<f64>) -> Vec<f64> {
    let n = a.nrows();
    let shifted = |t: bool| {
        DMatrix::<Complex<f64>>::from_fn(n, n, |r, c| {
            let v = if t { a[(c, r)] } else { a[(r, c)] };
            let d = if r == c { lam } else { Complex::new(0.0, 0.0) };
            Complex::new(v, 0.0) - d
        })
    };
    let right = null_weights(shifted(false));
    let left = null_weights(shifted(true));
    let mut w: Vec<f64> = right
        .iter()
        .zip(&left)
        .map(|(r, l)| (r * l).sqrt())
        .collect();
    if w.iter().sum::<f64>() < 1e-6 {
        w = right;
    }
    let total: f64 = w.iter().sum();
    w.iter().map(|x| x / total.max(f64::MIN_POSITIVE)).collect()
}

/// The kind of state a name is.
fn group(name: &str) -> &'static str {
    if name.starts_with("omega_") {
        "motor"
    } else if name.starts_with('p') && name.ends_with("_m") {
        "position"
    } else if name.starts_with('v') {
        "velocity"
    } else if name.starts_with("dtheta") {
        "attitude"
    } else {
        "body rate"
    }
}

/// What a mode is, from its eigenvalue and the kinds of state that take part in it.
fn reading(lam: Complex<f64>, states: &[String], snap: f64) -> String {
    let mut groups: Vec<&str> = Vec::new();
    for s in states {
        let g = group(s);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let what = groups.join("/");
    if lam.norm() < snap {
        return format!("{what} integrator (no restoring force)");
    }
    let unstable = if lam.re > 0.0 { ", unstable" } else { "" };
    if lam.im.abs() < snap {
        let tag = match groups.first().copied() {
            Some("velocity") => "drag pole",
            Some("body rate") => "damping pole",
            Some("motor") => "lag pole",
            _ => "pole",
        };
        return format!(
            "{what} {tag}, time constant {:.4} s{unstable}",
            1.0 / lam.re.abs()
        );
    }
    let wn = lam.norm();
    format!(
        "{what} oscillation, ωn {:.4} rad/s, ζ {:.4}{unstable}",
        wn,
        -lam.re / wn
    )
}

/// Each eigenvalue of `a` with the states that take part in it (from `names`, each with at
/// least 5 % participation, most first) and a reading.
pub fn modes(a: &DMatrix<f64>, names: &[String]) -> Result<Vec<Mode>, AnalysisError> {
    let snap = f64::EPSILON.sqrt() * a.amax().max(1.0);
    let mut out = Vec::new();
    for lam in eigenvalues(a, "A")? {
        let lam = Complex::new(
            if lam.re.abs() < snap { 0.0 } else { lam.re },
            if lam.im.abs() < snap { 0.0 } else { lam.im },
        );
        let w = participation(a, lam);
        let mut idx: Vec<usize> = (0..w.len()).filter(|&i| w[i] >= 0.05).collect();
        idx.sort_by(|&i, &j| w[j].total_cmp(&w[i]));
        let states: Vec<String> = idx.iter().map(|&i| names[i].clone()).collect();
        let meaning = reading(lam, &states, snap);
        out.push(Mode {
            eigenvalue: lam,
            states,
            meaning,
        });
    }
    Ok(out)
}

/// The rank of [B, AB, …, Aⁿ⁻¹B], each block scaled to unit norm (the powers of A grow or
/// shrink by orders of magnitude), with singular values above 1e-9 of the largest counted.
pub fn controllability_rank(a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
    let n = a.nrows();
    let m = b.ncols();
    let mut c = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for k in 0..n {
        let norm = blk.norm();
        if norm > 0.0 {
            blk /= norm;
        }
        c.columns_mut(k * m, m).copy_from(&blk);
        blk = a * &blk;
    }
    let sv = c.singular_values();
    let tol = 1e-9 * sv.max();
    sv.iter().filter(|&&s| s > tol).count()
}
