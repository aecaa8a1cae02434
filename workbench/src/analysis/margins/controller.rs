//! The cascade's controllers as transfer functions, continuous and as the autopilot computes
//! them each frame.
//!
//! A PID on one axis, u = P·e + I + FF·r − D·ẏ_f with e = r − y: the D term differentiates the
//! measurement through a first-order low-pass. What a margin sees is the feedback part from
//! y to u, C_fb = P + I/s + D·s·ω_c/(s + ω_c); what a closed inner loop passes on from its
//! setpoint is C_sp = P + I/s + FF. Sampled as the autopilot runs it: the integrator adds
//! I·e·T after the output is formed (I·T/(z − 1)); the derivative is a backward difference
//! through the filter y_f ← y_f + α·(ẏ − y_f), α = T/(T + 1/ω_c).

use std::f64::consts::PI;

use nalgebra::Complex;

/// One axis's PID gains (any common loop gain such as MC_ROLLRATE_K already applied).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Proportional gain.
    pub p: f64,
    /// Integral gain, per second.
    pub i: f64,
    /// Derivative gain, seconds.
    pub d: f64,
    /// Setpoint feed-forward gain.
    pub ff: f64,
    /// The derivative's low-pass cutoff, Hz (0: none).
    pub d_cutoff_hz: f64,
}

impl Pid {
    /// Every gain finite, the cutoff finite and not negative.
    pub fn is_valid(&self) -> bool {
        [self.p, self.i, self.d, self.ff]
            .iter()
            .all(|g| g.is_finite())
            && self.d_cutoff_hz.is_finite()
            && self.d_cutoff_hz >= 0.0
    }

    /// C_fb(jω) and C_sp(jω) of the continuous controller.
    pub fn continuous(&self, omega_radps: f64) -> (Complex<f64>, Complex<f64>) {
        let s = Complex::new(0.0, omega_radps);
        let integral = self.i / s;
        let derivative = if self.d_cutoff_hz > 0.0 {
            let wc = 2.0 * PI * self.d_cutoff_hz;
            s * self.d * wc / (s + wc)
        } else {
            s * self.d
        };
        let p = Complex::new(self.p, 0.0);
        (p + integral + derivative, p + integral + self.ff)
    }

    /// C_fb and C_sp at z = e^{jωT}, as the autopilot's step computes them.
    pub fn discrete(&self, omega_radps: f64, period_s: f64) -> (Complex<f64>, Complex<f64>) {
        let z = Complex::from_polar(1.0, omega_radps * period_s);
        let one = Complex::new(1.0, 0.0);
        let integral = self.i * period_s / (z - one);
        let alpha = if self.d_cutoff_hz > 0.0 {
            period_s / (period_s + 1.0 / (2.0 * PI * self.d_cutoff_hz))
        } else {
            1.0
        };
        let difference = (one - one / z) / period_s;
        let filter = alpha / (one - (1.0 - alpha) / z);
        let p = Complex::new(self.p, 0.0);
        (
            p + integral + difference * filter * self.d,
            p + integral + self.ff,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PID: Pid = Pid {
        p: 0.15,
        i: 0.2,
        d: 0.003,
        ff: 0.1,
        d_cutoff_hz: 30.0,
    };

    #[test]
    fn the_sampled_controller_tends_to_the_continuous_one_at_low_frequency() {
        let w = 2.0;
        let (c_fb, c_sp) = PID.continuous(w);
        let (d_fb, d_sp) = PID.discrete(w, 1e-4);
        assert!((c_fb - d_fb).norm() < 1e-3 * c_fb.norm(), "{c_fb} {d_fb}");
        assert!((c_sp - d_sp).norm() < 1e-3 * c_sp.norm());
    }

    /// The sampled form is the step the autopilot runs: feed a sinusoid through the
    /// difference equations and compare the steady output with the transfer function.
    #[test]
    fn the_sampled_controller_is_the_difference_equation() {
        let (t, w) = (0.004, 60.0);
        let alpha = t / (t + 1.0 / (2.0 * PI * PID.d_cutoff_hz));
        let (mut integral, mut prev, mut filtered) = (0.0, 0.0, 0.0);
        let mut outputs = Vec::new();
        for k in 0..4000 {
            let y = (w * t * k as f64).sin();
            filtered += ((y - prev) / t - filtered) * alpha;
            prev = y;
            let e = -y; // r = 0: u = C_fb·(−y)
            outputs.push(PID.p * e + integral - PID.d * filtered);
            integral += PID.i * e * t;
        }
        let (fb, _) = PID.discrete(w, t);
        // Remove the integrator's constant offset from the start: compare the swing.
        let tail = &outputs[3000..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        let amplitude = tail.iter().map(|u| (u - mean).abs()).fold(0.0, f64::max);
        assert!(
            (amplitude - fb.norm()).abs() < 1e-2 * fb.norm(),
            "{amplitude} vs {}",
            fb.norm()
        );
        // And its phase: u_k against −sin at the same instant.
        let k = 3999;
        let predicted = -(fb * Complex::from_polar(1.0, w * t * k as f64)).im;
        assert!((outputs[k] - mean - predicted).abs() < 1e-2 * fb.norm());
    }
}
