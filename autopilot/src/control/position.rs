//! The position and velocity loops, after PX4's `PositionControl`: position P → velocity
//! setpoint (+ feed-forward, limited) → velocity PID (+ acceleration and drag feed-forward)
//! → acceleration setpoint → tilt- and thrust-limited thrust vector → attitude setpoint.
//!
//! Three departures from PX4, each for tracking: the drag feed-forward (MPC_XY_VEL_FF)
//! holds a speed without the integrator; the D term acts on the error against the
//! acceleration feed-forward, not on the measurement alone; and the integrator learns the
//! departure from a reference model of the loop, not the raw error, so a step's transient
//! does not wind it up.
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
    vel_ff_xy: f64,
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
    /// The reference model's velocity, NED m/s (NaN: the axis is not velocity-controlled).
    vel_ref: Vector3<f64>,
    vel_dot: FilteredDerivative,
    /// The wind fed forward on the last step, NED m/s (zero: none), and whether it was known.
    wind_ff: Vector2<f64>,
    wind_known: bool,
}

impl PositionController {
    /// A controller with `params`' gains and empty integrators.
    pub fn new(params: &ControlParams) -> Self {
        Self {
            gains: gains(params),
            vel_int: Vector3::zeros(),
            vel_ref: Vector3::repeat(f64::NAN),
            vel_dot: FilteredDerivative::default(),
            wind_ff: Vector2::zeros(),
            wind_known: false,
        }
    }

    /// Take new gains and limits, keeping the integrators.
    pub fn set_params(&mut self, params: &ControlParams) {
        self.gains = gains(params);
    }

    /// One step from the estimated position (NED m), velocity (NED m/s) and heading (rad; the
    /// heading kept when the setpoint's yaw is NaN), `dt_s` after the last step, the wind
    /// unknown.
    pub fn update(
        &mut self,
        pos_ned_m: Vector3<f64>,
        vel_ned_mps: Vector3<f64>,
        yaw_rad: f64,
        setpoint: &TrajectorySetpoint,
        dt_s: f64,
    ) -> AttitudeSetpoint {
        self.update_in_wind(pos_ned_m, vel_ned_mps, yaw_rad, None, setpoint, dt_s)
    }

    /// As [`update`](Self::update), with the estimated wind if it is known (north and east,
    /// m/s, toward): the drag feed-forward then works on the airspeed the setpoint asks for,
    /// so a gust the estimator sees is answered before it has moved the vehicle, and the
    /// integrator keeps only what the drag model misses. When the wind becomes known or
    /// unknown, the integrator takes over or hands over its drag, so the command does not
    /// step.
    pub fn update_in_wind(
        &mut self,
        pos_ned_m: Vector3<f64>,
        vel_ned_mps: Vector3<f64>,
        yaw_rad: f64,
        wind_ne_mps: Option<&Vector2<f64>>,
        setpoint: &TrajectorySetpoint,
        dt_s: f64,
    ) -> AttitudeSetpoint {
        let wind = wind_ne_mps.copied().unwrap_or_else(Vector2::zeros);
        if wind_ne_mps.is_some() != self.wind_known {
            let handed = (wind - self.wind_ff) * self.gains.vel_ff_xy;
            self.vel_int.x += handed.x;
            self.vel_int.y += handed.y;
            self.wind_known = wind_ne_mps.is_some();
        }
        self.wind_ff = wind;
        let g = self.gains;
        let vel_dot = self.vel_dot.update(vel_ned_mps, dt_s, g.veld_cutoff_hz);
        let vel_sp = self.velocity_setpoint(&pos_ned_m, setpoint);

        // Velocity PID where there is a velocity setpoint, plus the acceleration feed-forward.
        // D damps the error's rate, and the acceleration feed-forward is the setpoint's own
        // rate: on the measurement alone (PX4's form) D = 0.2 took 0.6 m/s² off every 3 m/s²
        // the trajectory planned. Without a feed-forward (a velocity step) it is the
        // measurement's rate: no kick.
        self.vel_int.z = self.vel_int.z.clamp(-GRAVITY_MPS2, GRAVITY_MPS2);
        let vel_error = vel_sp - vel_ned_mps;
        let mut acc_sp = Vector3::zeros();
        for i in 0..3 {
            let ff = finite_or_zero(setpoint.acc_ned_mps2[i]);
            acc_sp[i] = if vel_sp[i].is_finite() {
                ff + g.vel_p[i] * vel_error[i] + self.vel_int[i] + g.vel_d[i] * (ff - vel_dot[i])
            } else {
                ff
            };
        }
        // Drag feed-forward: the share that holds the velocity setpoint. It is not
        // acceleration, so MPC_ACC_HOR_MAX limits the rest (the tilt limit bounds the sum).
        let airspeed = |i: usize| {
            if vel_sp[i].is_finite() {
                vel_sp[i] - wind[i]
            } else {
                0.0
            }
        };
        let drag = Vector2::new(airspeed(0), airspeed(1)) * g.vel_ff_xy;
        let acc_xy = Vector2::new(acc_sp.x, acc_sp.y);
        let acc_xy_limited = constrain_xy(&acc_xy, &Vector2::zeros(), g.acc_xy_max) + drag;
        let acc_xy = acc_xy + drag;
        acc_sp.x = acc_xy_limited.x;
        acc_sp.y = acc_xy_limited.y;

        // The integrator's error, then its anti-windup.
        let mut int_error = self.reference_error(&vel_sp, &vel_ned_mps, setpoint, dt_s);
        let mut thr = thrust_from_acceleration(&acc_sp, g.thr_hover, g.tilt_max_rad, g.thr_min);
        // Vertical anti-windup: no integrating further into a collective limit.
        if (-thr.z <= g.thr_min && int_error.z >= 0.0)
            || (-thr.z >= g.thr_max && int_error.z <= 0.0)
        {
            int_error.z = 0.0;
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
        int_error.x -= arw * (acc_xy.x - achieved.x);
        int_error.y -= arw * (acc_xy.y - achieved.y);
        if dt_s.is_finite() && dt_s > 0.0 {
            let next = self.vel_int + int_error.map(finite_or_zero).component_mul(&g.vel_i) * dt_s;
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

    /// What the integrator learns from: the measured velocity's departure from the reference
    /// model, the velocity that the P, D and feed-forward terms alone would fly on a plant
    /// whose drag is MPC_XY_VEL_FF, v' = a_ff + (P + FF)/(1 + D)·(v_sp − v). A step's own
    /// transient is then not charged to the integrator, so it does not wind up on the way and
    /// hand the overshoot back for seconds after; in steady state the model sits on the
    /// setpoint and this is the velocity error. The model then advances `dt_s`.
    fn reference_error(
        &mut self,
        vel_sp: &Vector3<f64>,
        vel_ned_mps: &Vector3<f64>,
        sp: &TrajectorySetpoint,
        dt_s: f64,
    ) -> Vector3<f64> {
        let g = &self.gains;
        let mut error = Vector3::zeros();
        for i in 0..3 {
            if !vel_sp[i].is_finite() {
                self.vel_ref[i] = f64::NAN;
                continue;
            }
            if !self.vel_ref[i].is_finite() {
                // Taking over an axis: from where the vehicle is.
                self.vel_ref[i] = if vel_ned_mps[i].is_finite() {
                    vel_ned_mps[i]
                } else {
                    vel_sp[i]
                };
            }
            error[i] = self.vel_ref[i] - vel_ned_mps[i];
            if dt_s.is_finite() && dt_s > 0.0 {
                let drag = if i < 2 { g.vel_ff_xy } else { 0.0 };
                let decay = (-(g.vel_p[i] + drag) / (1.0 + g.vel_d[i]) * dt_s).exp();
                // Exact for a step; a feed-forward ramp is followed without lag.
                let a_ff = finite_or_zero(sp.acc_ned_mps2[i]);
                self.vel_ref[i] = vel_sp[i] + (self.vel_ref[i] - vel_sp[i]) * decay + a_ff * dt_s;
            }
        }
        error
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

    /// The integrator's reference model as of the latest step, NED m/s (NaN on an axis
    /// without a velocity setpoint).
    pub fn reference_velocity(&self) -> Vector3<f64> {
        self.vel_ref
    }

    /// The D term's input as of the latest step: the low-passed derivative of the measured
    /// velocity, NED m/s².
    pub fn velocity_dot_mps2(&self) -> Vector3<f64> {
        self.vel_dot.value()
    }

    /// Empty the integrators and forget the derivative history and the reference model.
    pub fn reset(&mut self) {
        self.vel_int = Vector3::zeros();
        self.vel_ref = Vector3::repeat(f64::NAN);
        self.vel_dot.reset();
        self.wind_ff = Vector2::zeros();
        self.wind_known = false;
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
        vel_ff_xy: p.mpc_xy_vel_ff,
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
#[path = "position_tests.rs"]
mod tests;
