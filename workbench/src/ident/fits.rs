//! The log cut to its airborne flight and put on the frames, and the rigid-body stages: kT,
//! the inertias with kQ, and the horizontal drag (see the module doc of [`super`]).

use nalgebra::{DVector, Vector3};
use sim_plant::environment::{density_ratio, pressure_altitude_m};

use super::filter::{interpolate, zero_phase};
use super::lm::{self, Fit};
use super::{Estimate, FlightSignals, IdentError, Identified};

/// The rate equations' low-pass, Hz: past the excitation's 8 Hz band, well below the
/// gyro noise's Nyquist.
const RATE_CUTOFF_HZ: f64 = 12.0;
/// The drag equation's low-pass, Hz: drag acts on the velocity, which changes slowly; the
/// accelerometer's noise and the attitude's fast motion are filtered out.
const DRAG_CUTOFF_HZ: f64 = 1.0;
/// Frames dropped at each end of a filtered series (the filter's start-up), s.
const EDGE_S: f64 = 1.0;
/// Airborne flight needed, s.
const MIN_AIRBORNE_S: f64 = 20.0;

/// The flight's longest airborne stretch, on its frames.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub t_s: Vec<f64>,
    /// Mean frame period, s.
    pub dt_s: f64,
    pub gyro_radps: Vec<Vector3<f64>>,
    pub accel_mps2: Vec<Vector3<f64>>,
    pub command: Vec<Vec<f64>>,
    pub voltage_v: Vec<f64>,
    pub density_ratio: Vec<f64>,
    /// ESC reports: the frame each came on and the rotors' speeds.
    pub esc: Vec<(usize, Vec<f64>)>,
    /// Estimated velocity in body axes, with the frame it came on.
    pub velocity_body: Vec<(usize, Vector3<f64>)>,
}

impl Prepared {
    /// `s` cut to its longest airborne stretch, checked for every signal the fits need.
    pub fn new(s: &FlightSignals, a: &airframe::Airframe) -> Result<Prepared, IdentError> {
        let n = s.t_s.len();
        if n == 0 || s.gyro_radps.len() != n || s.accel_mps2.len() != n {
            return Err(IdentError::Missing("IMU samples (sensor_combined)"));
        }
        if s.command.len() != n || s.airborne.len() != n {
            return Err(IdentError::Missing(
                "motor command on every IMU sample (actuator_motors, logged with --excite)",
            ));
        }
        if s.command.iter().any(|c| c.len() != a.rotor_count()) {
            return Err(IdentError::RotorCount("motor commands", a.rotor_count()));
        }
        if s.esc.is_empty() {
            return Err(IdentError::Missing("ESC speeds (esc_status)"));
        }
        if s.esc.iter().any(|(_, w)| w.len() != a.rotor_count()) {
            return Err(IdentError::RotorCount("ESC reports", a.rotor_count()));
        }
        if s.battery_v.is_empty() {
            return Err(IdentError::Missing("pack voltage (battery_status)"));
        }
        if s.pressure_pa.is_empty() {
            return Err(IdentError::Missing(
                "barometric pressure (vehicle_air_data)",
            ));
        }
        if s.velocity.is_empty() {
            return Err(IdentError::Missing(
                "estimated velocity and attitude (vehicle_local_position, vehicle_attitude)",
            ));
        }
        let (k0, k1) = longest_run(&s.airborne);
        let t_s = s.t_s[k0..k1].to_vec();
        let span_s = t_s.last().zip(t_s.first()).map_or(0.0, |(b, a)| b - a);
        if span_s < MIN_AIRBORNE_S {
            return Err(IdentError::TooShort(span_s));
        }
        let dt_s = span_s / (t_s.len() - 1) as f64;
        let frame_of = |t: f64| -> Option<usize> {
            let i = t_s.partition_point(|&x| x < t - 0.5 * dt_s);
            (i < t_s.len() && (t_s[i] - t).abs() <= 0.5 * dt_s).then_some(i)
        };
        let esc: Vec<(usize, Vec<f64>)> = s
            .esc
            .iter()
            .filter_map(|(t, w)| Some((frame_of(*t)?, w.clone())))
            .collect();
        if esc.len() < 10 {
            return Err(IdentError::Missing("ESC speeds in the airborne flight"));
        }
        let velocity_body = s
            .velocity
            .iter()
            .filter_map(|(t, v, q)| Some((frame_of(*t)?, q.inverse_transform_vector(v))))
            .collect();
        let voltage_v = interpolate(&s.battery_v, &t_s).unwrap_or_default();
        let density: Vec<(f64, f64)> = s
            .pressure_pa
            .iter()
            .map(|(t, p)| (*t, density_ratio(pressure_altitude_m(*p))))
            .collect();
        let density_ratio = interpolate(&density, &t_s).unwrap_or_default();
        Ok(Prepared {
            dt_s,
            gyro_radps: s.gyro_radps[k0..k1].to_vec(),
            accel_mps2: s.accel_mps2[k0..k1].to_vec(),
            command: s.command[k0..k1].to_vec(),
            voltage_v,
            density_ratio,
            esc,
            velocity_body,
            t_s,
        })
    }

    /// The frames the fits use: past the first ESC report and the filters' edges.
    fn inner_frames(&self) -> std::ops::Range<usize> {
        let edge = (EDGE_S / self.dt_s).ceil() as usize;
        let start = self.esc[0].0.max(edge);
        start..self.t_s.len().saturating_sub(edge).max(start)
    }
}

/// The longest run of `true`, as a half-open range.
fn longest_run(flags: &[bool]) -> (usize, usize) {
    let (mut best, mut start) = ((0, 0), None);
    for (i, &f) in flags.iter().chain([false].iter()).enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if i - s > best.1 - best.0 {
                    best = (s, i);
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

fn fit_error(stage: &'static str) -> impl Fn(lm::LmError) -> IdentError {
    move |e| IdentError::Fit {
        stage,
        reason: e.to_string(),
    }
}

fn estimate(name: &'static str, fit: &Fit, i: usize, nominal: f64, unit: &'static str) -> Estimate {
    Estimate {
        name,
        value: fit.x[i],
        ci95: fit.ci95[i],
        nominal,
        unit,
    }
}

/// kT, the inertias with kQ and the drag, given the motor fit and its speeds.
pub fn all(
    f: &Prepared,
    a: &airframe::Airframe,
    motor: &Fit,
    w: &[Vec<f64>],
) -> Result<Identified, IdentError> {
    let frames = f.inner_frames();
    let rho = &f.density_ratio;
    let sum_w2: Vec<f64> = w.iter().map(|w| w.iter().map(|x| x * x).sum()).collect();

    // 2. kT. No accelerometer bias is fitted: an IMU of this class holds its bias to
    // ~0.05 mg, 5e-5 of kT, while a free bias trades against kT wherever the collective
    // barely moves (the rate excitations) and took 2 % off it.
    let m = a.mass_kg;
    let thrust = lm::minimize(
        |x| {
            DVector::from_iterator(
                frames.len(),
                frames
                    .clone()
                    .map(|k| f.accel_mps2[k].z + x[0] * rho[k] * sum_w2[k] / m),
            )
        },
        DVector::from_vec(vec![a.rotor.kt]),
        &DVector::from_vec(vec![a.rotor.kt]),
        1.0,
    )
    .map_err(fit_error("kT"))?;
    let kt = thrust.x[0];

    // Per-frame torque terms, then all filtered alike.
    let n = f.t_s.len();
    let (mut tx, mut ty, mut q_drag, mut spin_up, mut h_z) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    for k in 0..n {
        let (prev, next) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let span = f.t_s[next] - f.t_s[prev];
        for (i, r) in a.rotors.iter().enumerate() {
            let t = kt * rho[k] * w[k][i] * w[k][i];
            // r × (0, 0, −T) = (−y·T, x·T, 0).
            tx[k] -= r.position_m.y * t;
            ty[k] += r.position_m.x * t;
            let s = r.spin.momentum_sign();
            q_drag[k] += s * rho[k] * w[k][i] * w[k][i];
            if span > 0.0 {
                spin_up[k] += s * a.rotor.jr_kgm2 * (w[next][i] - w[prev][i]) / span;
            }
            h_z[k] += s * a.rotor.jr_kgm2 * w[k][i];
        }
    }
    let lp = |x: &[f64]| zero_phase(x, f.dt_s, RATE_CUTOFF_HZ);
    let axis =
        |i: usize| -> Vec<f64> { lp(&f.gyro_radps.iter().map(|g| g[i]).collect::<Vec<_>>()) };
    let (p, q, r) = (axis(0), axis(1), axis(2));
    let accel_of = |rate: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                let span = f.t_s[b] - f.t_s[a];
                if span > 0.0 {
                    (rate[b] - rate[a]) / span
                } else {
                    0.0
                }
            })
            .collect()
    };
    let (p_dot, q_dot, r_dot) = (accel_of(&p), accel_of(&q), accel_of(&r));
    let vel = velocity_on_frames(f);
    let (vx, vy) = (
        lp(&vel.iter().map(|v| v.x).collect::<Vec<_>>()),
        lp(&vel.iter().map(|v| v.y).collect::<Vec<_>>()),
    );
    let i0 = a.inertia_kgm2;
    // Gyroscopic terms, −ω × (I·ω + h): with the nominal I (the cross-inertia terms are two
    // orders below the thrust torques) and the rotors' momentum h_z.
    let gyro_x: Vec<f64> = (0..n)
        .map(|k| -(i0[(2, 2)] - i0[(1, 1)]) * q[k] * r[k] - q[k] * h_z[k])
        .collect();
    let gyro_y: Vec<f64> = (0..n)
        .map(|k| (i0[(2, 2)] - i0[(0, 0)]) * p[k] * r[k] + p[k] * h_z[k])
        .collect();
    let (tx, ty, gyro_x, gyro_y) = (lp(&tx), lp(&ty), lp(&gyro_x), lp(&gyro_y));
    let (q_drag, spin_up) = (lp(&q_drag), lp(&spin_up));
    // Neighbouring residuals share the filter's memory: about fs/(2·fc) per independent one.
    let correlated = 1.0 / (2.0 * RATE_CUTOFF_HZ * f.dt_s);

    // 3. Ixx and Iyy: I·ω̇ = τ + gyroscopic + d·ω + e·v + b.
    let roll_pitch = |stage: &'static str,
                      alpha: &[f64],
                      torque: &[f64],
                      gyro: &[f64],
                      rate: &[f64],
                      v: &[f64],
                      i_nom: f64|
     -> Result<Fit, IdentError> {
        lm::minimize(
            |x| {
                DVector::from_iterator(
                    frames.len(),
                    frames.clone().map(|k| {
                        alpha[k]
                            - (torque[k] + gyro[k] + x[1] * rate[k] + x[2] * v[k] + x[3]) / x[0]
                    }),
                )
            },
            DVector::from_vec(vec![i_nom, 0.0, 0.0, 0.0]),
            &DVector::from_vec(vec![i_nom, 1e-3, 1e-3, 1e-3]),
            correlated,
        )
        .map_err(fit_error(stage))
    };
    let roll = roll_pitch("Ixx", &p_dot, &tx, &gyro_x, &p, &vy, i0[(0, 0)])?;
    let pitch = roll_pitch("Iyy", &q_dot, &ty, &gyro_y, &q, &vx, i0[(1, 1)])?;

    // 4. Izz and kQ: Izz·ṙ = −kQ·Σ s·(ρ/ρ₀)·ω² − J_r·Σ s·ω̇ + d·r + b.
    let yaw = lm::minimize(
        |x| {
            DVector::from_iterator(
                frames.len(),
                frames.clone().map(|k| {
                    r_dot[k] - (-x[1] * q_drag[k] - spin_up[k] + x[2] * r[k] + x[3]) / x[0]
                }),
            )
        },
        DVector::from_vec(vec![i0[(2, 2)], a.rotor.kq, 0.0, 0.0]),
        &DVector::from_vec(vec![i0[(2, 2)], a.rotor.kq, 1e-3, 1e-3]),
        correlated,
    )
    .map_err(fit_error("Izz and kQ"))?;

    // 5. Drag: the body's horizontal specific force −D·v/m plus an accelerometer bias.
    let slow = |x: &[f64]| zero_phase(x, f.dt_s, DRAG_CUTOFF_HZ);
    let ax = slow(&f.accel_mps2.iter().map(|a| a.x).collect::<Vec<_>>());
    let ay = slow(&f.accel_mps2.iter().map(|a| a.y).collect::<Vec<_>>());
    let vxs = slow(&vel.iter().map(|v| v.x).collect::<Vec<_>>());
    let vys = slow(&vel.iter().map(|v| v.y).collect::<Vec<_>>());
    let drag_frames: Vec<usize> = f
        .velocity_body
        .iter()
        .map(|(k, _)| *k)
        .filter(|k| frames.contains(k))
        .collect();
    let d_nom = a.hover_horizontal_drag_n_per_mps(mean(rho));
    let drag = lm::minimize(
        |x| {
            DVector::from_iterator(
                2 * drag_frames.len(),
                drag_frames.iter().flat_map(|&k| {
                    [
                        ax[k] + x[0] * vxs[k] / m - x[1],
                        ay[k] + x[0] * vys[k] / m - x[2],
                    ]
                }),
            )
        },
        DVector::from_vec(vec![d_nom, 0.0, 0.0]),
        &DVector::from_vec(vec![d_nom, 0.1, 0.1]),
        // The velocity samples come at the estimator's rate; the filter correlates them
        // over about 1/(2·fc) s.
        drag_frames.len() as f64 / (f.t_s.len() as f64 * f.dt_s * 2.0 * DRAG_CUTOFF_HZ),
    )
    .map_err(fit_error("horizontal drag"))?;

    Ok(Identified {
        kt_n_per_radps2: estimate("kt_n_per_radps2", &thrust, 0, a.rotor.kt, "N/(rad/s)²"),
        kq_nm_per_radps2: estimate("kq_nm_per_radps2", &yaw, 1, a.rotor.kq, "N·m/(rad/s)²"),
        ixx_kgm2: estimate("ixx_kgm2", &roll, 0, i0[(0, 0)], "kg·m²"),
        iyy_kgm2: estimate("iyy_kgm2", &pitch, 0, i0[(1, 1)], "kg·m²"),
        izz_kgm2: estimate("izz_kgm2", &yaw, 0, i0[(2, 2)], "kg·m²"),
        horizontal_drag_n_per_mps: estimate(
            "horizontal_drag_n_per_mps",
            &drag,
            0,
            d_nom,
            "N/(m/s)",
        ),
        tau_motor_s: estimate("tau_motor_s", motor, 0, a.rotor.tau_motor_s, "s"),
        density_ratio: mean(rho),
        duration_s: f.t_s.len() as f64 * f.dt_s,
    })
}

/// The estimated body velocity on every frame, interpolated between its samples.
fn velocity_on_frames(f: &Prepared) -> Vec<Vector3<f64>> {
    let component = |i: usize| {
        let series: Vec<(f64, f64)> = f
            .velocity_body
            .iter()
            .map(|(k, v)| (f.t_s[*k], v[i]))
            .collect();
        interpolate(&series, &f.t_s).unwrap_or_else(|| vec![0.0; f.t_s.len()])
    };
    let (x, y, z) = (component(0), component(1), component(2));
    (0..f.t_s.len())
        .map(|k| Vector3::new(x[k], y[k], z[k]))
        .collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}
