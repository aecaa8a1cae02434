//! Closed-loop checks of the default gains against issue 3 §4's figures, on the test-only
//! rigid body (quad-x, motor lag 25 ms, rate and attitude loops at 250 Hz, position 50 Hz).
//! The figures are printed (`cargo test -- --nocapture`) for the tuning record.

use airframe::{Airframe, MAX_CHANNELS};
use nalgebra::{UnitQuaternion, Vector3};

use super::test_sim::TestSim;
use super::*;

const DT: f64 = 0.004;
/// Position/velocity loop divider: 250 Hz / 5 = 50 Hz (SPEC §3).
const POSITION_DIVIDER: usize = 5;

/// What the stack is asked to follow.
#[derive(Clone, Copy)]
enum Command {
    Rate(Vector3<f64>),
    Attitude(UnitQuaternion<f64>),
    Position(TrajectorySetpoint),
}

/// The whole cascade on one airframe.
struct Stack {
    rate: RateController,
    attitude: AttitudeController,
    position: PositionController,
    allocator: Allocator,
    saturation: Saturation,
    att_sp: AttitudeSetpoint,
    hover: f64,
    frame: usize,
}

impl Stack {
    fn new(af: &Airframe, params: &ControlParams) -> Self {
        Self {
            rate: RateController::new(params),
            attitude: AttitudeController::new(params),
            position: PositionController::new(params),
            allocator: Allocator::new(af),
            saturation: Saturation::default(),
            att_sp: AttitudeSetpoint {
                q_sp: UnitQuaternion::identity(),
                thrust_norm: af.hover_thrust_fraction(),
                yaw_rate_ff_radps: 0.0,
            },
            hover: af.hover_thrust_fraction(),
            frame: 0,
        }
    }

    fn controls(&mut self, sim: &TestSim, command: Command) -> [f64; MAX_CHANNELS] {
        let (rate_sp, thrust) = match command {
            Command::Rate(sp) => (sp, self.hover),
            Command::Attitude(q_sp) => (self.attitude.update(&sim.q, &q_sp, f64::NAN), self.hover),
            Command::Position(sp) => {
                if self.frame.is_multiple_of(POSITION_DIVIDER) {
                    let yaw = sim.q.euler_angles().2;
                    let dt = DT * POSITION_DIVIDER as f64;
                    self.att_sp =
                        self.position
                            .update(sim.pos_ned_m, sim.vel_ned_mps, yaw, &sp, dt);
                }
                let a = self.att_sp;
                (
                    self.attitude.update(&sim.q, &a.q_sp, a.yaw_rate_ff_radps),
                    a.thrust_norm,
                )
            }
        };
        self.frame += 1;
        let torque = self
            .rate
            .update(sim.rate_radps, rate_sp, DT, &self.saturation, false);
        let out = self.allocator.allocate(torque, thrust);
        self.saturation = out.saturation;
        out.controls
    }
}

/// Fly `command` for `duration_s` from hover; `probe` reads the figure of interest.
fn fly(command: Command, duration_s: f64, probe: impl Fn(&TestSim) -> f64) -> Vec<(f64, f64)> {
    fly_with(&ControlParams::default(), command, duration_s, probe)
}

fn fly_with(
    params: &ControlParams,
    command: Command,
    duration_s: f64,
    probe: impl Fn(&TestSim) -> f64,
) -> Vec<(f64, f64)> {
    fly_plant(&airframe::quad_x(), params, command, duration_s, probe)
}

/// As `fly_with`, the plant being `plant` while the stack keeps the nominal quad-x.
fn fly_plant(
    plant: &Airframe,
    params: &ControlParams,
    command: Command,
    duration_s: f64,
    probe: impl Fn(&TestSim) -> f64,
) -> Vec<(f64, f64)> {
    let af = airframe::quad_x();
    let mut sim = TestSim::hovering(plant, Vector3::new(0.0, 0.0, -10.0));
    let mut stack = Stack::new(&af, params);
    let frames = (duration_s / DT).round() as usize;
    let mut trace = Vec::with_capacity(frames);
    for k in 0..frames {
        let controls = stack.controls(&sim, command);
        sim.advance(&controls, DT);
        trace.push(((k + 1) as f64 * DT, probe(&sim)));
    }
    trace
}

/// Step-response figures for a step from 0 to `target`.
#[derive(Debug)]
struct StepFigures {
    rise_s: f64,
    overshoot: f64,
    /// Last time outside ±band·|target|: within the band from then on.
    settle_s: f64,
}

fn figures(trace: &[(f64, f64)], target: f64, band: f64) -> StepFigures {
    let first = |frac: f64| {
        trace
            .iter()
            .find(|(_, y)| y / target >= frac)
            .map_or(f64::INFINITY, |(t, _)| *t)
    };
    let peak = trace
        .iter()
        .map(|(_, y)| y / target)
        .fold(f64::MIN, f64::max);
    let settle_s = trace
        .iter()
        .rev()
        .find(|(_, y)| ((y - target) / target).abs() > band)
        .map_or(0.0, |(t, _)| *t);
    StepFigures {
        rise_s: first(0.9) - first(0.1),
        overshoot: (peak - 1.0).max(0.0),
        settle_s,
    }
}

fn rate_step(axis: usize, target_radps: f64) -> StepFigures {
    let mut sp = Vector3::zeros();
    sp[axis] = target_radps;
    let trace = fly(Command::Rate(sp), 0.6, |s| s.rate_radps[axis]);
    figures(&trace, target_radps, 0.05)
}

#[test]
fn roll_and_pitch_rate_steps_rise_fast_without_overshoot() {
    for (axis, name) in [(0, "roll"), (1, "pitch")] {
        let f = rate_step(axis, 100f64.to_radians());
        println!("{name}-rate step 100°/s: {f:.4?}");
        assert!(f.rise_s < 0.050, "{name}: {f:?}");
        assert!(f.overshoot < 0.10, "{name}: {f:?}");
        assert!(f.settle_s < 0.3, "{name} oscillates: {f:?}");
    }
}

#[test]
fn yaw_rate_step_rises_within_150_ms() {
    let f = rate_step(2, 60f64.to_radians());
    println!("yaw-rate step 60°/s: {f:.4?} (settle = within 5 %)");
    assert!(f.rise_s < 0.150, "{f:?}");
    // The spin-up torque makes the first crossing of 90 % almost instant; what shows the
    // loop is working is that it then stays there.
    assert!(f.settle_s < 0.150, "{f:?}");
}

#[test]
fn roll_attitude_step_settles_within_600_ms() {
    let target = 20f64.to_radians();
    let q_sp = UnitQuaternion::from_euler_angles(target, 0.0, 0.0);
    let trace = fly(Command::Attitude(q_sp), 1.5, |s| s.q.euler_angles().0);
    let f = figures(&trace, target, 0.02);
    println!("20° roll attitude step: {f:.4?}");
    assert!(f.settle_s < 0.6, "{f:?}");
}

#[test]
fn position_step_of_10_m_overshoots_under_5_percent() {
    let sp = TrajectorySetpoint::position(Vector3::new(10.0, 0.0, -10.0), 0.0);
    let trace = fly(Command::Position(sp), 12.0, |s| s.pos_ned_m.x);
    let f = figures(&trace, 10.0, 0.05);
    println!("10 m position step: {f:.4?} (settle = within 0.5 m)");
    assert!(f.overshoot < 0.05, "{f:?}");
    assert!(f.settle_s < 6.0, "{f:?}");
}

#[test]
fn hover_holds_its_position() {
    let at = Vector3::new(0.0, 0.0, -10.0);
    let sp = TrajectorySetpoint::position(at, 0.0);
    let trace = fly(Command::Position(sp), 20.0, move |s| {
        (s.pos_ned_m - at).norm()
    });
    let worst = trace.iter().map(|(_, e)| *e).fold(0.0, f64::max);
    // MPC_THR_HOVER (0.22) is not quite quad-x's 0.215: the integrator takes the first
    // seconds to find the difference, then the hold is judged.
    let held: Vec<f64> = trace
        .iter()
        .filter(|(t, _)| *t > 10.0)
        .map(|(_, e)| *e)
        .collect();
    let rms = (held.iter().map(|e| e * e).sum::<f64>() / held.len() as f64).sqrt();
    println!(
        "hover: worst error {worst:.4} m while the integrator converges, RMS {rms:.5} m after 10 s"
    );
    assert!(worst < 0.1 && rms < 0.005, "{worst} {rms}");
}

#[test]
fn recovers_from_60_degrees_off_within_2_s() {
    let af = airframe::quad_x();
    let params = ControlParams::default();
    let at = Vector3::new(0.0, 0.0, -10.0);
    let sp = Command::Position(TrajectorySetpoint::position(at, 0.0));
    for axis in [
        Vector3::x(),
        Vector3::y(),
        Vector3::new(1.0, -1.0, 0.0),
        Vector3::new(-1.0, 1.0, 1.0),
    ] {
        let mut sim = TestSim::hovering(&af, at);
        let mut stack = Stack::new(&af, &params);
        for _ in 0..(5.0 / DT) as usize {
            let controls = stack.controls(&sim, sp);
            sim.advance(&controls, DT);
        }
        sim.q *= UnitQuaternion::from_scaled_axis(axis.normalize() * 60f64.to_radians());
        // Level = thrust axis within 3° of where the position loop wants it (which tilts to
        // brake the drift the upset caused) from then on.
        let (mut level_s, mut lost_m) = (f64::INFINITY, 0.0f64);
        for k in 0..(3.0 / DT) as usize {
            let controls = stack.controls(&sim, sp);
            sim.advance(&controls, DT);
            let z_sp = stack.att_sp.q_sp * Vector3::z();
            let off = (sim.q * Vector3::z()).angle(&z_sp).to_degrees();
            lost_m = lost_m.max(sim.pos_ned_m.z - at.z);
            if off > 3.0 {
                level_s = f64::INFINITY;
            } else if level_s.is_infinite() {
                level_s = (k + 1) as f64 * DT;
            }
        }
        let a = axis.normalize();
        println!(
            "60° about ({:.2}, {:.2}, {:.2}): level after {level_s:.3} s, lost {lost_m:.3} m",
            a.x, a.y, a.z
        );
        assert!(
            level_s < 2.0 && lost_m < 2.0,
            "{axis}: {level_s} s, {lost_m} m"
        );
    }
}
