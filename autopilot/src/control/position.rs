//! The position and velocity loops, after PX4's `PositionControl`: position P → velocity
//! setpoint (+ feed-forward, limited) → velocity PID (+ acceleration feed-forward) →
//! acceleration setpoint → tilt- and thrust-limited thrust vector → attitude setpoint.
//!
//! Anti-windup: the vertical integrator holds while the collective sits at a thrust limit
//! in the error's direction; the horizontal one tracks the acceleration the limited thrust
//! actually produces (Rundqwist 1990, PX4's gain 2/P).

use airframe::frames::GRAVITY_MPS2;
use nalgebra::{Vector2, Vector3};

use super::derivative::FilteredDerivative;
use super::params::ControlParams;
use super::setpoint::{AttitudeSetpoint, TrajectorySetpoint};
use super::thrust::{attitude_from_body_z, constrain_xy, thrust_from_acceleration};

/// Gains and limits in the units the loop computes in.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Gains {
    pos_p: Vector3<f64>,
    vel_p: Vector3<f64>,
    vel_i: Vector3<f64>,
    vel_d: Vector3<f64>,
    veld_cutoff_hz: f64,
    vel_xy_max: f64,
    vel_up_max: f64,
    vel_down_max: f64,
    acc_xy_max: f64,
    tilt_max_rad: f64,
    thr_hover: f64,
    thr_min: f64,
    thr_max: f64,
    thr_xy_margin: f64,
}

/// The position/velocity controller.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionController {
    gains: Gains,
    vel_int: Vector3<f64>,
    vel_dot: FilteredDerivative,
}

impl PositionController {
    /// A controller with `params`' gains and empty integrators.
    pub fn new(params: &ControlParams) -> Self {
        Self {
            gains: gains(params),
            vel_int: Vector3::zeros(),
            vel_dot: FilteredDerivative::default(),
        }
    }

    /// Take new gains and limits, keeping the integrators.
    pub fn set_params(&mut self, params: &ControlParams) {
        self.gains = gains(params);
    }

    /// One step from the estimated position (NED m), velocity (NED m/s) and heading (rad; the
    /// heading kept when the setpoint's yaw is NaN), `dt_s` after the last step.
    pub fn update(
        &mut self,
        pos_ned_m: Vector3<f64>,
        vel_ned_mps: Vector3<f64>,
        yaw_rad: f64,
        setpoint: &TrajectorySetpoint,
        dt_s: f64,
    ) -> AttitudeSetpoint {
        let g = self.gains;
        let vel_dot = self.vel_dot.update(vel_ned_mps, dt_s, g.veld_cutoff_hz);
        let vel_sp = self.velocity_setpoint(&pos_ned_m, setpoint);

        // Velocity PID where there is a velocity setpoint, plus the acceleration feed-forward.
        self.vel_int.z = self.vel_int.z.clamp(-GRAVITY_MPS2, GRAVITY_MPS2);
        let mut vel_error = vel_sp - vel_ned_mps;
        let mut acc_sp = Vector3::zeros();
        for i in 0..3 {
            let ff = finite_or_zero(setpoint.acc_ned_mps2[i]);
            acc_sp[i] = if vel_sp[i].is_finite() {
                ff + g.vel_p[i] * vel_error[i] + self.vel_int[i] - g.vel_d[i] * vel_dot[i]
            } else {
                ff
            };
        }
        let acc_xy = Vector2::new(acc_sp.x, acc_sp.y);
        let acc_xy_limited = constrain_xy(&acc_xy, &Vector2::zeros(), g.acc_xy_max);
        acc_sp.x = acc_xy_limited.x;
        acc_sp.y = acc_xy_limited.y;

        let mut thr = thrust_from_acceleration(&acc_sp, g.thr_hover, g.tilt_max_rad, g.thr_min);
        // Vertical anti-windup: no integrating further into a collective limit.
        if (-thr.z <= g.thr_min && vel_error.z >= 0.0)
            || (-thr.z >= g.thr_max && vel_error.z <= 0.0)
        {
            vel_error.z = 0.0;
        }
        saturate_thrust(&mut thr, g.thr_max, g.thr_xy_margin);

        // Horizontal tracking anti-windup against what the limited thrust produces (the
        // acceleration limit included: acc_xy is the unlimited request).
        let produced = Vector2::new(thr.x, thr.y) * (GRAVITY_MPS2 / g.thr_hover);
        let achieved = if acc_xy.norm_squared() > produced.norm_squared() {
            produced
        } else {
            acc_xy
        };
        let arw = if g.vel_p.x > 0.0 {
            2.0 / g.vel_p.x
        } else {
            0.0
        };
        vel_error.x -= arw * (acc_xy.x - achieved.x);
        vel_error.y -= arw * (acc_xy.y - achieved.y);
        if dt_s.is_finite() && dt_s > 0.0 {
            let next = self.vel_int + vel_error.map(finite_or_zero).component_mul(&g.vel_i) * dt_s;
            if next.iter().all(|v| v.is_finite()) {
                self.vel_int = next;
            }
        }

        if !thr.iter().all(|v| v.is_finite()) {
            // Only non-finite measurements get here: ask for level hover thrust.
            thr = Vector3::new(0.0, 0.0, -g.thr_hover);
        }
        let yaw_sp = if setpoint.yaw_rad.is_finite() {
            setpoint.yaw_rad
        } else {
            finite_or_zero(yaw_rad)
        };
        AttitudeSetpoint {
            q_sp: attitude_from_body_z(&-thr, yaw_sp),
            thrust_norm: thr.norm(),
            yaw_rate_ff_radps: finite_or_zero(setpoint.yaw_rate_radps),
        }
    }

    /// Position P plus velocity feed-forward, limited; NaN where neither is given and there
    /// is an acceleration setpoint, 0 (hold still) where nothing at all is given.
    fn velocity_setpoint(&self, pos_ned_m: &Vector3<f64>, sp: &TrajectorySetpoint) -> Vector3<f64> {
        let g = &self.gains;
        let from_pos = (sp.pos_ned_m - pos_ned_m).component_mul(&g.pos_p);
        let mut vel_sp = Vector3::zeros();
        for i in 0..3 {
            vel_sp[i] = match (sp.vel_ned_mps[i].is_finite(), from_pos[i].is_finite()) {
                (true, true) => sp.vel_ned_mps[i] + from_pos[i],
                (true, false) => sp.vel_ned_mps[i],
                (false, true) => from_pos[i],
                // PX4 would refuse the setpoint; holding still keeps the loop defined.
                (false, false) if !sp.acc_ned_mps2[i].is_finite() => 0.0,
                (false, false) => f64::NAN,
            };
        }
        if vel_sp.x.is_finite() && vel_sp.y.is_finite() {
            // The position's share has priority over the feed-forward within the limit.
            let p = Vector2::new(finite_or_zero(from_pos.x), finite_or_zero(from_pos.y));
            let v = constrain_xy(&p, &(Vector2::new(vel_sp.x, vel_sp.y) - p), g.vel_xy_max);
            vel_sp.x = v.x;
            vel_sp.y = v.y;
        } else {
            vel_sp.x = vel_sp.x.clamp(-g.vel_xy_max, g.vel_xy_max);
            vel_sp.y = vel_sp.y.clamp(-g.vel_xy_max, g.vel_xy_max);
        }
        vel_sp.z = vel_sp.z.clamp(-g.vel_up_max, g.vel_down_max);
        vel_sp
    }

    /// The velocity integrator, m/s².
    pub fn integral(&self) -> Vector3<f64> {
        self.vel_int
    }

    /// Empty the integrators and forget the derivative history.
    pub fn reset(&mut self) {
        self.vel_int = Vector3::zeros();
        self.vel_dot.reset();
    }
}

/// Vertical first within `thr_max`, keeping `xy_margin` for horizontal control; horizontal
/// gets what is left (PX4's order).
fn saturate_thrust(thr: &mut Vector3<f64>, thr_max: f64, xy_margin: f64) {
    let xy = Vector2::new(thr.x, thr.y);
    let xy_norm = xy.norm();
    let max2 = thr_max * thr_max;
    let reserved = xy_norm.min(xy_margin);
    thr.z = thr.z.max(-(max2 - reserved * reserved).max(0.0).sqrt());
    let xy_max = (max2 - thr.z * thr.z).max(0.0).sqrt();
    if xy_norm > xy_max {
        let cut = xy * (xy_max / xy_norm);
        thr.x = cut.x;
        thr.y = cut.y;
    }
}

fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

fn gains(p: &ControlParams) -> Gains {
    Gains {
        pos_p: Vector3::new(p.mpc_xy_p, p.mpc_xy_p, p.mpc_z_p),
        vel_p: Vector3::new(p.mpc_xy_vel_p_acc, p.mpc_xy_vel_p_acc, p.mpc_z_vel_p_acc),
        vel_i: Vector3::new(p.mpc_xy_vel_i_acc, p.mpc_xy_vel_i_acc, p.mpc_z_vel_i_acc),
        vel_d: Vector3::new(p.mpc_xy_vel_d_acc, p.mpc_xy_vel_d_acc, p.mpc_z_vel_d_acc),
        veld_cutoff_hz: p.mpc_veld_lp,
        vel_xy_max: p.mpc_xy_vel_max,
        vel_up_max: p.mpc_z_vel_max_up,
        vel_down_max: p.mpc_z_vel_max_dn,
        acc_xy_max: p.mpc_acc_hor_max,
        tilt_max_rad: p.tilt_max_rad(),
        thr_hover: p.mpc_thr_hover,
        thr_min: p.mpc_thr_min,
        thr_max: p.mpc_thr_max,
        thr_xy_margin: p.mpc_thr_xy_marg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    const DT: f64 = 0.02;

    fn tilt_deg(q: &UnitQuaternion<f64>) -> f64 {
        (q * Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees()
    }

    fn step(
        c: &mut PositionController,
        pos: Vector3<f64>,
        sp: &TrajectorySetpoint,
    ) -> AttitudeSetpoint {
        c.update(pos, Vector3::zeros(), 0.0, sp, DT)
    }

    #[test]
    fn at_the_setpoint_it_hovers_level_facing_the_yaw() {
        let p = ControlParams::default();
        let mut c = PositionController::new(&p);
        let at = Vector3::new(3.0, -2.0, -10.0);
        let out = step(&mut c, at, &TrajectorySetpoint::position(at, 1.2));
        assert!((out.thrust_norm - p.mpc_thr_hover).abs() < 1e-12);
        let (roll, pitch, yaw) = out.q_sp.euler_angles();
        assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12 && (yaw - 1.2).abs() < 1e-12);
        assert_eq!(out.yaw_rate_ff_radps, 0.0);
    }

    #[test]
    fn signs_north_east_up() {
        let mut c = PositionController::new(&ControlParams::default());
        let north = step(
            &mut c,
            Vector3::zeros(),
            &TrajectorySetpoint::position(Vector3::x(), 0.0),
        );
        let (_, pitch, _) = north.q_sp.euler_angles();
        assert!(pitch < 0.0, "nose down to go north");
        let east = step(
            &mut c,
            Vector3::zeros(),
            &TrajectorySetpoint::position(Vector3::y(), 0.0),
        );
        assert!(east.q_sp.euler_angles().0 > 0.0, "roll right to go east");
        let up = step(
            &mut c,
            Vector3::zeros(),
            &TrajectorySetpoint::position(-Vector3::z(), 0.0),
        );
        assert!(up.thrust_norm > 0.22);
        // Facing east (yaw-aligned frame), going north is a roll to the left.
        let mut c = PositionController::new(&ControlParams::default());
        let sp = TrajectorySetpoint::position(Vector3::x(), std::f64::consts::FRAC_PI_2);
        let (roll, pitch, _) = step(&mut c, Vector3::zeros(), &sp).q_sp.euler_angles();
        assert!(roll < 0.0 && pitch.abs() < 1e-9, "{roll} {pitch}");
    }

    #[test]
    fn velocity_tilt_and_thrust_limits_hold() {
        let p = ControlParams::default();
        let c = PositionController::new(&p);
        let far = TrajectorySetpoint::position(Vector3::new(1e3, 1e3, 1e3), 0.0);
        let v = c.velocity_setpoint(&Vector3::zeros(), &far);
        assert!((v.xy().norm() - p.mpc_xy_vel_max).abs() < 1e-9 && v.z == p.mpc_z_vel_max_dn);
        let up = TrajectorySetpoint::position(Vector3::new(0.0, 0.0, -1e3), 0.0);
        assert_eq!(
            c.velocity_setpoint(&Vector3::zeros(), &up).z,
            -p.mpc_z_vel_max_up
        );

        let mut c = PositionController::new(&p);
        let out = step(&mut c, Vector3::zeros(), &far);
        assert!(tilt_deg(&out.q_sp) <= p.mpc_tiltmax_air + 1e-9);
        assert!(out.thrust_norm >= p.mpc_thr_min - 1e-12);
        // Accelerating north as hard as allowed, while climbing as hard as allowed.
        let sp = TrajectorySetpoint {
            acc_ned_mps2: Vector3::new(100.0, 0.0, -100.0),
            ..TrajectorySetpoint::default()
        };
        let out = step(&mut c, Vector3::zeros(), &sp);
        assert!(out.thrust_norm <= p.mpc_thr_max + 1e-12);
        assert!(tilt_deg(&out.q_sp) <= p.mpc_tiltmax_air + 1e-9);
        assert!(tilt_deg(&out.q_sp) > 1.0, "the xy margin keeps some tilt");
    }

    #[test]
    fn vertical_integrator_holds_at_a_thrust_limit() {
        let p = ControlParams::default();
        let mut c = PositionController::new(&p);
        // Far below the setpoint at minimum thrust: falling is what it wants, no windup.
        let sp = TrajectorySetpoint {
            vel_ned_mps: Vector3::new(0.0, 0.0, 1.5),
            acc_ned_mps2: Vector3::new(0.0, 0.0, 50.0),
            ..TrajectorySetpoint::default()
        };
        for _ in 0..500 {
            let out = c.update(Vector3::zeros(), Vector3::zeros(), 0.0, &sp, DT);
            assert!((out.thrust_norm - p.mpc_thr_min).abs() < 1e-12);
        }
        assert_eq!(c.integral().z, 0.0);
    }

    #[test]
    fn horizontal_integrator_stays_bounded_under_saturation() {
        let p = ControlParams::default();
        let mut c = PositionController::new(&p);
        let far = TrajectorySetpoint::position(Vector3::new(500.0, 0.0, 0.0), 0.0);
        for _ in 0..1500 {
            step(&mut c, Vector3::zeros(), &far);
        }
        // Without anti-windup 30 s at 12 m/s error would wind to 0.4·12·30 = 144 m/s². The
        // tracking term instead settles it where e − (2/P)·(P·e + I − a_max) = 0, i.e.
        // I = a_max − P·e/2 = 5 − 1.8·12/2 = −5.8 m/s²: pulling the request back toward
        // what the limits let through.
        let expect = p.mpc_acc_hor_max - p.mpc_xy_vel_p_acc * p.mpc_xy_vel_max / 2.0;
        assert!((c.integral().x - expect).abs() < 1e-3, "{}", c.integral());
    }

    #[test]
    fn nan_components_select_the_control_mode() {
        let mut c = PositionController::new(&ControlParams::default());
        // Velocity only: 2 m/s north while at rest tilts north.
        let sp = TrajectorySetpoint {
            vel_ned_mps: Vector3::new(2.0, 0.0, 0.0),
            ..TrajectorySetpoint::default()
        };
        let out = c.update(Vector3::new(9.0, 9.0, -9.0), Vector3::zeros(), 0.7, &sp, DT);
        let (_, _, yaw) = out.q_sp.euler_angles();
        assert!(
            (out.q_sp * Vector3::z()).x < 0.0,
            "body z leans south: thrust north"
        );
        assert!((yaw - 0.7).abs() < 1e-12, "NaN yaw keeps the heading");
        // Nothing given at all, or garbage measured: finite and level-ish.
        let mut c = PositionController::new(&ControlParams::default());
        let out = c.update(
            Vector3::zeros(),
            Vector3::zeros(),
            0.0,
            &TrajectorySetpoint::default(),
            DT,
        );
        assert!(tilt_deg(&out.q_sp) < 1e-9 && out.thrust_norm.is_finite());
        let nan = Vector3::repeat(f64::NAN);
        let out = c.update(
            nan,
            nan,
            f64::NAN,
            &TrajectorySetpoint::position(Vector3::zeros(), 0.0),
            DT,
        );
        assert!(out.thrust_norm.is_finite() && out.q_sp.coords.iter().all(|v| v.is_finite()));
        assert!(c.integral().iter().all(|v| v.is_finite()));
    }
}
