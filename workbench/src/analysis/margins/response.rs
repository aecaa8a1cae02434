//! Frequency responses of one axis of the linearized plant, continuous and sampled.
//!
//! The plant is the 16-state (or 18) linearization with the rotor speeds behind the motor
//! lag, driven through one column `b`: the rotor speed commands one unit of normalized torque
//! on this axis makes (the autopilot's allocation, linearized at hover). The outputs are rows
//! of the state: the body rate, the attitude error and, for roll and pitch, the velocity the
//! tilt drives (signed so that a positive torque makes it grow).

use nalgebra::{Complex, DMatrix, DVector};

use super::super::discretize::zoh_matrices;
use super::super::error::AnalysisError;

/// One axis of the plant as the loops see it.
#[derive(Debug, Clone)]
pub struct AxisPlant {
    /// n×n state matrix of the linearization (motors as states).
    pub a: DMatrix<f64>,
    /// n: the state change per unit normalized torque on this axis.
    pub b: DVector<f64>,
    /// Index of the body rate on this axis (p, q or r).
    pub rate_row: usize,
    /// Index of the attitude error on this axis (δθ_x, δθ_y, δθ_z).
    pub attitude_row: usize,
    /// The velocity this axis tilts toward, and its sign: (row of ve, +1) for roll, (row of
    /// vn, −1) for pitch; none for yaw.
    pub velocity_row: Option<(usize, f64)>,
    /// The position along that velocity, with the same sign (rows of pe and pn).
    pub position_row: Option<(usize, f64)>,
}

/// The three outputs at one frequency, per unit torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// Body rate (rad/s).
    pub rate: Complex<f64>,
    /// Attitude (rad).
    pub attitude: Complex<f64>,
    /// Velocity (m/s), zero for yaw.
    pub velocity: Complex<f64>,
    /// Position (m), zero for yaw.
    pub position: Complex<f64>,
}

/// The plant's responses, continuous (s = jω) and through a zero-order hold at the
/// controller's rate with a pure delay of whole frames (z = e^{jωT}).
#[derive(Debug, Clone)]
pub struct Responses {
    plant: AxisPlant,
    phi: DMatrix<f64>,
    gamma: DVector<f64>,
    period_s: f64,
    delay_frames: u32,
}

impl Responses {
    /// Discretize `plant` at `rate_hz` with `delay_frames` of actuator delay.
    pub fn new(plant: AxisPlant, rate_hz: f64, delay_frames: u32) -> Result<Self, AnalysisError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(AnalysisError::BadRate(rate_hz));
        }
        let n = plant.a.nrows();
        if plant.a.ncols() != n || plant.b.len() != n {
            return Err(AnalysisError::Shape {
                name: "B",
                rows: plant.b.len(),
                cols: 1,
                expected: format!("{n}×1"),
            });
        }
        let b = DMatrix::from_column_slice(n, 1, plant.b.as_slice());
        for (name, m) in [("A", &plant.a), ("B", &b)] {
            if let Some(k) = m.iter().position(|v| !v.is_finite()) {
                return Err(AnalysisError::NonFinite {
                    name,
                    row: k % m.nrows(),
                    col: k / m.nrows(),
                });
            }
        }
        let period_s = 1.0 / rate_hz;
        let (phi, gamma) = zoh_matrices(&plant.a, &b, period_s);
        Ok(Responses {
            gamma: gamma.column(0).into_owned(),
            phi,
            plant,
            period_s,
            delay_frames,
        })
    }

    /// The sample period, s.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// (jωI − A)⁻¹·b read at the output rows; none where the matrix is singular (ω on a pole).
    pub fn continuous(&self, omega_radps: f64) -> Option<Outputs> {
        let s = Complex::new(0.0, omega_radps);
        let x = solve_shifted(&self.plant.a, &self.plant.b, s)?;
        Some(self.read(&x))
    }

    /// z^(−d)·(zI − Φ)⁻¹·Γ read at the output rows, z = e^{jωT}.
    pub fn discrete(&self, omega_radps: f64) -> Option<Outputs> {
        let z = Complex::from_polar(1.0, omega_radps * self.period_s);
        let x = solve_shifted(&self.phi, &self.gamma, z)?;
        let delay = z.powi(-(self.delay_frames as i32));
        Some(self.read(&x.map(|v| v * delay)))
    }

    fn read(&self, x: &DVector<Complex<f64>>) -> Outputs {
        let p = &self.plant;
        Outputs {
            rate: x[p.rate_row],
            attitude: x[p.attitude_row],
            velocity: p
                .velocity_row
                .map_or(Complex::new(0.0, 0.0), |(row, sign)| x[row] * sign),
            position: p
                .position_row
                .map_or(Complex::new(0.0, 0.0), |(row, sign)| x[row] * sign),
        }
    }
}

/// x = (λI − M)⁻¹·b.
fn solve_shifted(
    m: &DMatrix<f64>,
    b: &DVector<f64>,
    lambda: Complex<f64>,
) -> Option<DVector<Complex<f64>>> {
    let n = m.nrows();
    let shifted = DMatrix::from_fn(n, n, |i, j| {
        let d = if i == j {
            lambda
        } else {
            Complex::new(0.0, 0.0)
        };
        d - Complex::new(m[(i, j)], 0.0)
    });
    let rhs = b.map(|v| Complex::new(v, 0.0));
    let x = shifted.lu().solve(&rhs)?;
    x.iter()
        .all(|v| v.re.is_finite() && v.im.is_finite())
        .then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A double integrator behind a first-order lag: rate = k/(s(τs+1))·… checked at one ω.
    fn lagged_inertia(k: f64, tau: f64) -> AxisPlant {
        // States: attitude, rate, torque lag.
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, k, 0.0, 0.0, -1.0 / tau]);
        let b = DVector::from_column_slice(&[0.0, 0.0, 1.0 / tau]);
        AxisPlant {
            a,
            b,
            rate_row: 1,
            attitude_row: 0,
            velocity_row: None,
            position_row: None,
        }
    }

    #[test]
    fn continuous_response_is_the_transfer_function() {
        let (k, tau) = (300.0, 0.03);
        let r = Responses::new(lagged_inertia(k, tau), 250.0, 0).unwrap();
        let w = 40.0;
        let s = Complex::new(0.0, w);
        let want = k / (s * (s * tau + 1.0));
        let got = r.continuous(w).unwrap();
        assert!(
            (got.rate - want).norm() < 1e-12 * want.norm(),
            "{got:?} vs {want}"
        );
        assert!((got.attitude - want / s).norm() < 1e-12 * want.norm());
    }

    #[test]
    fn sampled_response_approaches_the_continuous_one_with_half_a_period_of_lag() {
        let r = Responses::new(lagged_inertia(300.0, 0.03), 1000.0, 0).unwrap();
        let w = 10.0;
        let (c, d) = (r.continuous(w).unwrap().rate, r.discrete(w).unwrap().rate);
        // The hold's lag is ωT/2 (and, sampled at the start of the hold, no more).
        let lag = (c / d).arg();
        assert!((lag - w * 0.0005).abs() < 2e-4, "lag {lag}");
        assert!((d.norm() / c.norm() - 1.0).abs() < 1e-3);
        // A frame of delay adds ωT of lag.
        let delayed = Responses::new(lagged_inertia(300.0, 0.03), 1000.0, 1).unwrap();
        let extra = (d / delayed.discrete(w).unwrap().rate).arg();
        assert!((extra - w * 0.001).abs() < 1e-12);
    }
}
