//! The error-state covariance: its layout, the sparse prediction and the sequential scalar
//! update every measurement goes through.
//!
//! Error state (18): δθ (3, attitude error as a rotation vector in NED: R = (I + [δθ]×)·R̂,
//! so a heading error is exactly δθ_z), δv (3, NED), δp (3, NED), δb_g (3, body), δb_a (3,
//! body), δb_baro (1), δw (2, the horizontal wind, NED). The NED-frame attitude error makes
//! the attitude block of F the identity and turns isotropic gyro noise into isotropic NED
//! noise, both of which the sparse prediction below relies on.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Number of error states.
pub const N: usize = 18;
/// Index of δθ (attitude, NED rotation vector), rad.
pub const TH: usize = 0;
/// Index of δv (NED velocity), m/s.
pub const VEL: usize = 3;
/// Index of δp (NED position), m.
pub const POS: usize = 6;
/// Index of δb_g (gyro bias, body), rad/s.
pub const BG: usize = 9;
/// Index of δb_a (accelerometer bias, body), m/s².
pub const BA: usize = 12;
/// Index of δb_baro (baro offset), m.
pub const BB: usize = 15;
/// Index of δw (horizontal wind, north and east), m/s.
pub const WIND: usize = 16;

/// The covariance matrix.
pub type Cov = SMatrix<f64, N, N>;
/// An error-state vector.
pub type ErrState = SVector<f64, N>;

/// Variances are kept in [MIN, MAX] per state group (attitude, velocity, position, gyro
/// bias, accelerometer bias, baro offset, wind): the floor keeps P positive definite after
/// many confident updates, the ceiling keeps dead reckoning's growth finite in f64.
const VAR_MIN: [f64; 7] = [1e-12, 1e-10, 1e-10, 1e-16, 1e-14, 1e-8, 1e-6];
const VAR_MAX: [f64; 7] = [4.0, 1e6, 1e10, 0.25, 25.0, 1e6, 1e4];

/// The bounds group of state `i`.
fn group(i: usize) -> usize {
    match i {
        WIND.. => 6,
        BB => 5,
        _ => i / 3,
    }
}

/// One prediction step's inputs, accumulated over the IMU samples since the last one.
#[derive(Debug, Clone, Copy)]
pub struct PredictStep {
    /// Length of the step, s.
    pub dt: f64,
    /// Body → NED rotation at the end of the step.
    pub rot: Matrix3<f64>,
    /// Bias-corrected specific-force velocity increment, NED, m/s (gravity excluded).
    pub dv_ned: Vector3<f64>,
}

/// Process-noise variance rates (per second) for each state group.
#[derive(Debug, Clone, Copy)]
pub struct ProcessNoise {
    /// Attitude, rad²/s.
    pub angle: f64,
    /// Velocity, (m/s)²/s.
    pub vel: f64,
    /// Gyro bias, (rad/s)²/s.
    pub gyro_bias: f64,
    /// Accelerometer bias, (m/s²)²/s.
    pub accel_bias: f64,
    /// Baro offset, m²/s.
    pub baro_bias: f64,
    /// Horizontal wind, (m/s)²/s per axis.
    pub wind: f64,
}

/// P ← F·P·Fᵀ + Q with F = I + F′ and F′ nonzero only in four 3×3 blocks (first order in
/// dt, as PX4's EKF2): δθ̇ = −R̂·δb_g, δv̇ = −[R̂f]×·δθ − R̂·δb_a, δṗ = δv. Applying F′ as
/// block row then block column operations costs about a sixth of the dense product.
///
/// Only the attitude, velocity and position rows and columns change, and P is exactly
/// symmetric on entry (every update keeps it so). F·P's rows are therefore computed as the
/// columns of P·Fᵀ = (F·P)ᵀ, the same products in the same order along P's contiguous
/// columns, and F then acts on those changed columns only. The changed rows' entries outside
/// the changed block are their mirror; inside it, where the two sides of F·P·Fᵀ round
/// differently, each pair is averaged.
pub fn predict(p: &mut Cov, step: &PredictStep, q: &ProcessNoise) {
    let dt = step.dt;
    let a1 = -step.rot * dt;
    let dv = step.dv_ned;
    // P·Fᵀ, whole columns at a time. Position reads the old velocity and velocity the old
    // attitude, so they go in that order.
    let bias = |p: &Cov, first: usize, r: usize, j: usize| {
        a1[(r, 0)] * p[(j, first)] + a1[(r, 1)] * p[(j, first + 1)] + a1[(r, 2)] * p[(j, first + 2)]
    };
    for r in 0..3 {
        for j in 0..N {
            p[(j, POS + r)] += p[(j, VEL + r)] * dt;
        }
    }
    for r in 0..3 {
        // Row r of [Δv]×: Δv[r+1]·x[r+2] − Δv[r+2]·x[r+1].
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        for j in 0..N {
            let cross = dv[r1] * p[(j, TH + r2)] - dv[r2] * p[(j, TH + r1)];
            p[(j, VEL + r)] = p[(j, VEL + r)] - cross + bias(p, BA, r, j);
        }
    }
    for r in 0..3 {
        for j in 0..N {
            p[(j, TH + r)] += bias(p, BG, r, j);
        }
    }
    // F·(P·Fᵀ) on the changed columns, a column at a time.
    for j in TH..BG {
        let old = |k: usize| Vector3::new(p[(k, j)], p[(k + 1, j)], p[(k + 2, j)]);
        let (th, vel) = (old(TH), old(VEL));
        let new_pos = old(POS) + vel * dt;
        let new_vel = vel - dv.cross(&th) + a1 * old(BA);
        let new_th = th + a1 * old(BG);
        for r in 0..3 {
            p[(POS + r, j)] = new_pos[r];
            p[(VEL + r, j)] = new_vel[r];
            p[(TH + r, j)] = new_th[r];
        }
    }
    for i in TH..BG {
        for j in BG..N {
            p[(i, j)] = p[(j, i)];
        }
    }
    symmetrize(p, BG);
    for (first, var) in [
        (TH, q.angle * dt),
        (VEL, q.vel * dt),
        (BG, q.gyro_bias * dt),
        (BA, q.accel_bias * dt),
    ] {
        for i in first..first + 3 {
            p[(i, i)] += var;
        }
    }
    p[(BB, BB)] += q.baro_bias * dt;
    p[(WIND, WIND)] += q.wind * dt;
    p[(WIND + 1, WIND + 1)] += q.wind * dt;
    bound_variances(p);
}

/// Make the leading `n` × `n` block of P symmetric, each pair its mean.
fn symmetrize(p: &mut Cov, n: usize) {
    for i in 0..n {
        for j in i + 1..n {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

/// Keep each variance in its group's bounds. A variance above its ceiling is brought down
/// by scaling its row and column (a congruence D·P·D with D diagonal and positive), which
/// keeps P positive definite where clipping the diagonal alone would not.
fn bound_variances(p: &mut Cov) {
    for i in 0..N {
        let group = group(i);
        let v = p[(i, i)];
        if v > VAR_MAX[group] {
            let s = (VAR_MAX[group] / v).sqrt();
            for j in 0..N {
                p[(i, j)] *= s;
                p[(j, i)] *= s;
            }
        } else if v.is_nan() || v < VAR_MIN[group] {
            p[(i, i)] = VAR_MIN[group];
        }
    }
}

/// Most nonzero entries a row of H has (drag: velocity, wind, attitude, one bias).
const ROW_MAX: usize = 9;

/// A scalar measurement's sparse row of H: up to [`ROW_MAX`] (index, coefficient) pairs.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    idx: [usize; ROW_MAX],
    coef: [f64; ROW_MAX],
    len: usize,
}

impl Row {
    /// A row with the given nonzero entries (at most [`ROW_MAX`]).
    pub fn new(entries: &[(usize, f64)]) -> Self {
        let mut row = Row {
            idx: [0; ROW_MAX],
            coef: [0.0; ROW_MAX],
            len: entries.len().min(ROW_MAX),
        };
        for (k, &(i, c)) in entries.iter().take(ROW_MAX).enumerate() {
            row.idx[k] = i;
            row.coef[k] = c;
        }
        row
    }

    /// A row picking out one state.
    pub fn unit(i: usize) -> Self {
        Self::new(&[(i, 1.0)])
    }

    /// H·x.
    pub fn dot(&self, x: &ErrState) -> f64 {
        (0..self.len).map(|k| self.coef[k] * x[self.idx[k]]).sum()
    }

    /// P·Hᵀ, a column of P at a time (as `axpy` would, without its general strides).
    fn p_ht(&self, p: &Cov) -> ErrState {
        let mut out = ErrState::zeros();
        for k in 0..self.len {
            let (c, col) = (self.coef[k], p.column(self.idx[k]));
            for i in 0..N {
                out[i] += c * col[i];
            }
        }
        out
    }

    /// The measurement seen through `p`, with noise variance `r`.
    pub fn project(&self, p: &Cov, r: f64) -> Projection {
        let pht = self.p_ht(p);
        Projection {
            var: self.dot(&pht) + r,
            pht,
        }
    }
}

/// A scalar measurement seen through P: what gating and fusing it both need.
#[derive(Debug, Clone, Copy)]
pub struct Projection {
    /// P·Hᵀ.
    pht: ErrState,
    /// The innovation variance H·P·Hᵀ + R.
    pub var: f64,
}

/// Fuse one scalar measurement whose innovation against the nominal state is `innov`,
/// into the accumulated correction `dx` (the innovation is taken net of `dx`, so several
/// scalars fuse in sequence before one injection). `proj` is its projection through this
/// same `p`. Returns false, leaving P and dx as they were, when the update would make a
/// variance negative (a sign of a broken P, as PX4 checks).
pub fn fuse_scalar(
    p: &mut Cov,
    dx: &mut ErrState,
    row: &Row,
    proj: &Projection,
    innov: f64,
) -> bool {
    let (pht, s) = (&proj.pht, proj.var);
    if !s.is_finite() || s <= 0.0 {
        return false;
    }
    let k = ErrState::from_fn(|i, _| pht[i] / s);
    if (0..N).any(|i| k[i] * pht[i] > p[(i, i)]) {
        return false;
    }
    let y = innov - row.dot(dx);
    for i in 0..N {
        dx[i] += y * k[i];
    }
    // P ← P − (P·Hᵀ)(P·Hᵀ)ᵀ/s written as u·uᵀ with u = P·Hᵀ/√s: IEEE products commute
    // exactly, so P stays exactly symmetric between predictions. Plain loops: nalgebra's
    // `ger` and `axpy` copy and scale by their unit coefficients for the same result.
    let sqrt_s = s.sqrt();
    let u = ErrState::from_fn(|i, _| pht[i] / sqrt_s);
    for j in 0..N {
        let uj = u[j];
        for i in 0..N {
            p[(i, j)] -= u[i] * uj;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    /// A full, well-conditioned P within every group's bounds.
    fn dense_p() -> Cov {
        let a = Cov::from_fn(|i, j| 0.1 * ((3 * i + 7 * j) as f64).sin());
        a * a.transpose() + Cov::identity() * 0.01
    }

    #[test]
    fn predict_is_the_dense_product_and_exactly_symmetric() {
        let mut p = dense_p();
        let step = PredictStep {
            dt: 0.008,
            rot: *Rotation3::from_euler_angles(0.2, -0.1, 1.3).matrix(),
            dv_ned: Vector3::new(0.03, -0.02, -0.078),
        };
        let q = ProcessNoise {
            angle: 1e-4,
            vel: 1e-2,
            gyro_bias: 1e-8,
            accel_bias: 1e-6,
            baro_bias: 1e-3,
            wind: 1e-2,
        };
        let mut f = Cov::identity();
        let a1 = -step.rot * step.dt;
        f.fixed_view_mut::<3, 3>(TH, BG).copy_from(&a1);
        f.fixed_view_mut::<3, 3>(VEL, TH)
            .copy_from(&-step.dv_ned.cross_matrix());
        f.fixed_view_mut::<3, 3>(VEL, BA).copy_from(&a1);
        f.fixed_view_mut::<3, 3>(POS, VEL)
            .copy_from(&(Matrix3::identity() * step.dt));
        let mut expected = f * p * f.transpose();
        let rates = [q.angle, q.vel, 0.0, q.gyro_bias, q.accel_bias];
        for i in 0..BB {
            expected[(i, i)] += rates[i / 3] * step.dt;
        }
        expected[(BB, BB)] += q.baro_bias * step.dt;
        for i in WIND..N {
            expected[(i, i)] += q.wind * step.dt;
        }
        predict(&mut p, &step, &q);
        assert!((p - expected).amax() < 1e-15, "{}", (p - expected).amax());
        assert_eq!(p, p.transpose());
    }
}
