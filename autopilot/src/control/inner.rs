//! The inner loop: what turns an attitude (or body-rate) setpoint into normalized torque.
//! One seam for every control law the flight core can fly; the cascade is today's.
//!
//! An enum, not a trait object: the flight core — and with it the in-process loop a Monte
//! Carlo trial clones — stays `Clone`, and the call stays static.
//!
//! Where a gain matrix lives: a state-feedback law (an LQR's K, 3×6 from attitude error and
//! rate error to torque) is computed by the workbench for the autopilot's airframe and read
//! whole, as one value beside the airframe file, not as eighteen rows of the parameter table.
//! A matrix means something only as a whole; single-number rows would let a ground station
//! set half of one. The table keeps single numbers with PX4's meanings, and gets one integer
//! row to choose the law when a second law arrives.

use nalgebra::{UnitQuaternion, Vector3, Vector4};

use super::allocator::Saturation;
use super::attitude::AttitudeController;
use super::excitation::ExciteOffset;
use super::params::ControlParams;
use super::rate::RateController;
use super::setpoint::AttitudeSetpoint;
use super::spin::SpinControl;

/// What the inner loop is asked to follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InnerSetpoint {
    /// An attitude, with its heading-rate feed-forward.
    Attitude(AttitudeSetpoint),
    /// Body rates, rad/s FRD, and collective thrust (fraction of the maximum).
    Rates(Vector3<f64>, f64),
}

/// One inner-loop step's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnerOutput {
    /// The body-rate setpoint the law flew, rad/s FRD (the cascade's middle signal).
    pub rate_sp_radps: Vector3<f64>,
    /// Normalized torque, −1..1 of the airframe's full scale per axis.
    pub torque_norm: Vector3<f64>,
    /// Collective thrust to allocate, fraction of the maximum.
    pub thrust_norm: f64,
}

/// The control laws the inner loop can run.
// The cascade flies every frame of every flight: it stays inline, the rare laws are boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum InnerLoop {
    /// PX4's cascade: reduced-attitude P to a rate setpoint, rate PID to torque.
    Cascade {
        attitude: AttitudeController,
        rate: RateController,
    },
    /// A quad on three rotors: the relaxed hover, yaw left free (`spin.rs`). `full_scale`
    /// is the allocator's normalization (N·m per unit torque, N per unit thrust).
    Spin {
        law: Box<SpinControl>,
        full_scale: Vector4<f64>,
    },
}

impl InnerLoop {
    /// The cascade with `params`' gains.
    pub fn cascade(params: &ControlParams) -> Self {
        InnerLoop::Cascade {
            attitude: AttitudeController::new(params),
            rate: RateController::new(params),
        }
    }

    /// New gains, keeping the integrators.
    pub fn set_params(&mut self, params: &ControlParams) {
        match self {
            InnerLoop::Cascade { attitude, rate } => {
                attitude.set_params(params);
                rate.set_params(params);
            }
            InnerLoop::Spin { .. } => {}
        }
    }

    /// One step from the estimated attitude and body rate toward `sp`, `dt_s` after the
    /// last, with the allocator's last report (anti-windup); `excite` is added to the rate
    /// setpoint and the collective (system identification; zero otherwise).
    pub fn update(
        &mut self,
        attitude_est: &UnitQuaternion<f64>,
        rate_est_radps: Vector3<f64>,
        sp: &InnerSetpoint,
        dt_s: f64,
        saturation: &Saturation,
        excite: &ExciteOffset,
    ) -> InnerOutput {
        match self {
            InnerLoop::Cascade { attitude, rate } => {
                let (rate_sp_radps, thrust_norm) = match sp {
                    InnerSetpoint::Rates(r, thrust) => (*r, *thrust),
                    InnerSetpoint::Attitude(a) => (
                        attitude.update(attitude_est, &a.q_sp, a.yaw_rate_ff_radps),
                        a.thrust_norm,
                    ),
                };
                // Added only when there is something to add: x + 0.0 turns a −0.0 into +0.0,
                // and flights without an excitation stay bit for bit what they were.
                let (rate_sp_radps, thrust_norm) = if *excite == ExciteOffset::default() {
                    (rate_sp_radps, thrust_norm)
                } else {
                    (
                        rate_sp_radps + excite.rate_radps,
                        thrust_norm + excite.thrust_norm,
                    )
                };
                let torque_norm =
                    rate.update(rate_est_radps, rate_sp_radps, dt_s, saturation, false);
                InnerOutput {
                    rate_sp_radps,
                    torque_norm,
                    thrust_norm,
                }
            }
            InnerLoop::Spin { law, full_scale } => {
                // Rates mean nothing to a spinning vehicle: hold the mean thrust vertical.
                let (z_des, thrust_norm) = match sp {
                    InnerSetpoint::Attitude(a) => (a.q_sp * Vector3::z(), a.thrust_norm),
                    InnerSetpoint::Rates(_, thrust) => (Vector3::z(), *thrust),
                };
                let cmd = law.update(
                    attitude_est,
                    &rate_est_radps,
                    &z_des,
                    thrust_norm * full_scale.w,
                );
                InnerOutput {
                    rate_sp_radps: cmd.rate_sp_radps,
                    torque_norm: Vector3::new(
                        cmd.torque_nm.x / full_scale.x,
                        cmd.torque_nm.y / full_scale.y,
                        0.0,
                    ),
                    thrust_norm: cmd.thrust_n / full_scale.w,
                }
            }
        }
    }

    /// The cascade's attitude and rate loops, for recording their state (`None` for the
    /// other laws).
    pub fn cascade_loops(&self) -> Option<(&AttitudeController, &RateController)> {
        match self {
            InnerLoop::Cascade { attitude, rate } => Some((attitude, rate)),
            InnerLoop::Spin { .. } => None,
        }
    }

    /// Empty the integrators (on disarm).
    pub fn reset(&mut self) {
        match self {
            InnerLoop::Cascade { attitude, rate } => {
                attitude.reset();
                rate.reset();
            }
            InnerLoop::Spin { .. } => {}
        }
    }
}
