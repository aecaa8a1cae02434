//! The flight core: estimator → position/velocity (50 Hz) → attitude → rate → allocation,
//! stepped once per sensor frame. Pure: its clock is the frames' `time_us`.

use airframe::frames::Euler;
use airframe::{Airframe, MAX_ROTORS};
use nalgebra::{Vector2, Vector3};

use crate::control::{
    Allocation, Allocator, AttitudeSetpoint, ControlParams, Excitation, ExciteOffset, InnerLoop,
    InnerSetpoint, LqrGain, LqrInput, LqrLaw, PositionController, Saturation, SpinControl,
    TrajectorySetpoint,
};
use crate::estimator::{Ekf, EkfParams, Estimate, EstimatorFlags};
use crate::sensors::{Commanded, ImuEvent, ImuVoter, SensorInput, StandIn, StandInInput, widened};

/// Position and velocity loops run at 50 Hz (SPEC §3); attitude and rate at the sensor rate.
pub const POSITION_PERIOD_US: u64 = 20_000;
/// PX4's dt clamp for its loops: 0.125 ms .. 20 ms (a lost or repeated frame never makes a
/// derivative or integrator jump).
const DT_MIN_S: f64 = 0.000_125;
const DT_MAX_S: f64 = 0.02;
/// Yaw torque (normalized) the rotors left after a loss must make either way, level, for the
/// heading to stay under control: a tenth of the yaw integrator's limit.
const YAW_MARGIN_NORM: f64 = 0.03;

/// Everything the flight core is tuned by.
#[derive(Debug, Clone, Default)]
pub struct FlightParams {
    pub ekf: EkfParams,
    pub control: ControlParams,
}

/// What the flight core is asked to fly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setpoint {
    /// Disarmed: motors stopped.
    Idle,
    /// Body rates (rad/s, FRD) and collective thrust (fraction of maximum).
    Rates {
        rate_radps: Vector3<f64>,
        thrust_norm: f64,
    },
    /// Attitude and collective thrust.
    Attitude(AttitudeSetpoint),
    /// Position / velocity / acceleration / yaw, as PX4's trajectory setpoint (NaN = unused).
    Trajectory(TrajectorySetpoint),
}

/// The flight core's answer to one frame.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    pub armed: bool,
    /// Motor commands 0..1 per HIL channel.
    pub controls: [f64; 16],
}

/// What each loop was asked and gave on the latest frame: PX4's `trajectory_setpoint`,
/// `vehicle_attitude_setpoint`, `vehicle_rates_setpoint`, torque and `actuator_motors`, for
/// logs and views.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightTrace {
    /// The frame's simulated time, µs.
    pub time_us: u64,
    /// The trajectory setpoint flown, masked by what the estimate supports (`None` when the
    /// setpoint was an attitude or rates).
    pub trajectory: Option<TrajectorySetpoint>,
    /// What the position loop was given, on the frames it ran (`None` on the others).
    pub position_step: Option<PositionStep>,
    /// The attitude setpoint the inner loop followed (`None` for rates or idle).
    pub attitude: Option<AttitudeSetpoint>,
    /// The attitude and rate loops' time step, s (after the dt clamp).
    pub dt_s: f64,
    /// The allocator's report the rate loop's anti-windup used: the previous frame's.
    pub rate_saturation: Saturation,
    /// The body-rate setpoint, rad/s FRD.
    pub rate_sp_radps: Vector3<f64>,
    /// Normalized torque asked of the allocator.
    pub torque_norm: Vector3<f64>,
    /// Collective thrust asked, fraction of maximum (0 when disarmed).
    pub thrust_norm: f64,
    /// The allocation (`None` while disarmed).
    pub allocation: Option<Allocation>,
}

/// What the position loop was given on a frame it ran: the estimate it flew on, the wind it
/// fed forward and its time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionStep {
    /// Estimated position, NED m.
    pub pos_ned_m: Vector3<f64>,
    /// Estimated velocity, NED m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Estimated heading, rad.
    pub yaw_rad: f64,
    /// The wind fed forward, north and east m/s toward (`None`: not fed forward).
    pub wind_ne_mps: Option<Vector2<f64>>,
    /// Time since the loop's previous step, s (after its clamp).
    pub dt_s: f64,
}

impl FlightTrace {
    fn idle(time_us: u64) -> Self {
        FlightTrace {
            time_us,
            trajectory: None,
            position_step: None,
            attitude: None,
            dt_s: 0.0,
            rate_saturation: Saturation::default(),
            rate_sp_radps: Vector3::zeros(),
            torque_norm: Vector3::zeros(),
            thrust_norm: 0.0,
            allocation: None,
        }
    }
}

/// The IMU vote, estimator, controllers and allocator, stepped together.
#[derive(Debug, Clone)]
pub struct FlightCore {
    /// Chooses, each frame, the gyro and the accelerometer the estimator flies on.
    imus: ImuVoter,
    /// Airborne, and clear of the ground (gear contact makes jumps no flight does), as the
    /// commander last said.
    in_air: bool,
    clear_of_ground: bool,
    /// What a lost gyro or accelerometer would read, kept current every frame.
    standin: StandIn,
    /// The ESCs' speeds that came with this frame, physical order.
    esc_radps: Option<[Option<f64>; MAX_ROTORS]>,
    /// The estimator's parameters as set, and which IMU kinds it flies stand-ins for (its
    /// parameters are widened for them).
    ekf_params: EkfParams,
    standing_in: (bool, bool),
    ekf: Ekf,
    /// The estimator's output as of the latest frame.
    estimate: Estimate,
    position: PositionController,
    inner: InnerLoop,
    allocator: Allocator,
    /// The position loop's latest output, held between its 50 Hz steps.
    attitude_sp: Option<AttitudeSetpoint>,
    saturation: Saturation,
    last_time_us: Option<u64>,
    next_position_us: u64,
    last_position_us: Option<u64>,
    /// MPC_THR_HOVER: the collective that holds a level hover.
    hover_thrust: f64,
    trace: FlightTrace,
    /// The autopilot's copy of the airframe (the relaxed hover is derived from it on a
    /// rotor loss).
    airframe: Airframe,
    rotor_count: usize,
    /// The heading is left where the body turns it: the rotors left cannot make yaw of
    /// both signs (a hexa-x without one rotor).
    heading_free: bool,
    /// A state-feedback law flying trajectory setpoints in place of the cascade
    /// (`--controller lqr`); none: the cascade flies everything.
    lqr: Option<Box<LqrLaw>>,
    /// The identification manoeuvre, flown on top of a hover (none in ordinary flight).
    excitation: Option<Excitation>,
    /// When the commander first said the vehicle is in the air, µs: the excitation's clock
    /// starts there.
    airborne_since_us: Option<u64>,
}

impl FlightCore {
    /// A flight core for the autopilot's own copy of the airframe.
    pub fn new(airframe: &Airframe, params: FlightParams) -> FlightCore {
        let ekf = Ekf::new(params.ekf);
        FlightCore {
            imus: ImuVoter::default(),
            in_air: false,
            clear_of_ground: true,
            standin: StandIn::new(airframe),
            esc_radps: None,
            ekf_params: params.ekf,
            standing_in: (false, false),
            estimate: ekf.estimate(),
            ekf,
            position: PositionController::new(&params.control),
            inner: InnerLoop::cascade(&params.control),
            allocator: Allocator::new(airframe),
            attitude_sp: None,
            saturation: Saturation::default(),
            last_time_us: None,
            next_position_us: 0,
            last_position_us: None,
            hover_thrust: params.control.mpc_thr_hover,
            trace: FlightTrace::idle(0),
            airframe: airframe.clone(),
            rotor_count: airframe.rotor_count(),
            heading_free: false,
            lqr: None,
            excitation: None,
            airborne_since_us: None,
        }
    }

    /// Fly `excitation` on top of whatever position or attitude is held, while airborne
    /// (`None`: stop).
    pub fn set_excitation(&mut self, excitation: Option<Excitation>) {
        self.excitation = excitation;
    }

    /// The identification manoeuvre set, if any.
    pub fn excitation(&self) -> Option<&Excitation> {
        self.excitation.as_ref()
    }

    /// New gains and limits, taking effect from the next frame without resetting any
    /// integrator or the estimate (a parameter changed in flight).
    pub fn set_params(&mut self, params: &FlightParams) {
        self.ekf_params = params.ekf;
        let (gyro, accel) = self.standing_in;
        self.ekf.set_params(widened(&params.ekf, gyro, accel));
        self.estimate = self.ekf.estimate();
        self.position.set_params(&params.control);
        self.inner.set_params(&params.control);
        self.hover_thrust = params.control.mpc_thr_hover;
    }

    /// The collective commanded on the latest frame, fraction of maximum thrust.
    pub fn thrust_norm(&self) -> f64 {
        self.trace.thrust_norm
    }

    /// MPC_THR_HOVER.
    pub fn hover_thrust(&self) -> f64 {
        self.hover_thrust
    }

    /// The estimator's current output.
    pub fn estimate(&self) -> &Estimate {
        &self.estimate
    }

    /// The estimator itself, for benches and logs.
    pub fn ekf(&self) -> &Ekf {
        &self.ekf
    }

    /// What each loop was asked and gave on the latest frame.
    pub fn trace(&self) -> &FlightTrace {
        &self.trace
    }

    /// The position/velocity loop, for recording its state.
    pub fn position_controller(&self) -> &PositionController {
        &self.position
    }

    /// The inner loop (attitude and rate), for recording its state.
    pub fn inner_loop(&self) -> &InnerLoop {
        &self.inner
    }

    /// The allocator, for recording what it allocates with.
    pub fn allocator(&self) -> &Allocator {
        &self.allocator
    }

    /// The last allocation (commands and saturation), for logs and tests.
    pub fn last_allocation(&self) -> Option<&Allocation> {
        self.trace.allocation.as_ref()
    }

    /// Whether the vehicle is airborne, as the commander's land detector says: the estimator
    /// fuses drag in flight and gravity on the ground.
    pub fn set_in_air(&mut self, in_air: bool) {
        self.in_air = in_air;
        self.ekf.set_in_air(in_air);
    }

    /// Whether the vehicle is clear of the ground (on by default: a bare flight core in the
    /// air is taken to be clear of it).
    pub fn set_clear_of_ground(&mut self, clear: bool) {
        self.clear_of_ground = clear;
    }

    /// The IMU vote: which instances are flown on and which have failed.
    pub fn imu_voter(&self) -> &ImuVoter {
        &self.imus
    }

    /// The ESCs' speeds, physical order, for the stand-ins of a lost IMU (they come with the
    /// frame stepped next).
    pub fn on_esc(&mut self, speed_radps: &[Option<f64>; MAX_ROTORS]) {
        self.esc_radps = Some(*speed_radps);
    }

    /// Whether it flies on the airframe's model of a lost gyro or accelerometer (no IMU has
    /// one left).
    pub fn on_imu_model(&self) -> bool {
        self.standing_in != (false, false)
    }

    /// What the IMU vote decided since the last call, appended to `out`.
    pub fn take_imu_events(&mut self, out: &mut Vec<ImuEvent>) {
        self.imus.take_events(out);
    }

    /// Fly on without rotor `lost` (physical index, 0 = M1): a quad switches to the relaxed
    /// hover, yaw given up (`control::spin`); a vehicle with more rotors re-allocates over
    /// the rest and keeps its cascade, its heading left free if the rest cannot make yaw
    /// both ways (a heading held against a torque it cannot answer only winds the error up
    /// until it wraps, and the body whirls round the other way to meet it). False when there
    /// is no way to fly without it.
    pub fn on_rotor_lost(&mut self, lost: usize) -> bool {
        let mut available = self.allocator.available();
        if lost >= available.len() || !available[lost] {
            return false;
        }
        available[lost] = false;
        if self.rotor_count == 4 {
            let Some(law) = SpinControl::new(&self.airframe, lost) else {
                return false;
            };
            // The relaxed hover leaves the opposite rotor idle: only the two beside the lost
            // one lift, and they turn yaw loose.
            self.allocator.set_yaw_free(true);
            self.allocator.set_available(available);
            self.inner = InnerLoop::Spin {
                law: Box::new(law),
                full_scale: self.allocator.effectiveness().full_scale,
            };
        } else {
            self.allocator.set_available(available);
            self.heading_free = !self
                .allocator
                .makes_yaw_both_ways(self.hover_thrust, YAW_MARGIN_NORM);
        }
        true
    }

    /// Fly trajectory setpoints with a state-feedback law on `gain` (for this airframe's
    /// rotors) instead of the cascade, from the next frame. Attitude and rate setpoints (the
    /// manual modes) stay with the cascade, and so does everything after a rotor loss: the
    /// gain was designed for the whole airframe.
    pub fn fly_lqr(&mut self, gain: LqrGain) {
        self.lqr = Some(Box::new(LqrLaw::new(gain)));
    }

    /// The state-feedback law, if one flies the trajectories.
    pub fn lqr(&self) -> Option<&LqrLaw> {
        self.lqr.as_deref()
    }

    /// Whether the heading is left free (after a rotor loss that took yaw of one sign).
    pub fn heading_free(&self) -> bool {
        self.heading_free
    }

    /// One sensor frame: vote the IMUs, estimate, control toward `setpoint`, allocate.
    pub fn step(&mut self, input: &SensorInput, setpoint: &Setpoint) -> Output {
        let now = input.imu.time_us;
        let dt = match self.last_time_us {
            Some(t) if now > t => ((now - t) as f64 * 1e-6).clamp(DT_MIN_S, DT_MAX_S),
            _ => 0.004,
        };
        self.last_time_us = Some(now);
        // What the rotors were asked for after saturation: what the body truly felt.
        let delivered = self
            .trace
            .allocation
            .as_ref()
            .map_or(Default::default(), |a| a.made_norm);
        let commanded = Commanded {
            torque_norm: delivered.xyz(),
            thrust_norm: delivered.w,
        };
        let airborne = self.in_air && self.clear_of_ground;
        let mut voted = self.imus.vote(input, airborne, &commanded);
        self.stand_in_for_lost_imus(&mut voted, airborne);
        self.ekf.update_on(&voted, input);
        // Once per frame: the commander, the navigator and telemetry all read this one.
        let est = self.ekf.estimate();
        self.estimate = est;

        let mut trace = FlightTrace::idle(now);
        let inner_sp = match setpoint {
            Setpoint::Idle => {
                self.reset_loops();
                self.trace = trace;
                return Output {
                    armed: false,
                    controls: [0.0; 16],
                };
            }
            Setpoint::Rates {
                rate_radps,
                thrust_norm,
            } => InnerSetpoint::Rates(*rate_radps, *thrust_norm),
            Setpoint::Attitude(sp) => InnerSetpoint::Attitude(*sp),
            Setpoint::Trajectory(traj) if self.lqr_flies() => {
                let flown = supported(traj, &supports(&est));
                trace.trajectory = Some(flown);
                return self.lqr_step(&est, &flown, dt, trace);
            }
            Setpoint::Trajectory(traj) => {
                let mut flown = supported(traj, &supports(&est));
                if self.heading_free {
                    // The position loop keeps the present heading when given none.
                    flown.yaw_rad = f64::NAN;
                    flown.yaw_rate_radps = f64::NAN;
                }
                trace.trajectory = Some(flown);
                let (sp, step) = self.position_step(now, &est, &flown);
                trace.position_step = step;
                InnerSetpoint::Attitude(sp)
            }
        };
        // The excitation rides on a held attitude only, in the air, timed from lift-off: a
        // rate or idle setpoint is someone else's manoeuvre.
        if self.in_air {
            self.airborne_since_us.get_or_insert(now);
        }
        let excite = match (&self.excitation, inner_sp, self.airborne_since_us) {
            (Some(e), InnerSetpoint::Attitude(_), Some(t0)) if self.in_air => {
                e.offset(now.saturating_sub(t0))
            }
            _ => ExciteOffset::default(),
        };
        if let InnerSetpoint::Attitude(sp) = inner_sp {
            trace.attitude = Some(sp);
        }
        let inner = self.inner.update(
            &est.attitude,
            est.rate_body_radps,
            &inner_sp,
            dt,
            &self.saturation,
            &excite,
        );
        let allocation = self
            .allocator
            .allocate(inner.torque_norm, inner.thrust_norm);
        trace.dt_s = dt;
        trace.rate_saturation = self.saturation;
        self.saturation = allocation.saturation;
        trace.rate_sp_radps = inner.rate_sp_radps;
        trace.torque_norm = inner.torque_norm;
        trace.thrust_norm = inner.thrust_norm;
        trace.allocation = Some(allocation);
        self.trace = trace;
        Output {
            armed: true,
            controls: allocation.controls,
        }
    }

    /// Keep the stand-ins current, and fly on them where the vote has no gyro or no
    /// accelerometer left.
    fn stand_in_for_lost_imus(&mut self, imu: &mut crate::sensors::ImuSample, airborne: bool) {
        let est = &self.estimate;
        let wind = Vector3::new(est.wind_ne_mps.x, est.wind_ne_mps.y, 0.0);
        let air_body_mps = est
            .attitude
            .inverse_transform_vector(&(est.vel_ned_mps - wind));
        let (gyro_lost, accel_lost) = (
            self.imus.gyro().all_failed(),
            self.imus.accel().all_failed(),
        );
        let esc = self.esc_radps.take();
        self.standin.update(&StandInInput {
            time_us: imu.time_us,
            commanded: self.trace.allocation.as_ref().map(|a| &a.rotor_thrust_norm),
            esc_radps: esc.as_ref(),
            gyro_radps: imu.gyro_radps.filter(|_| self.imus.gyro().changed()),
            accel_mps2: imu.accel_mps2.filter(|_| airborne),
            air_body_mps,
        });
        if (gyro_lost, accel_lost) != self.standing_in {
            self.standing_in = (gyro_lost, accel_lost);
            let params = widened(&self.ekf_params, gyro_lost, accel_lost);
            self.ekf.set_params(params);
        }
        if gyro_lost {
            imu.gyro_radps = Some(self.standin.gyro_radps());
        }
        if accel_lost {
            let mcoef = self.ekf.params().mcoef;
            imu.accel_mps2 = Some(self.standin.accel_mps2(&air_body_mps, mcoef, !airborne));
        }
    }

    /// The position loop at 50 Hz (SPEC §3): a new attitude setpoint when due, with what
    /// the loop was given, else the one it gave last.
    fn position_step(
        &mut self,
        now: u64,
        est: &Estimate,
        traj: &TrajectorySetpoint,
    ) -> (AttitudeSetpoint, Option<PositionStep>) {
        let mut ran = None;
        if self.attitude_sp.is_none() || now >= self.next_position_us {
            let pos_dt = match self.last_position_us {
                Some(t) if now > t => ((now - t) as f64 * 1e-6).clamp(DT_MIN_S, 0.1),
                _ => POSITION_PERIOD_US as f64 * 1e-6,
            };
            let yaw = Euler::from_quaternion(&est.attitude).yaw_rad;
            // The wind is fed forward while GPS aids the velocity. Dead reckoning, velocity
            // and wind wander together, and the wind fed forward would tilt the vehicle by
            // its wandering (0.45 m/s² per m/s); the integrator holds it then.
            let wind = (est.gps_aided && est.flags.velocity_valid)
                .then_some(est.wind_ne_mps)
                .filter(|w| w.iter().all(|x| x.is_finite()));
            let step = PositionStep {
                pos_ned_m: est.pos_ned_m,
                vel_ned_mps: est.vel_ned_mps,
                yaw_rad: yaw,
                wind_ne_mps: wind,
                dt_s: pos_dt,
            };
            self.attitude_sp = Some(self.position.update_in_wind(
                step.pos_ned_m,
                step.vel_ned_mps,
                step.yaw_rad,
                step.wind_ne_mps.as_ref(),
                traj,
                step.dt_s,
            ));
            self.last_position_us = Some(now);
            self.next_position_us = now + POSITION_PERIOD_US;
            ran = Some(step);
        }
        let sp = self
            .attitude_sp
            .unwrap_or_else(|| hold_level(est, self.hover_thrust));
        (sp, ran)
    }

    /// Forget integrators and held setpoints (on disarm).
    /// Whether the state-feedback law flies the trajectory: one is set and every rotor
    /// still turns.
    fn lqr_flies(&self) -> bool {
        self.lqr.is_some() && !self.heading_free && self.allocator.available().iter().all(|&a| a)
    }

    /// A frame flown by the state-feedback law: rotor speeds from the estimate, the trace as
    /// the cascade fills it (the wrench the speeds make stands for its torque and collective).
    fn lqr_step(
        &mut self,
        est: &Estimate,
        traj: &TrajectorySetpoint,
        dt: f64,
        mut trace: FlightTrace,
    ) -> Output {
        let Some(law) = self.lqr.as_deref_mut() else {
            unreachable!("lqr_step runs only when a law is set");
        };
        let input = LqrInput {
            pos_ned_m: est.pos_ned_m,
            vel_ned_mps: est.vel_ned_mps,
            attitude: &est.attitude,
            rate_body_radps: est.rate_body_radps,
        };
        let speeds = law.update(&input, traj, dt);
        let allocation = self.allocator.from_rotor_speeds(&speeds);
        // The cascade starts afresh if it takes over (a manual mode, a rotor loss).
        self.reset_cascade();
        trace.dt_s = dt;
        trace.rate_saturation = self.saturation;
        self.saturation = allocation.saturation;
        trace.torque_norm = allocation.made_norm.xyz();
        trace.thrust_norm = allocation.made_norm.w;
        trace.allocation = Some(allocation);
        self.trace = trace;
        Output {
            armed: true,
            controls: allocation.controls,
        }
    }

    fn reset_loops(&mut self) {
        self.reset_cascade();
        if let Some(law) = self.lqr.as_deref_mut() {
            law.reset();
        }
    }

    fn reset_cascade(&mut self) {
        self.position.reset();
        self.inner.reset();
        self.attitude_sp = None;
        self.last_position_us = None;
        self.saturation = Saturation::default();
    }
}

/// What the estimate supports on each axis. The horizontal velocity is used for control
/// while it is valid, and beyond that while its accuracy is still better than the wind it
/// would otherwise leave the vehicle to: without a velocity the loop flies level and the
/// vehicle goes with the air, so a velocity held against the learnt wind, uncertain as it
/// is, drifts less than none (in calm air this is the validity alone).
fn supports(est: &Estimate) -> EstimatorFlags {
    let evh = est.vel_sigma_mps.x.hypot(est.vel_sigma_mps.y);
    let mut f = est.flags;
    f.velocity_valid |= f.attitude_valid && evh < est.wind_ne_mps.norm();
    f
}

/// `traj` without the terms the estimate cannot support: no horizontal position without a
/// valid horizontal position, no horizontal velocity without a valid velocity, nothing
/// vertical without a valid altitude. An axis left without a position or a velocity flies
/// its acceleration feed-forward alone (zero when none is given: level, or hover thrust), so
/// the axes still estimated stay under closed-loop control — ALTCTL and a position-loss
/// landing keep their height on the baro. What to fly when the position is gone is the
/// commander's decision, not this loop's.
fn supported(traj: &TrajectorySetpoint, flags: &EstimatorFlags) -> TrajectorySetpoint {
    let mut sp = *traj;
    let mut drop = |axis: usize, position: bool, velocity: bool| {
        if !position {
            sp.pos_ned_m[axis] = f64::NAN;
        }
        if !velocity {
            sp.pos_ned_m[axis] = f64::NAN;
            sp.vel_ned_mps[axis] = f64::NAN;
            if !sp.acc_ned_mps2[axis].is_finite() {
                sp.acc_ned_mps2[axis] = 0.0;
            }
        }
    };
    for axis in 0..2 {
        drop(axis, flags.horiz_pos_valid, flags.velocity_valid);
    }
    drop(2, flags.alt_valid, flags.alt_valid);
    sp
}

/// Level at the present heading with `thrust_norm`.
fn hold_level(est: &Estimate, thrust_norm: f64) -> AttitudeSetpoint {
    let yaw = Euler::from_quaternion(&est.attitude).yaw_rad;
    AttitudeSetpoint {
        q_sp: Euler {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: yaw,
        }
        .to_quaternion(),
        thrust_norm,
        yaw_rate_ff_radps: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;

    #[test]
    fn each_axis_keeps_only_the_terms_its_estimate_supports() {
        let traj = TrajectorySetpoint {
            pos_ned_m: Vector3::new(1.0, 2.0, -3.0),
            vel_ned_mps: Vector3::new(0.5, f64::NAN, f64::NAN),
            acc_ned_mps2: Vector3::repeat(f64::NAN),
            yaw_rad: 0.3,
            yaw_rate_radps: f64::NAN,
        };
        let flags = |horiz_pos_valid, velocity_valid, alt_valid| EstimatorFlags {
            attitude_valid: true,
            tilt_valid: true,
            velocity_valid,
            horiz_pos_valid,
            alt_valid,
        };
        // Everything valid: unchanged (compared as text: NaN is not equal to itself).
        let all = supported(&traj, &flags(true, true, true));
        assert_eq!(format!("{all:?}"), format!("{traj:?}"));
        // No horizontal position: the velocity setpoint stays (0.5 north; east has none and
        // is held still by the position loop), the height is kept.
        let sp = supported(&traj, &flags(false, true, true));
        assert!(sp.pos_ned_m.x.is_nan() && sp.pos_ned_m.y.is_nan());
        assert_eq!((sp.vel_ned_mps.x, sp.pos_ned_m.z), (0.5, -3.0));
        // No velocity either: horizontal acceleration alone, zero (level).
        let sp = supported(&traj, &flags(false, false, true));
        assert!(sp.vel_ned_mps.x.is_nan() && sp.pos_ned_m.x.is_nan());
        assert_eq!((sp.acc_ned_mps2.x, sp.acc_ned_mps2.y), (0.0, 0.0));
        assert_eq!(sp.pos_ned_m.z, -3.0);
        // No altitude: hover thrust on the vertical axis.
        let sp = supported(&traj, &flags(true, true, false));
        assert!(sp.pos_ned_m.z.is_nan() && sp.vel_ned_mps.z.is_nan());
        assert_eq!(sp.acc_ned_mps2.z, 0.0);
        assert_eq!(sp.yaw_rad, 0.3);
    }

    #[test]
    fn the_trace_holds_what_each_loop_was_asked_and_gave() {
        let mut core = FlightCore::new(&airframe::quad_x(), FlightParams::default());
        let traj = TrajectorySetpoint::position(Vector3::new(0.0, 0.0, -5.0), 0.0);
        let out = core.step(&SensorInput::at_rest(4000), &Setpoint::Trajectory(traj));
        let t = *core.trace();
        assert_eq!(t.time_us, 4000);
        // Not aligned yet: nothing is estimated, so every axis flies zero acceleration —
        // level at hover thrust.
        let flown = t.trajectory.expect("a trajectory was flown");
        assert!(flown.pos_ned_m.iter().all(|p| p.is_nan()));
        assert_eq!(flown.acc_ned_mps2, Vector3::zeros());
        let att = t.attitude.expect("the position loop gave an attitude");
        assert!((att.thrust_norm - core.hover_thrust()).abs() < 1e-9);
        assert_eq!(t.thrust_norm, att.thrust_norm);
        assert_eq!(t.allocation.map(|a| a.controls), Some(out.controls));
        // The loops' inputs are there to replay them: the first frame's dt, no saturation
        // reported yet, and the position loop ran on the estimate.
        assert_eq!((t.dt_s, t.rate_saturation), (0.004, Saturation::default()));
        let step = t
            .position_step
            .expect("the position loop ran on the first frame");
        assert_eq!(step.pos_ned_m, core.estimate().pos_ned_m);

        let rates = Setpoint::Rates {
            rate_radps: Vector3::new(0.1, 0.0, 0.0),
            thrust_norm: 0.4,
        };
        core.step(&SensorInput::at_rest(8000), &rates);
        let t = *core.trace();
        assert!(t.trajectory.is_none() && t.attitude.is_none() && t.position_step.is_none());
        assert_eq!((t.rate_sp_radps.x, t.thrust_norm), (0.1, 0.4));
        assert!(
            t.torque_norm.x > 0.0,
            "a roll-rate demand asks for roll torque"
        );

        let out = core.step(&SensorInput::at_rest(12_000), &Setpoint::Idle);
        assert!(!out.armed && core.trace().allocation.is_none());
        assert_eq!(core.thrust_norm(), 0.0);
    }

    #[test]
    fn the_excitation_rides_on_a_held_attitude_in_the_air_only() {
        use crate::control::{Excitation, ExciteAxis, ExciteSignal};
        let mut core = FlightCore::new(&airframe::quad_x(), FlightParams::default());
        core.set_excitation(Some(Excitation {
            signal: ExciteSignal::Doublet,
            axes: vec![ExciteAxis::Roll],
            start_us: 0,
            axis_duration_s: 10.0,
            gap_s: 2.0,
        }));
        let hold = Setpoint::Trajectory(TrajectorySetpoint::position(Vector3::zeros(), 0.0));
        let rates = Setpoint::Rates {
            rate_radps: Vector3::zeros(),
            thrust_norm: 0.3,
        };
        let roll_sp = |core: &mut FlightCore, sp: &Setpoint, in_air: bool, t: u64| {
            core.set_in_air(in_air);
            core.step(&SensorInput::at_rest(t), sp);
            core.trace().rate_sp_radps.x
        };
        let amplitude = ExciteAxis::Roll.default_amplitude();
        // On the ground nothing is added, whenever it is; lift-off at 1 s starts the clock.
        let on_ground = roll_sp(&mut core, &hold, false, 550_000);
        assert!(on_ground.abs() < 0.5 * amplitude, "{on_ground}");
        let lift_off = 1_000_000;
        let mut plain = FlightCore::new(&airframe::quad_x(), FlightParams::default());
        for (c, t) in [(&mut core, lift_off), (&mut plain, lift_off)] {
            roll_sp(c, &hold, true, t);
        }
        // 0.55 s after lift-off: the doublet's negative pulse, past the 0.5 s taper.
        let at = lift_off + 550_000;
        let in_air = roll_sp(&mut core, &hold, true, at);
        let without = roll_sp(&mut plain, &hold, true, at);
        assert!(
            (in_air - without + amplitude).abs() < 1e-9,
            "{in_air} vs {without}"
        );
        // A rate setpoint is flown as given.
        assert_eq!(roll_sp(&mut core, &rates, true, at + 8000), 0.0);
    }
}
