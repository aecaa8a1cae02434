//! Trim: the equilibrium of the full plant model at a steady NED velocity (hover at zero).
//!
//! Unknowns: roll, pitch (yaw is given) and the rotors' wrench w = (thrust, τx, τy, τz),
//! spread over the rotors by the minimum-norm allocation ω_i² = (M⁺·w)_i — for a quad that
//! is every rotor speed, for a hexa the least-effort split the allocator would pick. Each
//! rotor's speed equals its command, so the motor lag is at rest. Equations: the body
//! velocity and body rate derivatives are zero (six of them), with body rates zero and the
//! velocity held at the trim velocity (so the position rate is that velocity). Damped
//! Newton on the plant's own derivative with a central-difference Jacobian.

use nalgebra::{DMatrix, DVector, SMatrix, SVector, UnitQuaternion, Vector3};

use super::error::AnalysisError;
use super::plant_point::AnalysisPlant;

/// Newton stops when every equation is this small (m/s², rad/s²): far below the 1e-10
/// the trim promises, and still well above double rounding at these magnitudes.
const NEWTON_TOLERANCE: f64 = 1e-13;
/// The trim promises every dynamic state's residual below this.
pub const TRIM_RESIDUAL_LIMIT: f64 = 1e-10;
const MAX_ITERATIONS: usize = 60;
/// Beyond this tilt the "steady level flight" is no longer one a multirotor flies.
const MAX_TILT_RAD: f64 = 80.0 * std::f64::consts::PI / 180.0;

/// An equilibrium of the plant.
#[derive(Debug, Clone)]
pub struct Trim {
    pub velocity_ned_mps: Vector3<f64>,
    /// Body → NED.
    pub attitude: UnitQuaternion<f64>,
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
    /// Rotor speeds = commands, physical order M1..Mn.
    pub rotor_radps: Vec<f64>,
    /// kT·ω² per rotor.
    pub thrust_n: Vec<f64>,
    /// The largest |derivative| of any dynamic state (velocity, rates, attitude, rotors,
    /// and position rate minus the trim velocity).
    pub residual: f64,
    pub iterations: usize,
}

impl Trim {
    /// Total thrust over the rotors' total at full speed on a full pack.
    pub fn thrust_fraction(&self, plant: &AnalysisPlant) -> f64 {
        let max = plant.rotor_count() as f64
            * plant.airframe.rotor.kt
            * plant.airframe.rotor.omega_max_radps.powi(2);
        self.thrust_n.iter().sum::<f64>() / max
    }

    /// The mean normalized command u (SPEC §3's map, full pack).
    pub fn mean_command(&self, plant: &AnalysisPlant) -> f64 {
        let r = &plant.airframe.rotor;
        self.rotor_radps
            .iter()
            .map(|&w| airframe::command_from_omega(w, r.omega_min_radps, r.omega_max_radps))
            .sum::<f64>()
            / self.rotor_radps.len() as f64
    }
}

/// The 4×n map from squared rotor speeds to (thrust, τx, τy, τz), body FRD.
fn mixer(plant: &AnalysisPlant) -> DMatrix<f64> {
    let a = &plant.airframe;
    let n = a.rotor_count();
    DMatrix::from_fn(4, n, |row, i| {
        let r = &a.rotors[i];
        match row {
            0 => a.rotor.kt,
            1 => -r.position_m.y * a.rotor.kt,
            2 => r.position_m.x * a.rotor.kt,
            _ => r.spin.yaw_torque_sign() * a.rotor.kq,
        }
    })
}

struct Problem<'a> {
    plant: &'a AnalysisPlant,
    allocation: DMatrix<f64>,
    velocity_ned_mps: Vector3<f64>,
    yaw_rad: f64,
}

impl Problem<'_> {
    fn attitude(&self, z: &SVector<f64, 6>) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(z[0], z[1], self.yaw_rad)
    }

    /// Rotor speeds for unknowns z, or None where a rotor would need a negative ω².
    fn rotors(&self, z: &SVector<f64, 6>) -> Option<Vec<f64>> {
        let w = DVector::from_column_slice(&z.as_slice()[2..6]);
        let sq = &self.allocation * w;
        sq.iter().map(|&s| (s >= 0.0).then(|| s.sqrt())).collect()
    }

    /// Velocity and rate derivatives at z (body axes), or None off the domain.
    fn residual(&self, z: &SVector<f64, 6>) -> Option<SVector<f64, 6>> {
        let rotors = self.rotors(z)?;
        let x = self.plant.state(
            &self.attitude(z),
            &self.velocity_ned_mps,
            &Vector3::zeros(),
            &rotors,
        );
        let d = self.plant.derivative(&x, &rotors);
        let r = SVector::<f64, 6>::from_iterator(
            d.vel_body_mps
                .iter()
                .chain(d.rate_body_radps.iter())
                .copied(),
        );
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self, z: &SVector<f64, 6>, scale: &SVector<f64, 6>) -> Option<SMatrix<f64, 6, 6>> {
        let mut j = SMatrix::<f64, 6, 6>::zeros();
        for k in 0..6 {
            let h = 1e-6 * scale[k];
            let mut zp = *z;
            let mut zm = *z;
            zp[k] += h;
            zm[k] -= h;
            let col = (self.residual(&zp)? - self.residual(&zm)?) / (2.0 * h);
            j.set_column(k, &col);
        }
        Some(j)
    }
}

/// Trim the plant at `velocity_ned_mps` with heading `yaw_rad`.
pub fn trim(
    plant: &AnalysisPlant,
    velocity_ned_mps: Vector3<f64>,
    yaw_rad: f64,
) -> Result<Trim, AnalysisError> {
    let fail = |why: String| AnalysisError::NoTrim {
        velocity_ned_mps: velocity_ned_mps.into(),
        why,
    };
    if !velocity_ned_mps.iter().all(|v| v.is_finite()) || !yaw_rad.is_finite() {
        return Err(fail("the velocity and heading must be finite".into()));
    }
    let m = mixer(plant);
    let allocation = m
        .clone()
        .pseudo_inverse(1e-15)
        .map_err(|_| fail("the rotor mixer has no pseudo-inverse".into()))?;
    let p = Problem {
        plant,
        allocation,
        velocity_ned_mps,
        yaw_rad,
    };
    let weight_n = plant.airframe.mass_kg * airframe::frames::GRAVITY_MPS2;
    let mut z = initial_guess(plant, &velocity_ned_mps, yaw_rad).map_err(fail)?;
    // Unknowns in their natural sizes: angles in rad, thrust in N, torques as thrust × arm.
    let arm_m = plant.model.hub_reach_m.max(1e-3);
    let scale = SVector::<f64, 6>::from([
        1.0,
        1.0,
        weight_n,
        weight_n * arm_m,
        weight_n * arm_m,
        weight_n * arm_m,
    ]);
    let mut r = p
        .residual(&z)
        .ok_or_else(|| fail("the first guess is outside the rotors' range".into()))?;
    let mut iterations = 0;
    while r.amax() > NEWTON_TOLERANCE {
        if iterations == MAX_ITERATIONS {
            return Err(fail(format!(
                "Newton stalled after {MAX_ITERATIONS} iterations at residual {:.2e}",
                r.amax()
            )));
        }
        iterations += 1;
        let j = p
            .jacobian(&z, &scale)
            .ok_or_else(|| fail("a rotor needs a negative thrust".into()))?;
        let step = j
            .lu()
            .solve(&(-r))
            .ok_or_else(|| fail("the trim Jacobian is singular".into()))?;
        // Halve the step until the residual falls (or is at rounding level already).
        let mut t = 1.0;
        loop {
            let trial = z + step * t;
            if let Some(rt) = p.residual(&trial)
                && (rt.norm() < r.norm() || rt.amax() <= NEWTON_TOLERANCE)
            {
                z = trial;
                r = rt;
                break;
            }
            t *= 0.5;
            if t < 1e-6 {
                return Err(fail(format!(
                    "Newton found no descent at residual {:.2e} (a rotor would need a negative thrust)",
                    r.amax()
                )));
            }
        }
    }
    finish(&p, &z, iterations).map_err(fail)
}

/// Thrust balancing weight and drag, and the tilt that points it: linear drag on every
/// axis, rotor drag (at hover rotor speed) only on the horizontal ones, as near level.
fn initial_guess(
    plant: &AnalysisPlant,
    v: &Vector3<f64>,
    yaw_rad: f64,
) -> Result<SVector<f64, 6>, String> {
    let a = &plant.airframe;
    let rotor_drag = if a.effects.rotor_drag {
        a.rotor.rotor_drag_ns_per_m_rad * a.rotor_count() as f64 * a.hover_omega_radps()
    } else {
        0.0
    };
    let drag = Vector3::new(
        a.linear_drag_n_per_mps + rotor_drag,
        a.linear_drag_n_per_mps + rotor_drag,
        a.linear_drag_n_per_mps,
    );
    // Thrust vector (NED) = drag·v − m·g·e_D, seen in the yaw-aligned frame.
    let t_ned =
        v.component_mul(&drag) - Vector3::new(0.0, 0.0, a.mass_kg * airframe::frames::GRAVITY_MPS2);
    if t_ned.z >= 0.0 {
        return Err(format!(
            "the drag ({:.2} N up) outweighs the vehicle ({:.2} N): the rotors would have to push down",
            t_ned.z + a.mass_kg * airframe::frames::GRAVITY_MPS2,
            a.mass_kg * airframe::frames::GRAVITY_MPS2
        ));
    }
    let t = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad).inverse_transform_vector(&t_ned);
    // Body z points against the thrust: z_B = (cφ·sθ, −sφ, cφ·cθ) at zero yaw.
    let zb = -t / t.norm();
    let roll = (-zb.y).clamp(-1.0, 1.0).asin();
    let pitch = zb.x.atan2(zb.z);
    Ok(SVector::<f64, 6>::from([
        roll,
        pitch,
        t.norm(),
        0.0,
        0.0,
        0.0,
    ]))
}

fn finish(p: &Problem, z: &SVector<f64, 6>, iterations: usize) -> Result<Trim, String> {
    let plant = p.plant;
    let a = &plant.airframe;
    let tilt = (z[0].cos() * z[1].cos()).clamp(-1.0, 1.0).acos();
    if tilt > MAX_TILT_RAD {
        return Err(format!(
            "it needs a tilt of {:.0}°, beyond {:.0}°",
            tilt.to_degrees(),
            MAX_TILT_RAD.to_degrees()
        ));
    }
    let rotors = p.rotors(z).ok_or("a rotor needs a negative thrust")?;
    for (w, r) in rotors.iter().zip(&a.rotors) {
        if *w > a.rotor.omega_max_radps {
            return Err(format!(
                "rotor {} would need {w:.0} rad/s, above the top speed {:.0} rad/s",
                r.name, a.rotor.omega_max_radps
            ));
        }
        if *w < a.rotor.omega_min_radps {
            return Err(format!(
                "rotor {} would need {w:.0} rad/s, below the armed idle {:.0} rad/s",
                r.name, a.rotor.omega_min_radps
            ));
        }
    }
    let attitude = p.attitude(z);
    let x = plant.state(&attitude, &p.velocity_ned_mps, &Vector3::zeros(), &rotors);
    let d = plant.derivative(&x, &rotors);
    let n = plant.rotor_count();
    let residual = d
        .vel_body_mps
        .iter()
        .chain(d.rate_body_radps.iter())
        .chain(d.att.coords.iter())
        .chain(d.rotor_radps[..n].iter())
        .chain((d.pos_ned_m - p.velocity_ned_mps).iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let (roll_rad, pitch_rad, yaw_rad) = attitude.euler_angles();
    Ok(Trim {
        velocity_ned_mps: p.velocity_ned_mps,
        attitude,
        roll_rad,
        pitch_rad,
        yaw_rad,
        thrust_n: rotors.iter().map(|w| a.rotor.kt * w * w).collect(),
        rotor_radps: rotors,
        residual,
        iterations,
    })
}
