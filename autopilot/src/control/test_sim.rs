//! A small rigid-body multirotor for the closed-loop tuning tests (test-only: the autopilot
//! may not depend on `sim-plant`, and the lead's closed-loop tests fly that real plant).
//!
//! The same core physics as the plant, simplified: first-order motor lag, thrust kT·ω² and
//! reaction torque kQ·ω² per rotor, rotor angular momentum (gyroscopic and spin-up torques —
//! the spin-up torque dominates a small quad's fast yaw response), linear drag and rotor
//! drag (the larger share of a small quad's drag, which the velocity loop feeds forward),
//! gravity; semi-implicit Euler at 1 kHz. No ground, wind, battery or sensor models.

use airframe::frames::GRAVITY_MPS2;
use airframe::{Airframe, MAX_CHANNELS, MAX_ROTORS, omega_from_command};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Physics step, s (the plant's default rate).
const SUBSTEP_S: f64 = 0.001;

/// Vehicle state in NED / body FRD.
pub struct TestSim {
    af: Airframe,
    inertia_inv: Matrix3<f64>,
    /// Attitude, body→NED.
    pub q: UnitQuaternion<f64>,
    /// Body rates, rad/s.
    pub rate_radps: Vector3<f64>,
    /// Position, NED m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity, NED m/s.
    pub vel_ned_mps: Vector3<f64>,
    rotor_radps: [f64; MAX_ROTORS],
}

impl TestSim {
    /// Level at `pos_ned_m` with every rotor at hover speed.
    pub fn hovering(af: &Airframe, pos_ned_m: Vector3<f64>) -> Self {
        let mut rotor_radps = [0.0; MAX_ROTORS];
        for w in rotor_radps.iter_mut().take(af.rotor_count()) {
            *w = af.hover_omega_radps();
        }
        Self {
            af: af.clone(),
            inertia_inv: af
                .inertia_kgm2
                .try_inverse()
                .expect("inertia is invertible"),
            q: UnitQuaternion::identity(),
            rate_radps: Vector3::zeros(),
            pos_ned_m,
            vel_ned_mps: Vector3::zeros(),
            rotor_radps,
        }
    }

    /// Hold `controls` (by HIL channel) for `dt_s`.
    pub fn advance(&mut self, controls: &[f64; MAX_CHANNELS], dt_s: f64) {
        let steps = (dt_s / SUBSTEP_S).round().max(1.0) as usize;
        for _ in 0..steps {
            self.substep(controls, dt_s / steps as f64);
        }
    }

    fn substep(&mut self, controls: &[f64; MAX_CHANNELS], h: f64) {
        let spec = self.af.rotor;
        let mut force_z = 0.0;
        let mut torque = Vector3::zeros();
        let (mut h_rotor, mut h_rotor_dot, mut omega_sum) = (0.0, 0.0, 0.0);
        for (i, rotor) in self.af.rotors.iter().enumerate() {
            let cmd = omega_from_command(
                controls[rotor.channel],
                true,
                spec.omega_min_radps,
                spec.omega_max_radps,
            );
            let w = self.rotor_radps[i];
            let w_dot = (cmd - w) / spec.tau_motor_s;
            let thrust = spec.kt * w * w;
            let s = rotor.spin.momentum_sign();
            force_z -= thrust;
            torque.x -= rotor.position_m.y * thrust;
            torque.y += rotor.position_m.x * thrust;
            torque.z -= s * spec.kq * w * w;
            h_rotor += s * spec.jr_kgm2 * w;
            h_rotor_dot += s * spec.jr_kgm2 * w_dot;
            omega_sum += w;
            self.rotor_radps[i] = w + w_dot * h;
        }
        let w = self.rate_radps;
        let h_vec = Vector3::new(0.0, 0.0, h_rotor);
        let net = torque
            - w.cross(&(self.af.inertia_kgm2 * w + h_vec))
            - Vector3::new(0.0, 0.0, h_rotor_dot);
        self.rate_radps += self.inertia_inv * net * h;
        self.q *= UnitQuaternion::from_scaled_axis(self.rate_radps * h);

        let v_body = self.q.inverse_transform_vector(&self.vel_ned_mps);
        let mut f_body = Vector3::new(0.0, 0.0, force_z) - v_body * self.af.linear_drag_n_per_mps;
        if self.af.effects.rotor_drag {
            // −c·Σω·v across the rotor discs, as the plant has it.
            let c = spec.rotor_drag_ns_per_m_rad * omega_sum;
            f_body.x -= c * v_body.x;
            f_body.y -= c * v_body.y;
        }
        let acc = self.q * f_body / self.af.mass_kg + Vector3::new(0.0, 0.0, GRAVITY_MPS2);
        self.vel_ned_mps += acc * h;
        self.pos_ned_m += self.vel_ned_mps * h;
    }
}
