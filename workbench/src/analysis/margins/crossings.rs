//! Gain and phase margins of a loop transfer L(jω) known only by evaluation: a log grid to
//! find the crossings, bisection to place them.

use nalgebra::Complex;

/// Where the loop crosses unity gain and the negative real axis, and the margins there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Margins {
    /// How much the loop gain may rise before the closed loop oscillates, dB (none: no
    /// phase crossover below unity gain in the band, an unbounded margin).
    pub gain_margin_db: Option<f64>,
    /// The frequency of that phase crossover, Hz.
    pub phase_crossover_hz: Option<f64>,
    /// How much phase lag may be added at the gain crossover before it oscillates, degrees.
    pub phase_margin_deg: Option<f64>,
    /// The gain crossover, Hz.
    pub gain_crossover_hz: Option<f64>,
    /// The pure delay that would use up the phase margin, s.
    pub delay_margin_s: Option<f64>,
}

/// Grid points per decade of the search.
const POINTS_PER_DECADE: usize = 200;

/// The margins of `l` over the band `lo_hz..hi_hz`. Where the gain crosses unity more than
/// once, the crossing with the smallest phase margin counts; of the phase crossovers below
/// unity gain, the one with the smallest gain margin (the factor by which raising every gain
/// of the loop first makes it oscillate).
pub fn margins(l: &dyn Fn(f64) -> Option<Complex<f64>>, lo_hz: f64, hi_hz: f64) -> Margins {
    let decades = (hi_hz / lo_hz).log10();
    let n = (decades * POINTS_PER_DECADE as f64).ceil().max(2.0) as usize;
    let freq = |k: usize| lo_hz * 10f64.powf(decades * k as f64 / n as f64);
    let at = |f_hz: f64| l(2.0 * std::f64::consts::PI * f_hz);
    let mut out = Margins::default();
    let mut prev: Option<(f64, Complex<f64>)> = None;
    for k in 0..=n {
        let f = freq(k);
        let Some(v) = at(f) else {
            prev = None;
            continue;
        };
        if let Some((f0, v0)) = prev {
            if (v0.norm() - 1.0) * (v.norm() - 1.0) <= 0.0 && v0.norm() != v.norm() {
                let fc = bisect(f0, f, &|f| at(f).map(|v| v.norm().ln()));
                if let Some(lc) = at(fc) {
                    let pm = wrap_deg((lc.arg() + std::f64::consts::PI).to_degrees());
                    if out.phase_margin_deg.is_none_or(|m| pm < m) {
                        out.phase_margin_deg = Some(pm);
                        out.gain_crossover_hz = Some(fc);
                        out.delay_margin_s =
                            (pm > 0.0).then(|| pm.to_radians() / (2.0 * std::f64::consts::PI * fc));
                    }
                }
            }
            // The negative real axis: Im changes sign where Re < 0.
            if v0.im * v.im <= 0.0 && v0.im != v.im && (v0.re < 0.0 || v.re < 0.0) {
                let fp = bisect(f0, f, &|f| at(f).map(|v| v.im));
                if let Some(lp) = at(fp).filter(|lp| lp.re < 0.0 && lp.norm() < 1.0) {
                    let gm = -20.0 * lp.norm().log10();
                    if out.gain_margin_db.is_none_or(|m| gm < m) {
                        out.gain_margin_db = Some(gm);
                        out.phase_crossover_hz = Some(fp);
                    }
                }
            }
        }
        prev = Some((f, v));
    }
    // A sampled loop's response is real at the Nyquist frequency: it may touch the negative
    // real axis there without crossing it (an oscillation at half the sample rate).
    let on_axis = |v: &Complex<f64>| v.im.abs() <= 1e-9 * v.norm() && v.re < 0.0 && v.norm() < 1.0;
    if let Some((f, v)) = prev.filter(|(_, v)| on_axis(v)) {
        let gm = -20.0 * v.norm().log10();
        if out.gain_margin_db.is_none_or(|m| gm < m) {
            out.gain_margin_db = Some(gm);
            out.phase_crossover_hz = Some(f);
        }
    }
    out
}

/// The zero of `g` between `lo` and `hi` (a sign change), on a log frequency scale.
fn bisect(mut lo: f64, mut hi: f64, g: &dyn Fn(f64) -> Option<f64>) -> f64 {
    let Some(mut g_lo) = g(lo) else { return lo };
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        let Some(g_mid) = g(mid) else { break };
        if g_lo * g_mid <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
            g_lo = g_mid;
        }
    }
    (lo * hi).sqrt()
}

/// Degrees into (−180, 180].
fn wrap_deg(d: f64) -> f64 {
    let w = (d + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// k/(s(s+1)(s+2)): phase crossover at ω = √2, where |L| = k/6, so GM = 6/k.
    #[test]
    fn a_third_order_loop_has_its_textbook_margins() {
        let k = 2.0;
        let l = |w: f64| {
            let s = Complex::new(0.0, w);
            Some(k / (s * (s + 1.0) * (s + 2.0)))
        };
        let m = margins(&l, 0.001, 100.0);
        let gm = m.gain_margin_db.unwrap();
        assert!((gm - 20.0 * 3f64.log10()).abs() < 1e-9, "{gm}");
        let fp = m.phase_crossover_hz.unwrap() * 2.0 * std::f64::consts::PI;
        assert!((fp - 2f64.sqrt()).abs() < 1e-9);
        // Gain crossover: |L| = 1 and the phase margin from its phase.
        let wc = m.gain_crossover_hz.unwrap() * 2.0 * std::f64::consts::PI;
        let lc = l(wc).unwrap();
        assert!((lc.norm() - 1.0).abs() < 1e-9);
        let pm = 180.0 + lc.arg().to_degrees();
        assert!((m.phase_margin_deg.unwrap() - pm).abs() < 1e-9);
        assert!(pm > 0.0 && pm < 90.0);
        assert!((m.delay_margin_s.unwrap() - pm.to_radians() / wc).abs() < 1e-12);
    }

    #[test]
    fn a_first_order_loop_has_no_phase_crossover() {
        let l = |w: f64| Some(Complex::new(10.0, 0.0) / (Complex::new(0.0, w) + 1.0));
        let m = margins(&l, 0.001, 1000.0);
        assert_eq!(m.gain_margin_db, None);
        assert!(m.phase_margin_deg.unwrap() > 90.0);
    }
}
