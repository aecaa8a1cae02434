//! Integrators: fixed-step RK4 for the simulation, adaptive Dormand–Prince 5(4) for
//! validation runs. Both are generic over the derivative function and allocate nothing.

use super::state::State;

/// One classical RK4 step over `dt` (inputs held constant across the step). `f(x, out)`
/// writes the derivative at `x` into `out`, so no state is returned by value on the hot path.
#[inline]
pub fn rk4_step(f: &impl Fn(&State, &mut State), x: &State, dt: f64) -> State {
    let mut k = State::zero();
    let mut stage = State::zero();
    let mut out = *x;
    f(x, &mut k);
    out.add_scaled(dt / 6.0, &k);
    stage.set_axpy(x, 0.5 * dt, &k);
    f(&stage, &mut k);
    out.add_scaled(dt / 3.0, &k);
    stage.set_axpy(x, 0.5 * dt, &k);
    f(&stage, &mut k);
    out.add_scaled(dt / 3.0, &k);
    stage.set_axpy(x, dt, &k);
    f(&stage, &mut k);
    out.add_scaled(dt / 6.0, &k);
    out
}

/// Tolerances and limits of the adaptive integrator.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    pub rel: f64,
    pub abs: f64,
    pub max_step_s: f64,
}

/// What an adaptive run did.
#[derive(Debug, Clone, Copy, Default)]
pub struct AdaptiveStats {
    pub accepted: usize,
    pub rejected: usize,
}

// Dormand & Prince (1980) RK5(4)7M coefficients.
// The plant is autonomous (inputs are held over a step), so the nodes c_i are not needed.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights: fifth-order minus embedded fourth-order solution.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Integrate `f` from `x0` over `duration_s` with Dormand–Prince 5(4), step size adapted to
/// keep the local error below `abs + rel·|x|` in every component. The quaternion is
/// renormalized after each accepted step, as in the fixed-step simulation.
pub fn dopri45(
    derivative: &impl Fn(&State, &mut State),
    x0: &State,
    duration_s: f64,
    tol: Tolerance,
) -> (State, AdaptiveStats) {
    let f = |x: &State| {
        let mut d = State::zero();
        derivative(x, &mut d);
        d
    };
    let mut stats = AdaptiveStats::default();
    let mut x = *x0;
    let mut t = 0.0;
    let mut h = (duration_s * 1e-3).min(tol.max_step_s).max(1e-9);
    let mut k1 = f(&x);
    while t < duration_s {
        h = h.min(duration_s - t);
        let k2 = f(&x.axpy(h * A21, &k1));
        let k3 = f(&x.axpy(h * A31, &k1).axpy(h * A32, &k2));
        let k4 = f(&x.axpy(h * A41, &k1).axpy(h * A42, &k2).axpy(h * A43, &k3));
        let k5 = f(&x
            .axpy(h * A51, &k1)
            .axpy(h * A52, &k2)
            .axpy(h * A53, &k3)
            .axpy(h * A54, &k4));
        let k6 = f(&x
            .axpy(h * A61, &k1)
            .axpy(h * A62, &k2)
            .axpy(h * A63, &k3)
            .axpy(h * A64, &k4)
            .axpy(h * A65, &k5));
        let x5 = x
            .axpy(h * B1, &k1)
            .axpy(h * B3, &k3)
            .axpy(h * B4, &k4)
            .axpy(h * B5, &k5)
            .axpy(h * B6, &k6);
        let k7 = f(&x5);
        let err = State::zero()
            .axpy(h * E1, &k1)
            .axpy(h * E3, &k3)
            .axpy(h * E4, &k4)
            .axpy(h * E5, &k5)
            .axpy(h * E6, &k6)
            .axpy(h * E7, &k7);
        let (xa, xb, e) = (x.components(), x5.components(), err.components());
        let mut ratio: f64 = 0.0;
        for i in 0..e.len() {
            let scale = tol.abs + tol.rel * xa[i].abs().max(xb[i].abs());
            ratio = ratio.max(e[i].abs() / scale);
        }
        if ratio <= 1.0 {
            t += h;
            x = x5;
            x.renormalize();
            // First-same-as-last; re-evaluate after the renormalization moved the state.
            k1 = f(&x);
            stats.accepted += 1;
        } else {
            stats.rejected += 1;
        }
        let grow = if ratio == 0.0 {
            5.0
        } else {
            (0.9 * ratio.powf(-0.2)).clamp(0.2, 5.0)
        };
        h = (h * grow).min(tol.max_step_s);
    }
    (x, stats)
}
