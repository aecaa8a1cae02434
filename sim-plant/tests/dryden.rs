//! Dryden turbulence against MIL-F-8785C, from the outside: every expectation here is worked
//! from the standard's low-altitude formulas (in feet, as it writes them) and its analytic
//! spectra and autocorrelations, never from the model's own scales or filter coefficients.
//!
//! Conventions. Spectra are one-sided over ω in rad/s: Φ(ω) for ω ≥ 0 with ∫₀^∞ Φ dω = σ²
//! (MIL-F-8785C's Φ(Ω) over spatial frequency Ω in rad/ft, with ω = ΩV and Φ(ω) = Φ(Ω)/V).
//! The model's turbulence axes are u along the horizontal mean wind, v 90° to its right and
//! w down. Its discretization is exact, so a sequence sampled every dt is the continuous
//! process's samples, whose spectrum is the continuous one folded about ω_s = 2π/dt.
//! Statistical tolerances are four standard errors, each derived below from the analytic
//! autocorrelation and the run length: a pass is not the seed's luck, and the tests say
//! what they can resolve.

use std::f64::consts::PI;

use nalgebra::{Complex, Vector3};
use sim_plant::environment::{Gusts, Wind, WindConfig};

const M_PER_FT: f64 = 0.3048;
const MPS_PER_KT: f64 = 1852.0 / 3600.0;
/// MIL-F-8785C's wind speed at 20 ft for moderate turbulence, kt.
const MODERATE_W20_KT: f64 = 30.0;
/// Standard errors allowed on each statistical comparison.
const SE_ALLOWED: f64 = 4.0;

const MEAN_NED_MPS: Vector3<f64> = Vector3::new(3.0, 4.0, 0.5);
/// u, v, w for that mean wind: its horizontal direction, 90° to the right of it, down.
const AXES: [Vector3<f64>; 3] = [
    Vector3::new(0.6, 0.8, 0.0),
    Vector3::new(-0.8, 0.6, 0.0),
    Vector3::new(0.0, 0.0, 1.0),
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Order {
    /// Φ_u's form: σ²·(2τ/π) / (1 + (τω)²), autocorrelation e^{−t/τ}.
    First,
    /// Φ_v's and Φ_w's: σ²·(τ/π)·(1 + 3(τω)²) / (1 + (τω)²)², autocorrelation
    /// (1 − t/2τ)·e^{−t/τ}.
    Second,
}

/// One turbulence axis as MIL-F-8785C sets it, at one altitude and airspeed.
#[derive(Debug, Clone, Copy)]
struct Axis {
    name: &'static str,
    sigma_mps: f64,
    length_m: f64,
    /// L/V, s.
    tau_s: f64,
    order: Order,
}

/// The u, v, w axes at `alt_m` AGL and `airspeed_mps` for a wind speed at 20 ft of `w20_kt`:
/// h in feet floored at 10 ft (as PX4's and MATLAB's Dryden models clamp it), L_w = h,
/// L_u = L_v = h / (0.177 + 0.000823 h)^1.2, σ_w = 0.1·W20,
/// σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4.
fn mil_f_8785c(alt_m: f64, w20_kt: f64, airspeed_mps: f64) -> [Axis; 3] {
    let h_ft = (alt_m / M_PER_FT).max(10.0);
    assert!(h_ft < 1000.0, "the low-altitude model ends at 1000 ft");
    let sigma_w_mps = 0.1 * w20_kt * MPS_PER_KT;
    let sigma_uv_mps = sigma_w_mps / (0.177 + 0.000_823 * h_ft).powf(0.4);
    let l_uv_m = h_ft / (0.177 + 0.000_823 * h_ft).powf(1.2) * M_PER_FT;
    let l_w_m = h_ft * M_PER_FT;
    let axis = |name, sigma_mps, length_m, order| Axis {
        name,
        sigma_mps,
        length_m,
        tau_s: length_m / airspeed_mps,
        order,
    };
    [
        axis("u", sigma_uv_mps, l_uv_m, Order::First),
        axis("v", sigma_uv_mps, l_uv_m, Order::Second),
        axis("w", sigma_w_mps, l_w_m, Order::Second),
    ]
}

impl Axis {
    /// The autocorrelation at lag `t_s` (either sign).
    fn rho(&self, t_s: f64) -> f64 {
        let t = t_s.abs() / self.tau_s;
        match self.order {
            Order::First => (-t).exp(),
            Order::Second => (1.0 - 0.5 * t) * (-t).exp(),
        }
    }

    /// The one-sided spectrum at `omega` rad/s, (m/s)²/(rad/s), of this axis or of one of
    /// the same σ and L but the other order.
    fn psd(&self, order: Order, omega: f64) -> f64 {
        let x2 = (self.tau_s * omega).powi(2);
        let scale = self.sigma_mps.powi(2) * self.tau_s / PI;
        match order {
            Order::First => scale * 2.0 / (1.0 + x2),
            Order::Second => scale * (1.0 + 3.0 * x2) / (1.0 + x2).powi(2),
        }
    }

    /// The one-sided spectrum of the sequence sampled every `dt_s`: Φ folded about 2π/dt
    /// (400 images; the rest add under 2e-4 of the value at the bands tested).
    fn sampled_psd(&self, order: Order, omega: f64, dt_s: f64) -> f64 {
        let omega_s = 2.0 * PI / dt_s;
        (-200..=200)
            .map(|k| self.psd(order, (omega + f64::from(k) * omega_s).abs()))
            .sum()
    }

    /// Σ over every integer m of f(m·dt) for lags out to 40 τ, where ρ has died out.
    fn lag_sum(&self, dt_s: f64, f: impl Fn(f64) -> f64) -> f64 {
        let m_max = (40.0 * self.tau_s / dt_s).ceil() as i64;
        (-m_max..=m_max).map(|m| f(m as f64 * dt_s)).sum()
    }

    /// Relative standard error of the standard deviation of `n` samples `dt_s` apart, known
    /// zero mean: Var(s²)/σ⁴ = (2/n)·Σ_m ρ(m·dt)², and s errs by half of s² relatively. The
    /// effective number of independent samples is n / Σ_m ρ(m·dt)², about T/τ for u.
    fn sigma_rel_se(&self, dt_s: f64, n: usize) -> f64 {
        0.5 * (2.0 / n as f64 * self.lag_sum(dt_s, |t| self.rho(t).powi(2))).sqrt()
    }
}

/// Moderate gusts sampled every `dt_s` at one altitude and airspeed.
struct Sampler {
    wind: Wind,
    dt_s: f64,
    alt_m: f64,
    airspeed_mps: f64,
}

impl Sampler {
    fn new(seed: u64, dt_s: f64, alt_m: f64, airspeed_mps: f64) -> Self {
        let config = WindConfig {
            mean_ned_mps: MEAN_NED_MPS,
            gusts: Gusts::Moderate,
        };
        Sampler {
            wind: Wind::new(config, seed),
            dt_s,
            alt_m,
            airspeed_mps,
        }
    }

    /// The next gust along u, v, w, m/s.
    fn next(&mut self) -> [f64; 3] {
        let gust = self.wind.step(self.dt_s, self.alt_m, self.airspeed_mps) - MEAN_NED_MPS;
        AXES.map(|a| a.dot(&gust))
    }
}

/// Prints and asserts a measured standard deviation against the axis's σ.
fn assert_sigma(label: &str, axis: &Axis, mean_square: f64, dt_s: f64, n: usize) {
    let err = mean_square.sqrt() / axis.sigma_mps - 1.0;
    let tol = SE_ALLOWED * axis.sigma_rel_se(dt_s, n);
    println!(
        "{label} σ_{}: {:.4} m/s against {:.4} ({:+.2} %, allowed ±{:.2} %)",
        axis.name,
        mean_square.sqrt(),
        axis.sigma_mps,
        100.0 * err,
        100.0 * tol
    );
    assert!(err.abs() < tol, "{label} σ_{} off by {err:+.4}", axis.name);
}

#[test]
fn gust_intensities_match_mil_f_8785c_at_four_altitudes() {
    // 20 m/s of airspeed; samples a quarter of τ_w apart (the model steps exactly at any dt)
    // over 10⁴ τ_u, about 10⁴ independent samples on u, so σ_u's allowance is near 2.8 %.
    // 2 m is under the 10 ft floor, so it also checks the floor.
    const AIRSPEED_MPS: f64 = 20.0;
    for alt_m in [2.0, 10.0, 50.0, 200.0] {
        let axes = mil_f_8785c(alt_m, MODERATE_W20_KT, AIRSPEED_MPS);
        let dt_s = axes[2].tau_s / 4.0;
        let n = (1e4 * axes[0].tau_s / dt_s) as usize;
        let mut sampler = Sampler::new(7, dt_s, alt_m, AIRSPEED_MPS);
        let mut sum_sq = [0.0; 3];
        for _ in 0..n {
            for (s, g) in sum_sq.iter_mut().zip(sampler.next()) {
                *s += g * g;
            }
        }
        println!(
            "{alt_m} m: L_u = L_v = {:.1} m, L_w = {:.1} m, {n} samples {dt_s:.3} s apart",
            axes[0].length_m, axes[2].length_m
        );
        for (axis, s) in axes.iter().zip(sum_sq) {
            assert_sigma(&format!("{alt_m} m"), axis, s / n as f64, dt_s, n);
        }
    }
}

/// Running Σ x_t² and Σ x_t·x_{t−k} of one series.
struct Lagged {
    past: Vec<f64>,
    next: usize,
    n: usize,
    sum_sq: f64,
    sum_lag: f64,
}

impl Lagged {
    fn new(k: usize) -> Self {
        Lagged {
            past: vec![0.0; k],
            next: 0,
            n: 0,
            sum_sq: 0.0,
            sum_lag: 0.0,
        }
    }

    fn push(&mut self, x: f64) {
        if self.n >= self.past.len() {
            self.sum_lag += x * self.past[self.next];
        }
        self.past[self.next] = x;
        self.next = (self.next + 1) % self.past.len();
        self.n += 1;
        self.sum_sq += x * x;
    }

    fn mean_square(&self) -> f64 {
        self.sum_sq / self.n as f64
    }

    /// The sample autocorrelation at lag k.
    fn rho(&self) -> f64 {
        self.sum_lag / (self.n - self.past.len()) as f64 / self.mean_square()
    }
}

#[test]
fn gust_autocorrelations_match_the_standard_at_any_dt() {
    // 50 m AGL, 50 m/s: τ_u = τ_v = 4.05 s, τ_w = 1.00 s; 16000 s of gusts sampled every
    // 4 ms (under the model's 10 ms update period, so it holds the gust between updates)
    // and every 100 ms (one exact step a sample). At a lag of one τ the standard's
    // autocorrelation is e^{−1} = 0.368 for u and ½e^{−1} = 0.184 for v and w; the tolerance
    // is four of Bartlett's standard errors (about 0.05 on u) and must stay under the
    // 0.184 between the two orders, or the test could not tell v or w from first order.
    const ALT_M: f64 = 50.0;
    const AIRSPEED_MPS: f64 = 50.0;
    const DURATION_S: f64 = 16_000.0;
    let axes = mil_f_8785c(ALT_M, MODERATE_W20_KT, AIRSPEED_MPS);
    for dt_s in [0.004, 0.1] {
        let n = (DURATION_S / dt_s) as usize;
        let lags = axes.map(|a| (a.tau_s / dt_s).round() as usize);
        let mut series = lags.map(Lagged::new);
        let mut sampler = Sampler::new(99, dt_s, ALT_M, AIRSPEED_MPS);
        for _ in 0..n {
            for (s, g) in series.iter_mut().zip(sampler.next()) {
                s.push(g);
            }
        }
        for ((axis, s), k) in axes.iter().zip(&series).zip(lags) {
            let label = format!("dt {dt_s} s");
            assert_sigma(&label, axis, s.mean_square(), dt_s, n);
            let lag_s = k as f64 * dt_s;
            let expect = axis.rho(lag_s);
            // Bartlett (1946): n·Var ρ̂(k) = Σ_m ρ_m² + ρ_{m+k}ρ_{m−k} − 4ρ_kρ_mρ_{m−k} + 2ρ_m²ρ_k².
            let r = |t| axis.rho(t);
            let bartlett = axis.lag_sum(dt_s, |t| {
                r(t).powi(2) + r(t + lag_s) * r(t - lag_s) - 4.0 * expect * r(t) * r(t - lag_s)
                    + 2.0 * (r(t) * expect).powi(2)
            });
            let tol = SE_ALLOWED * (bartlett / n as f64).sqrt();
            let first_order = (-lag_s / axis.tau_s).exp();
            println!(
                "{label} ρ_{}({lag_s:.2} s) = {:.4} against {expect:.4} (±{tol:.4}; first order {first_order:.4})",
                axis.name,
                s.rho()
            );
            assert!(
                (s.rho() - expect).abs() < tol,
                "{label} ρ_{} = {} against {expect}",
                axis.name,
                s.rho()
            );
            if axis.order == Order::Second {
                assert!(
                    tol < first_order - expect,
                    "{label}: too short to tell the orders"
                );
            }
        }
    }
}

/// In-place radix-2 FFT, X_k = Σ_n x_n·e^{−2πikn/N}; `twiddles[j]` = e^{−2πij/N}, j < N/2.
fn fft(x: &mut [Complex<f64>], twiddles: &[Complex<f64>]) {
    let n = x.len();
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            x.swap(i, j);
        }
    }
    let mut half = 1;
    while half < n {
        let stride = n / (2 * half);
        for block in x.chunks_exact_mut(2 * half) {
            let (lo, hi) = block.split_at_mut(half);
            for (j, (a, b)) in lo.iter_mut().zip(hi.iter_mut()).enumerate() {
                let t = *b * twiddles[j * stride];
                *b = *a - t;
                *a += t;
            }
        }
        half *= 2;
    }
}

/// Welch's estimate: the one-sided spectra of u, v, w in (m/s)²/(rad/s) at bins k·Δω,
/// k = 0..=N/2, Δω = 2π/(N·dt), averaged over `segments` non-overlapping Hann windows of
/// `n` samples; and N·Σw⁴/(Σw²)², the factor by which the window inflates the variance of
/// a mean square (35/18 for Hann).
fn welch(sampler: &mut Sampler, n: usize, segments: usize) -> ([Vec<f64>; 3], f64) {
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos())
        .collect();
    let sum_w2: f64 = window.iter().map(|w| w * w).sum();
    let sum_w4: f64 = window.iter().map(|w| w.powi(4)).sum();
    let twiddles: Vec<_> = (0..n / 2)
        .map(|j| Complex::from_polar(1.0, -2.0 * PI * j as f64 / n as f64))
        .collect();
    let mut psd: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n / 2 + 1]);
    let mut samples = vec![[0.0; 3]; n];
    let mut buf = vec![Complex::default(); n];
    for _ in 0..segments {
        samples.iter_mut().for_each(|s| *s = sampler.next());
        for (axis, p) in psd.iter_mut().enumerate() {
            for ((b, s), w) in buf.iter_mut().zip(&samples).zip(&window) {
                *b = Complex::new(s[axis] * w, 0.0);
            }
            fft(&mut buf, &twiddles);
            p.iter_mut().zip(&buf).for_each(|(p, x)| *p += x.norm_sqr());
        }
    }
    // Two-sided S_k = dt·|X_k|² / (2π·Σw²), so that Σ over all N bins of S_k·Δω is the
    // window-weighted mean square; one-sided doubles all but k = 0 and N/2.
    let two_sided = sampler.dt_s / (2.0 * PI * sum_w2 * segments as f64);
    for p in &mut psd {
        let last = p.len() - 1;
        for (k, v) in p.iter_mut().enumerate() {
            let sides = if k == 0 || k == last { 1.0 } else { 2.0 };
            *v *= sides * two_sided;
        }
    }
    (psd, sum_w4 * n as f64 / (sum_w2 * sum_w2))
}

/// ∫₀^∞ Φ dω by the midpoint rule in θ, ω = tan θ / τ (exact for the first order's form).
fn analytic_integral(axis: &Axis) -> f64 {
    const STEPS: usize = 10_000;
    let d_theta = 0.5 * PI / STEPS as f64;
    (0..STEPS)
        .map(|i| {
            let theta = (i as f64 + 0.5) * d_theta;
            let omega = theta.tan() / axis.tau_s;
            axis.psd(axis.order, omega) * d_theta / (axis.tau_s * theta.cos().powi(2))
        })
        .sum()
}

/// Welch's segments: Hann windows of this many samples, τ/12 apart (so Nyquist is at
/// τω = 12π, past the top band's 10), i.e. 341 τ a window, bins 0.0184/τ rad/s apart.
const WINDOW: usize = 4096;
const SAMPLES_PER_TAU: f64 = 12.0;
/// Non-overlapping windows averaged: 2.0·10⁵ τ of gusts a run.
const SEGMENTS: usize = 600;

/// Checks one axis's Welch estimate `est` (sampled every `dt_s`) against the analytic Φ,
/// in bands of ±25 % about τω = ¼ … 8, each band's mean estimate against the same bins'
/// mean of the folded analytic Φ; and checks the variance as the spectrum's integral.
fn check_spectrum(axis: &Axis, est: &[f64], dt_s: f64, window_factor: f64) {
    let d_omega = 2.0 * PI / (WINDOW as f64 * dt_s);
    // The variance is the spectrum's integral: the analytic Φ's over 0..∞ and its folded
    // form's over the sampled band are σ² (which checks the convention here); the
    // estimate's is the windowed mean square, which errs from σ² as a mean square of all
    // the samples does, times the Hann window's variance factor.
    let sigma2 = axis.sigma_mps.powi(2);
    let integral = analytic_integral(axis);
    let folded: f64 = (0..=WINDOW / 2)
        .map(|k| {
            let edge = if k == 0 || k == WINDOW / 2 { 0.5 } else { 1.0 };
            edge * axis.sampled_psd(axis.order, k as f64 * d_omega, dt_s) * d_omega
        })
        .sum();
    let estimated: f64 = est.iter().sum::<f64>() * d_omega;
    let tol = SE_ALLOWED * 2.0 * axis.sigma_rel_se(dt_s, WINDOW * SEGMENTS) * window_factor.sqrt();
    println!(
        "∫Φ_{} dω: analytic {integral:.5}, folded {folded:.5}, estimated {estimated:.5} \
         against σ² {sigma2:.5} (estimate {:+.2} %, allowed ±{:.2} %)",
        axis.name,
        100.0 * (estimated / sigma2 - 1.0),
        100.0 * tol
    );
    assert!((integral / sigma2 - 1.0).abs() < 1e-6);
    assert!((folded / sigma2 - 1.0).abs() < 1e-3);
    assert!((estimated / sigma2 - 1.0).abs() < tol);

    let other = match axis.order {
        Order::First => Order::Second,
        Order::Second => Order::First,
    };
    let mut band_means = Vec::new();
    for x in [0.25, 0.5, 1.0, 2.0, 4.0, 8.0] {
        let omega = x / axis.tau_s;
        let bins: Vec<usize> = (0..=WINDOW / 2)
            .filter(|&k| (k as f64 * d_omega / omega - 1.0).abs() <= 0.25)
            .collect();
        let m = bins.len() as f64;
        let band_mean = |f: &dyn Fn(usize) -> f64| bins.iter().map(|&k| f(k)).sum::<f64>() / m;
        let measured = band_mean(&|k| est[k]);
        let analytic = |order| band_mean(&|k| axis.sampled_psd(order, k as f64 * d_omega, dt_s));
        let (expect, alternative) = (analytic(axis.order), analytic(other));
        // Each Hann periodogram bin is an exponential variable (relative error 1 per
        // window), correlated with its neighbours by |Σw²e^{−2πimn/N}|²/(Σw²)², 4/9 one bin
        // apart and 1/36 two apart; over M bins and K windows the mean's relative standard
        // error is √(Σ_ij c_|i−j|) / (M·√K).
        let pairs = m + 2.0 * (m - 1.0) * 4.0 / 9.0 + 2.0 * (m - 2.0).max(0.0) / 36.0;
        let tol = SE_ALLOWED * pairs.sqrt() / (m * (SEGMENTS as f64).sqrt());
        let err = measured / expect - 1.0;
        println!(
            "Φ_{}(τω = {x}, {omega:.3} rad/s, {} bins): {measured:.4e} against {expect:.4e} \
             ({:+.2} %, allowed ±{:.2} %); the other order {:+.1} %",
            axis.name,
            bins.len(),
            100.0 * err,
            100.0 * tol,
            100.0 * (alternative / expect - 1.0)
        );
        assert!(
            err.abs() < tol,
            "Φ_{} at τω = {x} off by {err:+.4}",
            axis.name
        );
        // Well below and above the corner the orders part (0.56 and 1.49 times, the second
        // over the first); at τω = 1 they meet.
        if x == 0.25 || x == 8.0 {
            assert!(
                (measured / alternative - 1.0).abs() > tol,
                "Φ_{} at τω = {x}: the other order fits as well",
                axis.name
            );
        }
        band_means.push(measured);
    }
    // Whatever its σ and L, a first-order spectrum P/(1 + (ω/c)²) that keeps a share r₁ of
    // its τω = ¼ value at τω = 1 has (ω/c)² = a²·(τω)² with a² = (1 − r₁)/(r₁ − 1/16), and
    // keeps (1 + a²/16)/(1 + 64a²) at τω = 8. The second order is flatter to its corner and
    // steeper past it (r₁ = 0.95, r₈ = 0.043). An r₁ of 1 or more no first order reaches.
    let r1 = band_means[2] / band_means[0];
    let r8 = band_means[5] / band_means[0];
    let a2 = (1.0 - r1) / (r1 - 1.0 / 16.0);
    let first_order_r8 = if r1 < 1.0 {
        (1.0 + a2 / 16.0) / (1.0 + 64.0 * a2)
    } else {
        f64::INFINITY
    };
    println!(
        "Φ_{} shape: r₁ = {r1:.3}, r₈ = {r8:.4}; a first-order spectrum with that r₁ has r₈ = {first_order_r8:.4}",
        axis.name
    );
    if axis.order == Order::Second {
        assert!(
            r8 < 0.5 * first_order_r8,
            "Φ_{} is not second order",
            axis.name
        );
    }
}

#[test]
fn gust_spectra_match_the_analytic_psd() {
    // 10 m AGL, 20 m/s: τ_u = τ_v = 3.37 s, τ_w = 0.50 s, corners 1/τ at 0.30 and 2.0 rad/s.
    // u and v share τ and so one run (every 0.28 s, 6.9·10⁵ s); w has its own (every
    // 42 ms, 1.0·10⁵ s), so that each axis is resolved alike in τω.
    const ALT_M: f64 = 10.0;
    const AIRSPEED_MPS: f64 = 20.0;
    let axes = mil_f_8785c(ALT_M, MODERATE_W20_KT, AIRSPEED_MPS);
    for (run, seed) in [(0..2, 11), (2..3, 12)] {
        let dt_s = axes[run.start].tau_s / SAMPLES_PER_TAU;
        let mut sampler = Sampler::new(seed, dt_s, ALT_M, AIRSPEED_MPS);
        let (psd, window_factor) = welch(&mut sampler, WINDOW, SEGMENTS);
        for i in run {
            check_spectrum(&axes[i], &psd[i], dt_s, window_factor);
        }
    }
}
