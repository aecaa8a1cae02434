//! The body-rate loop: PID per axis on normalized torque, after PX4's `RateControl`.
//!
//! torque = P·e + I + FF·ω_sp − D·dω/dt, with e = ω_sp − ω. The D term acts on the measured
//! rate (a setpoint step kicks nothing) through a first-order low-pass at MC_DTERM_CUTOFF.
//! Anti-windup is part of the contract: the integrator is clamped to ±MC_xR_INT_LIM; it never
//! grows in a direction the allocator reported saturated (conditional integration, PX4); and
//! what the allocator could not make is fed back (back-calculation, Åström & Hägglund, with
//! tracking gain 1/P as in Rundqwist 1990) so a long saturation bleeds it instead of leaving
//! it at the clamp.

use nalgebra::Vector3;

use super::allocator::Saturation;
use super::derivative::FilteredDerivative;
use super::params::ControlParams;

/// PX4's I-term attenuation: the I gain fades with the square of the rate error over this
/// (400 °/s), so a flip's large transient error does not charge the integrator (RateControl).
const I_FADE_RADPS: f64 = 400.0 * std::f64::consts::PI / 180.0;

/// The three-axis rate controller.
#[derive(Debug, Clone, PartialEq)]
pub struct RateController {
    p: Vector3<f64>,
    i: Vector3<f64>,
    d: Vector3<f64>,
    ff: Vector3<f64>,
    int_lim: Vector3<f64>,
    d_cutoff_hz: f64,
    integral: Vector3<f64>,
    rate_dot: FilteredDerivative,
}

impl RateController {
    /// A controller with `params`' gains and an empty integrator.
    pub fn new(params: &ControlParams) -> Self {
        let mut c = Self {
            p: Vector3::zeros(),
            i: Vector3::zeros(),
            d: Vector3::zeros(),
            ff: Vector3::zeros(),
            int_lim: Vector3::zeros(),
            d_cutoff_hz: 0.0,
            integral: Vector3::zeros(),
            rate_dot: FilteredDerivative::default(),
        };
        c.set_params(params);
        c
    }

    /// Take new gains, keeping the integrator (PX4 does the same on a parameter change).
    pub fn set_params(&mut self, params: &ControlParams) {
        let pr = params;
        let k = Vector3::new(pr.mc_rollrate_k, pr.mc_pitchrate_k, pr.mc_yawrate_k);
        self.p = k.component_mul(&Vector3::new(
            pr.mc_rollrate_p,
            pr.mc_pitchrate_p,
            pr.mc_yawrate_p,
        ));
        self.i = k.component_mul(&Vector3::new(
            pr.mc_rollrate_i,
            pr.mc_pitchrate_i,
            pr.mc_yawrate_i,
        ));
        self.d = k.component_mul(&Vector3::new(
            pr.mc_rollrate_d,
            pr.mc_pitchrate_d,
            pr.mc_yawrate_d,
        ));
        self.ff = Vector3::new(pr.mc_rollrate_ff, pr.mc_pitchrate_ff, pr.mc_yawrate_ff);
        self.int_lim = Vector3::new(pr.mc_rr_int_lim, pr.mc_pr_int_lim, pr.mc_yr_int_lim);
        self.d_cutoff_hz = pr.mc_dterm_cutoff;
    }

    /// One step: body rate and its setpoint (rad/s, FRD), `dt_s` since the last step, the
    /// allocator's last report, and whether the vehicle is landed (the integrator then holds).
    /// Returns normalized torque; a non-finite component comes out as 0.
    pub fn update(
        &mut self,
        rate_radps: Vector3<f64>,
        rate_sp_radps: Vector3<f64>,
        dt_s: f64,
        saturation: &Saturation,
        landed: bool,
    ) -> Vector3<f64> {
        let rate_dot = self.rate_dot.update(rate_radps, dt_s, self.d_cutoff_hz);
        let error = rate_sp_radps - rate_radps;
        let torque = self.p.component_mul(&error) + self.integral - self.d.component_mul(&rate_dot)
            + self.ff.component_mul(&rate_sp_radps);
        if !landed && dt_s.is_finite() && dt_s > 0.0 {
            self.integrate(&error, dt_s, saturation);
        }
        torque.map(|v| if v.is_finite() { v } else { 0.0 })
    }

    /// Advance the integrator with conditional integration and back-calculation.
    fn integrate(&mut self, error: &Vector3<f64>, dt_s: f64, saturation: &Saturation) {
        for axis in 0..3 {
            let unallocated = saturation.unallocated_torque_norm[axis];
            let mut e = error[axis];
            if self.p[axis] > 0.0 && unallocated.is_finite() {
                e -= unallocated / self.p[axis];
            }
            if saturation.torque_positive[axis] {
                e = e.min(0.0);
            }
            if saturation.torque_negative[axis] {
                e = e.max(0.0);
            }
            let fade = (error[axis] / I_FADE_RADPS).powi(2);
            let next = self.integral[axis] + (1.0 - fade).max(0.0) * self.i[axis] * e * dt_s;
            // A non-finite step (NaN rate) is dropped rather than poisoning the state.
            if next.is_finite() {
                self.integral[axis] = next.clamp(-self.int_lim[axis], self.int_lim[axis]);
            }
        }
    }

    /// The integrator state, normalized torque.
    pub fn integral(&self) -> Vector3<f64> {
        self.integral
    }

    /// The D term's input as of the latest step: the low-passed derivative of the measured
    /// rate, rad/s².
    pub fn rate_dot_radps2(&self) -> Vector3<f64> {
        self.rate_dot.value()
    }

    /// Empty the integrator and forget the derivative history.
    pub fn reset(&mut self) {
        self.integral = Vector3::zeros();
        self.rate_dot.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.004;

    fn controller() -> RateController {
        RateController::new(&ControlParams::default())
    }

    #[test]
    fn signs_and_equilibrium() {
        let mut c = controller();
        let none = Saturation::default();
        // At the setpoint with no history: no torque.
        let at_rest = c.update(Vector3::zeros(), Vector3::zeros(), DT, &none, false);
        assert_eq!(at_rest, Vector3::zeros());
        // Asked to roll right, pitch up, yaw right: positive torque on each axis.
        let sp = Vector3::new(1.0, 0.5, 0.3);
        let t = c.update(Vector3::zeros(), sp, DT, &none, false);
        assert!(t.iter().all(|v| *v > 0.0), "{t}");
        assert!(
            (t.x - ControlParams::default().mc_rollrate_p).abs() < 1e-12,
            "P only: {t}"
        );
    }

    #[test]
    fn derivative_acts_on_measurement_and_opposes_acceleration() {
        let mut c = controller();
        let none = Saturation::default();
        c.update(Vector3::zeros(), Vector3::zeros(), DT, &none, true);
        // A setpoint step gives P only (no derivative kick).
        let kick = c.update(
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
            DT,
            &none,
            true,
        );
        assert!((kick.x - ControlParams::default().mc_rollrate_p).abs() < 1e-12);
        // The vehicle accelerating in roll with zero setpoint: P and D both oppose it.
        let mut c = controller();
        c.update(Vector3::zeros(), Vector3::zeros(), DT, &none, true);
        let t = c.update(
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::zeros(),
            DT,
            &none,
            true,
        );
        assert!(
            t.x < -ControlParams::default().mc_rollrate_p * 0.1,
            "D adds to P: {}",
            t.x
        );
    }

    #[test]
    fn integrator_removes_offset_and_is_clamped() {
        let mut c = controller();
        let none = Saturation::default();
        for _ in 0..10_000 {
            c.update(
                Vector3::zeros(),
                Vector3::new(0.5, -0.5, 0.5),
                DT,
                &none,
                false,
            );
        }
        let lim = ControlParams::default();
        assert!((c.integral().x - lim.mc_rr_int_lim).abs() < 1e-12);
        assert!((c.integral().y + lim.mc_pr_int_lim).abs() < 1e-12);
        assert!((c.integral().z - lim.mc_yr_int_lim).abs() < 1e-12);
        c.reset();
        assert_eq!(c.integral(), Vector3::zeros());
    }

    #[test]
    fn landed_holds_the_integrator() {
        let mut c = controller();
        for _ in 0..100 {
            c.update(
                Vector3::zeros(),
                Vector3::new(1.0, 1.0, 1.0),
                DT,
                &Saturation::default(),
                true,
            );
        }
        assert_eq!(c.integral(), Vector3::zeros());
    }

    #[test]
    fn anti_windup_stops_growth_only_in_the_saturated_direction() {
        let mut c = controller();
        let roll_up = Saturation {
            torque_positive: [true, false, false],
            ..Saturation::default()
        };
        for _ in 0..100 {
            c.update(
                Vector3::zeros(),
                Vector3::new(1.0, 1.0, 0.0),
                DT,
                &roll_up,
                false,
            );
        }
        assert_eq!(c.integral().x, 0.0, "saturated positive: roll may not grow");
        assert!(c.integral().y > 0.0, "pitch is free");
        // Winding the other way (negative error) is still allowed on roll.
        c.update(
            Vector3::zeros(),
            Vector3::new(-1.0, 0.0, 0.0),
            DT,
            &roll_up,
            false,
        );
        assert!(c.integral().x < 0.0);
    }

    #[test]
    fn back_calculation_bleeds_a_saturated_integrator() {
        let mut c = controller();
        let none = Saturation::default();
        for _ in 0..2_000 {
            c.update(
                Vector3::zeros(),
                Vector3::new(1.0, 0.0, 0.0),
                DT,
                &none,
                false,
            );
        }
        let charged = c.integral().x;
        // The allocator made only 0.1 of the 0.55 asked: the integrator comes down even
        // while the error persists.
        let short = Saturation {
            torque_positive: [true, false, false],
            unallocated_torque_norm: Vector3::new(0.45, 0.0, 0.0),
            ..Saturation::default()
        };
        for _ in 0..50 {
            c.update(
                Vector3::zeros(),
                Vector3::new(1.0, 0.0, 0.0),
                DT,
                &short,
                false,
            );
        }
        assert!(
            c.integral().x < charged - 0.01,
            "{} vs {charged}",
            c.integral().x
        );
    }

    #[test]
    fn nan_never_reaches_the_state() {
        let mut c = controller();
        let none = Saturation::default();
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        let t = c.update(nan, Vector3::new(1.0, 1.0, 1.0), DT, &none, false);
        assert!(t.iter().all(|v| v.is_finite()));
        assert!(c.integral().iter().all(|v| v.is_finite()));
        let t = c.update(Vector3::zeros(), Vector3::zeros(), f64::NAN, &none, false);
        assert!(t.iter().all(|v| v.is_finite()));
    }
}
