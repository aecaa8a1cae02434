//! The plant's continuous state: rigid body (position NED, velocity in body axes, attitude
//! quaternion body→NED, body rates) plus one speed state per rotor.

use airframe::MAX_ROTORS;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Continuous state. The same type holds its time derivative (the quaternion's derivative is
/// a quaternion), which keeps the integrators generic and allocation-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub pos_ned_m: Vector3<f64>,
    /// Velocity of the CG relative to the ground, in body FRD axes.
    pub vel_body_mps: Vector3<f64>,
    /// Body → NED attitude `[w, x, y, z]`; unit after every step, not inside RK4 stages.
    pub att: Quaternion<f64>,
    pub rate_body_radps: Vector3<f64>,
    /// Rotor speeds in physical order M1..Mn (rad/s, ≥ 0); unused slots stay 0.
    pub rotor_radps: [f64; MAX_ROTORS],
}

impl State {
    /// At rest, level, facing north, at `pos_ned_m`, rotors stopped.
    pub fn at_rest(pos_ned_m: Vector3<f64>) -> Self {
        State {
            pos_ned_m,
            vel_body_mps: Vector3::zeros(),
            att: Quaternion::identity(),
            rate_body_radps: Vector3::zeros(),
            rotor_radps: [0.0; MAX_ROTORS],
        }
    }

    /// All components zero (the additive identity, for accumulating derivatives).
    #[inline]
    pub fn zero() -> Self {
        State {
            att: Quaternion::new(0.0, 0.0, 0.0, 0.0),
            ..State::at_rest(Vector3::zeros())
        }
    }

    /// The attitude as a unit quaternion (normalizing a stage value).
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(self.att)
    }

    /// Velocity in NED.
    pub fn vel_ned_mps(&self) -> Vector3<f64> {
        self.attitude() * self.vel_body_mps
    }

    /// Put the quaternion back on the unit sphere (after each integration step).
    pub fn renormalize(&mut self) {
        let n = self.att.norm();
        if n > 0.0 && n.is_finite() {
            self.att /= n;
        }
    }

    /// `self + h·d`, component-wise.
    pub fn axpy(&self, h: f64, d: &State) -> State {
        let mut out = *self;
        out.add_scaled(h, d);
        out
    }

    /// `self = x + h·d`, written in one pass (an RK stage without copying `x` first).
    #[inline]
    pub fn set_axpy(&mut self, x: &State, h: f64, d: &State) {
        for ((r, xr), dr) in self
            .rotor_radps
            .iter_mut()
            .zip(x.rotor_radps.iter())
            .zip(d.rotor_radps.iter())
        {
            *r = xr + h * dr;
        }
        self.pos_ned_m = x.pos_ned_m + d.pos_ned_m * h;
        self.vel_body_mps = x.vel_body_mps + d.vel_body_mps * h;
        self.att = x.att + d.att * h;
        self.rate_body_radps = x.rate_body_radps + d.rate_body_radps * h;
    }

    /// `self += h·d` in place (the integrators' inner operation: no copies).
    #[inline]
    pub fn add_scaled(&mut self, h: f64, d: &State) {
        for (r, dr) in self.rotor_radps.iter_mut().zip(d.rotor_radps.iter()) {
            *r += h * dr;
        }
        self.pos_ned_m += d.pos_ned_m * h;
        self.vel_body_mps += d.vel_body_mps * h;
        self.att += d.att * h;
        self.rate_body_radps += d.rate_body_radps * h;
    }

    /// Every component in a fixed order, for error norms.
    pub fn components(&self) -> [f64; 13 + MAX_ROTORS] {
        let mut c = [0.0; 13 + MAX_ROTORS];
        c[0..3].copy_from_slice(self.pos_ned_m.as_slice());
        c[3..6].copy_from_slice(self.vel_body_mps.as_slice());
        c[6..10].copy_from_slice(&[self.att.w, self.att.i, self.att.j, self.att.k]);
        c[10..13].copy_from_slice(self.rate_body_radps.as_slice());
        c[13..].copy_from_slice(&self.rotor_radps);
        c
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        // A NaN or infinity anywhere makes the sum non-finite (an overflow to ∞ of finite
        // values is impossible at these magnitudes).
        let sum = self.pos_ned_m.sum()
            + self.vel_body_mps.sum()
            + self.att.coords.sum()
            + self.rate_body_radps.sum()
            + self.rotor_radps.iter().sum::<f64>();
        sum.is_finite()
    }
}
