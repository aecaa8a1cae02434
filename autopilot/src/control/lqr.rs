//! A full-state feedback law near hover: the LQR gain the workbench designs
//! (`quadsitl analyze lqr --out`), flown from the estimate straight to rotor speeds, in place
//! of the whole cascade (position P, velocity PID, attitude P, rate PID and allocation).
//!
//! The state is the workbench's 12: position and velocity error, the attitude error δθ (a
//! rotation vector in body axes, q = q_ref ⊗ exp(δθ/2)) and the body rates, each a deviation
//! from the hover the gain was designed at. Hover is the same at every heading, so the
//! position and velocity errors are turned into the reference heading's frame and the
//! attitude is measured from the level attitude at that heading: one gain, designed at yaw 0,
//! flies every heading. u = ω_trim − K·x, rotor speeds in rad/s.
//!
//! Two things keep the linear law where it was designed: the position error it sees is
//! limited (a 10 m step becomes a steady pull toward the target, as the cascade's
//! MPC_XY_VEL_MAX does), and a slow integrator on the position error takes up what the model
//! got wrong (the air's density at altitude, the battery's sag, a steady wind), which a pure
//! state feedback would leave as an offset.

use airframe::MAX_ROTORS;
use nalgebra::{SMatrix, UnitQuaternion, Vector3};

use super::setpoint::TrajectorySetpoint;

/// The rigid-body state size.
pub const LQR_STATES: usize = 12;

/// The limits on the position error the law sees, m: horizontal (norm) and vertical.
const MAX_ERROR_XY_M: f64 = 3.0;
const MAX_ERROR_Z_M: f64 = 1.0;
/// The integrator's gain, per second (well below the law's slowest closed-loop pole), and the
/// largest offset it may build, m.
const INTEGRATOR_PER_S: f64 = 0.5;
const MAX_INTEGRAL_M: f64 = 10.0;
/// Below this speed against the setpoint's, m/s, a vehicle off a setpoint that has not moved
/// for `STEADY_S` is held off it.
const STILL_MPS: f64 = 0.5;
const STEADY_S: f64 = 2.0;

/// A designed gain with the hover it is for.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrGain {
    /// Rows: rotors M1..Mn (rows past the airframe's rotors zero); columns: the 12 states.
    pub k: SMatrix<f64, MAX_ROTORS, LQR_STATES>,
    /// Each rotor's hover speed, rad/s.
    pub trim_rotor_radps: [f64; MAX_ROTORS],
    /// Rotors in use.
    pub rotor_count: usize,
}

/// The law and its state: the reference heading and the integrator.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrLaw {
    gain: LqrGain,
    integral_ned_m: Vector3<f64>,
    yaw_ref_rad: Option<f64>,
    /// The position setpoint last seen, and for how long it has not moved, s.
    last_sp_ned_m: Vector3<f64>,
    sp_steady_s: f64,
}

/// What the estimator gives the law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrInput<'a> {
    /// Position, NED m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity, NED m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Attitude, body to NED.
    pub attitude: &'a UnitQuaternion<f64>,
    /// Body rates, rad/s FRD.
    pub rate_body_radps: Vector3<f64>,
}

impl LqrLaw {
    /// The law for `gain`, integrator empty.
    pub fn new(gain: LqrGain) -> Self {
        Self {
            gain,
            integral_ned_m: Vector3::zeros(),
            yaw_ref_rad: None,
            last_sp_ned_m: Vector3::repeat(f64::NAN),
            sp_steady_s: 0.0,
        }
    }

    /// The gain flown.
    pub fn gain(&self) -> &LqrGain {
        &self.gain
    }

    /// Empty the integrator and forget the heading (disarmed, or the cascade took over).
    pub fn reset(&mut self) {
        self.integral_ned_m = Vector3::zeros();
        self.yaw_ref_rad = None;
        self.last_sp_ned_m = Vector3::repeat(f64::NAN);
        self.sp_steady_s = 0.0;
    }

    /// One step toward `sp` from the estimate `x`, `dt_s` since the last; the rotor speed
    /// commands, rad/s (M1..Mn, the rest 0). Unused setpoint components (NaN) hold: a
    /// position axis without a position holds its velocity setpoint (or stops), a heading
    /// without one keeps the heading the law last flew (or the present one).
    pub fn update(
        &mut self,
        x: &LqrInput,
        sp: &TrajectorySetpoint,
        dt_s: f64,
    ) -> [f64; MAX_ROTORS] {
        let yaw_now = x.attitude.euler_angles().2;
        let yaw_ref = if sp.yaw_rad.is_finite() {
            sp.yaw_rad
        } else {
            *self.yaw_ref_rad.get_or_insert(yaw_now)
        };
        self.yaw_ref_rad = Some(yaw_ref);
        let heading = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_ref);

        let mut pos_err = Vector3::zeros();
        let mut vel_ref = Vector3::zeros();
        for i in 0..3 {
            if sp.pos_ned_m[i].is_finite() {
                pos_err[i] = x.pos_ned_m[i] - sp.pos_ned_m[i];
            }
            if sp.vel_ned_mps[i].is_finite() {
                vel_ref[i] = sp.vel_ned_mps[i];
            }
        }
        let xy = pos_err.xy();
        let xy = xy * (MAX_ERROR_XY_M / xy.norm().max(MAX_ERROR_XY_M));
        let limited = Vector3::new(xy.x, xy.y, pos_err.z.clamp(-MAX_ERROR_Z_M, MAX_ERROR_Z_M));
        // The integrator learns near the setpoint, or where the vehicle stands off a
        // setpoint that has not moved for a while (held away by a wind): on the way to a new
        // one, the error would charge it for a distance still to fly and hand it back as
        // overshoot.
        let dt = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            0.0
        };
        let sp_now = sp.pos_ned_m.map(|v| if v.is_finite() { v } else { 0.0 });
        if sp_now == self.last_sp_ned_m {
            self.sp_steady_s += dt;
        } else {
            self.sp_steady_s = 0.0;
            self.last_sp_ned_m = sp_now;
        }
        let still = (x.vel_ned_mps - vel_ref).norm() < STILL_MPS && self.sp_steady_s > STEADY_S;
        let learns = pos_err == limited || still;
        let integrand = pos_err.map(|e| e.clamp(-MAX_INTEGRAL_M, MAX_INTEGRAL_M));
        if learns && dt > 0.0 && integrand.iter().all(|v| v.is_finite()) {
            self.integral_ned_m = (self.integral_ned_m + integrand * (INTEGRATOR_PER_S * dt))
                .map(|v| v.clamp(-MAX_INTEGRAL_M, MAX_INTEGRAL_M));
        }
        let pos = heading.inverse_transform_vector(&(limited + self.integral_ned_m));
        let vel = heading.inverse_transform_vector(&(x.vel_ned_mps - vel_ref));
        let dtheta = (heading.inverse() * x.attitude).scaled_axis();
        let state = SMatrix::<f64, LQR_STATES, 1>::from_iterator(
            pos.iter()
                .chain(vel.iter())
                .chain(dtheta.iter())
                .chain(x.rate_body_radps.iter())
                .copied(),
        );
        let du = self.gain.k * state;
        let mut out = [0.0; MAX_ROTORS];
        for (i, o) in out.iter_mut().enumerate().take(self.gain.rotor_count) {
            let w = self.gain.trim_rotor_radps[i] - du[i];
            // A non-finite estimate commands the hover rather than a NaN.
            *o = if w.is_finite() {
                w.max(0.0)
            } else {
                self.gain.trim_rotor_radps[i]
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> LqrLaw {
        let mut k = SMatrix::<f64, MAX_ROTORS, LQR_STATES>::zeros();
        // Rotor 0 answers the north position error, rotor 1 the heading error.
        k[(0, 0)] = 100.0;
        k[(1, 8)] = 50.0;
        LqrLaw::new(LqrGain {
            k,
            trim_rotor_radps: [1000.0; MAX_ROTORS],
            rotor_count: 4,
        })
    }

    fn at(pos: Vector3<f64>, yaw: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
        (pos, UnitQuaternion::from_euler_angles(0.0, 0.0, yaw))
    }

    #[test]
    fn on_the_setpoint_it_commands_the_trim() {
        let mut l = law();
        let (pos, q) = at(Vector3::new(1.0, 2.0, -3.0), 0.7);
        let x = LqrInput {
            pos_ned_m: pos,
            vel_ned_mps: Vector3::zeros(),
            attitude: &q,
            rate_body_radps: Vector3::zeros(),
        };
        let sp = TrajectorySetpoint::position(pos, 0.7);
        let u = l.update(&x, &sp, 0.004);
        for (i, w) in u.iter().enumerate() {
            let want = if i < 4 { 1000.0 } else { 0.0 };
            assert!((w - want).abs() < 1e-9, "{u:?}");
        }
    }

    #[test]
    fn errors_are_seen_in_the_heading_frame_and_limited() {
        let mut l = law();
        // 10 m east of the target, facing east: in the heading frame that is 10 m ahead,
        // seen as 1.5 m.
        let (pos, q) = at(Vector3::new(0.0, 10.0, 0.0), std::f64::consts::FRAC_PI_2);
        let x = LqrInput {
            pos_ned_m: pos,
            vel_ned_mps: Vector3::zeros(),
            attitude: &q,
            rate_body_radps: Vector3::zeros(),
        };
        let sp = TrajectorySetpoint::position(Vector3::zeros(), std::f64::consts::FRAC_PI_2);
        let u = l.update(&x, &sp, 0.0);
        assert!(
            (u[0] - (1000.0 - 100.0 * MAX_ERROR_XY_M)).abs() < 1e-9,
            "{u:?}"
        );
        // Heading 0.1 rad right of the setpoint: a positive δθ_z.
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1);
        let x = LqrInput {
            pos_ned_m: Vector3::zeros(),
            vel_ned_mps: Vector3::zeros(),
            attitude: &q,
            rate_body_radps: Vector3::zeros(),
        };
        let u = l.update(
            &x,
            &TrajectorySetpoint::position(Vector3::zeros(), 0.0),
            0.0,
        );
        assert!((u[1] - (1000.0 - 50.0 * 0.1)).abs() < 1e-9, "{u:?}");
    }

    #[test]
    fn the_integrator_takes_up_a_steady_offset_and_is_bounded() {
        let mut l = law();
        let (pos, q) = at(Vector3::new(0.5, 0.0, 0.0), 0.0);
        let x = LqrInput {
            pos_ned_m: pos,
            vel_ned_mps: Vector3::zeros(),
            attitude: &q,
            rate_body_radps: Vector3::zeros(),
        };
        let sp = TrajectorySetpoint::position(Vector3::zeros(), 0.0);
        let first = l.update(&x, &sp, 0.0)[0];
        let mut later = first;
        for _ in 0..100_000 {
            later = l.update(&x, &sp, 0.004)[0];
        }
        assert!(later < first, "{first} → {later}");
        assert!((later - (1000.0 - 100.0 * (0.5 + MAX_INTEGRAL_M)).max(0.0)).abs() < 1e-6);
        l.reset();
        assert!((l.update(&x, &sp, 0.0)[0] - first).abs() < 1e-9);
    }
}
