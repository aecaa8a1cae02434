//! The recorder: a frame sink that copies, after each frame, what each loop of the flight
//! core was given, carried and gave into the workbench's vector tables. It reads the core's
//! trace and the loops' state through shared references only, so recording cannot change
//! what the controllers compute.

use autopilot::control::Saturation;
use autopilot::flight::FlightCore;
use nalgebra::UnitQuaternion;
use workbench::vectors::Role::{Input, Output, State};
use workbench::vectors::{Column, Role, Table};

use crate::feed::{AutopilotFrame, FrameSink};

const BODY: [&str; 3] = ["x", "y", "z"];
const NED: [&str; 3] = ["n", "e", "d"];
const QUAT: [&str; 4] = ["w", "x", "y", "z"];

/// The four loops' tables, filled frame by frame.
pub struct Recorder {
    pub rate: Table,
    pub attitude: Table,
    pub velocity: Table,
    pub allocation: Table,
    /// Why the recording stopped being one unbroken armed cascade flight, if it did: a
    /// replay from the loops' initial state would then not hold.
    pub broken: Option<String>,
    /// The HIL channel of each rotor, M1..Mn.
    channels: Vec<usize>,
}

impl Recorder {
    /// Empty tables for the rotors on `channels` (M1..Mn's HIL channels), the inner
    /// loops at `frame_hz` and the position loop at `position_hz`.
    pub fn new(channels: &[usize], frame_hz: f64, position_hz: f64) -> Recorder {
        Recorder {
            rate: Table::new("rate", frame_hz, columns(RATE)),
            attitude: Table::new("attitude", frame_hz, columns(ATTITUDE)),
            velocity: Table::new("velocity", position_hz, columns(VELOCITY)),
            allocation: Table::new("allocation", frame_hz, allocation_columns(channels)),
            broken: None,
            channels: channels.to_vec(),
        }
    }

    /// The tables in the order they are listed.
    pub fn into_tables(self) -> Vec<Table> {
        vec![self.rate, self.attitude, self.velocity, self.allocation]
    }

    fn record(&mut self, core: &FlightCore) -> Result<(), &'static str> {
        let t = core.trace();
        // The frame's estimate: the one the loops flew on (the core keeps it until the next).
        let est = core.estimate();
        let time = t.time_us as f64;
        let allocation = t.allocation.ok_or("the flight core disarmed")?;
        let (_, rate) = core
            .inner_loop()
            .cascade_loops()
            .ok_or("the inner loop left the cascade")?;

        let mut row = vec![time, t.dt_s];
        row.extend(&est.rate_body_radps);
        row.extend(&t.rate_sp_radps);
        push_saturation_flags(&mut row, &t.rate_saturation);
        row.extend(&t.rate_saturation.unallocated_torque_norm);
        row.extend(&rate.integral());
        row.extend(&rate.rate_dot_radps2());
        row.extend(&t.torque_norm);
        self.rate.rows.push(row);

        if let Some(sp) = t.attitude {
            let mut row = vec![time];
            push_quaternion(&mut row, &est.attitude);
            push_quaternion(&mut row, &sp.q_sp);
            row.push(sp.yaw_rate_ff_radps);
            row.extend(&t.rate_sp_radps);
            self.attitude.rows.push(row);
        }

        if let (Some(step), Some(traj), Some(sp)) = (t.position_step, t.trajectory, t.attitude) {
            let position = core.position_controller();
            let mut row = vec![time, step.dt_s];
            row.extend(&step.pos_ned_m);
            row.extend(&step.vel_ned_mps);
            row.push(step.yaw_rad);
            match step.wind_ne_mps {
                Some(w) => row.extend([1.0, w.x, w.y]),
                None => row.extend([0.0, f64::NAN, f64::NAN]),
            }
            row.extend(&traj.pos_ned_m);
            row.extend(&traj.vel_ned_mps);
            row.extend(&traj.acc_ned_mps2);
            row.extend([traj.yaw_rad, traj.yaw_rate_radps]);
            row.extend(&position.integral());
            row.extend(&position.reference_velocity());
            row.extend(&position.velocity_dot_mps2());
            push_quaternion(&mut row, &sp.q_sp);
            row.extend([sp.thrust_norm, sp.yaw_rate_ff_radps]);
            self.velocity.rows.push(row);
        }

        let mut row = vec![time];
        row.extend(&t.torque_norm);
        row.push(t.thrust_norm);
        row.extend(self.channels.iter().map(|&c| allocation.controls[c]));
        row.extend(&allocation.rotor_thrust_norm[..self.channels.len()]);
        row.extend(&allocation.made_norm);
        let s = &allocation.saturation;
        push_saturation_flags(&mut row, s);
        row.extend([flag(s.thrust_positive), flag(s.thrust_negative)]);
        row.extend(&s.unallocated_torque_norm);
        row.push(s.unallocated_thrust_norm);
        self.allocation.rows.push(row);
        Ok(())
    }
}

impl FrameSink for Recorder {
    fn autopilot_frame(&mut self, frame: &AutopilotFrame) {
        if self.broken.is_some() {
            return;
        }
        if let Err(why) = self.record(frame.core) {
            let at_s = frame.core.trace().time_us as f64 * 1e-6;
            self.broken = Some(format!("{why} at {at_s:.3} s"));
        }
    }
}

fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

fn push_saturation_flags(row: &mut Vec<f64>, s: &Saturation) {
    row.extend(s.torque_positive.map(flag));
    row.extend(s.torque_negative.map(flag));
}

fn push_quaternion(row: &mut Vec<f64>, q: &UnitQuaternion<f64>) {
    row.extend([q.w, q.i, q.j, q.k]);
}

/// A group of columns: one per axis (`{name}_{axis}{suffix}`), or one called `name` when
/// there are no axes.
struct Spec {
    name: &'static str,
    axes: &'static [&'static str],
    suffix: &'static str,
    unit: &'static str,
    role: Role,
    meaning: &'static str,
}

const ONE: [&str; 0] = [];
const NE: [&str; 2] = ["n", "e"];

const fn spec(
    name: &'static str,
    axes: &'static [&'static str],
    suffix: &'static str,
    unit: &'static str,
    role: Role,
    meaning: &'static str,
) -> Spec {
    Spec {
        name,
        axes,
        suffix,
        unit,
        role,
        meaning,
    }
}

const TIME: Spec = spec(
    "time_us",
    &ONE,
    "",
    "us",
    Input,
    "the frame's simulated time (HIL_SENSOR.time_usec)",
);
const SAT_POS: &str = "torque fell short of a more positive request (flag)";
const SAT_NEG: &str = "torque fell short of a more negative request (flag)";

#[rustfmt::skip]
const RATE: &[Spec] = &[
    TIME,
    spec("dt_s", &ONE, "", "s", Input, "time since the previous step, clamped to 0.125..20 ms"),
    spec("gyro", &BODY, "_radps", "rad/s", Input, "measured body rate, FRD (the estimator's bias-corrected gyro)"),
    spec("rate_sp", &BODY, "_radps", "rad/s", Input, "body-rate setpoint, FRD"),
    spec("sat_pos", &BODY, "", "1", Input, SAT_POS),
    spec("sat_neg", &BODY, "", "1", Input, SAT_NEG),
    spec("unallocated", &BODY, "_norm", "norm", Input, "the previous step's allocation: requested minus made torque"),
    spec("integral", &BODY, "_norm", "norm", State, "integrator after the step"),
    spec("rate_dot", &BODY, "_radps2", "rad/s^2", State, "low-passed derivative of the measured rate after the step (the D term's input)"),
    spec("torque", &BODY, "_norm", "norm", Output, "normalized torque, -1..1 of full scale"),
];

#[rustfmt::skip]
const ATTITUDE: &[Spec] = &[
    TIME,
    spec("q", &QUAT, "", "1", Input, "estimated attitude, body to NED"),
    spec("q_sp", &QUAT, "", "1", Input, "attitude setpoint, body to NED"),
    spec("yaw_rate_ff_radps", &ONE, "", "rad/s", Input, "heading-rate feed-forward about NED down"),
    spec("rate_sp", &BODY, "_radps", "rad/s", Output, "body-rate setpoint, FRD"),
];

#[rustfmt::skip]
const VELOCITY: &[Spec] = &[
    TIME,
    spec("dt_s", &ONE, "", "s", Input, "time since the loop's previous step"),
    spec("pos", &NED, "_m", "m", Input, "estimated position, NED"),
    spec("vel", &NED, "_mps", "m/s", Input, "estimated velocity, NED"),
    spec("yaw_rad", &ONE, "", "rad", Input, "estimated heading"),
    spec("wind_known", &ONE, "", "1", Input, "the wind is fed forward (flag)"),
    spec("wind", &NE, "_mps", "m/s", Input, "wind fed forward, toward (NaN when not)"),
    spec("sp_pos", &NED, "_m", "m", Input, "position setpoint, NED (NaN: unused)"),
    spec("sp_vel", &NED, "_mps", "m/s", Input, "velocity setpoint or feed-forward, NED (NaN: unused)"),
    spec("sp_acc", &NED, "_mps2", "m/s^2", Input, "acceleration feed-forward, NED (NaN: unused)"),
    spec("sp_yaw_rad", &ONE, "", "rad", Input, "heading setpoint (NaN: keep the present one)"),
    spec("sp_yaw_rate_radps", &ONE, "", "rad/s", Input, "heading-rate feed-forward (NaN: none)"),
    spec("vel_int", &NED, "_mps2", "m/s^2", State, "velocity integrator after the step"),
    spec("vel_ref", &NED, "_mps", "m/s", State, "the integrator's reference-model velocity after the step"),
    spec("vel_dot", &NED, "_mps2", "m/s^2", State, "low-passed derivative of the measured velocity after the step"),
    spec("q_sp", &QUAT, "", "1", Output, "attitude setpoint, body to NED"),
    spec("thrust_norm", &ONE, "", "norm", Output, "collective thrust, fraction of the maximum"),
    spec("yaw_rate_ff_radps", &ONE, "", "rad/s", Output, "heading-rate feed-forward about NED down"),
];

#[rustfmt::skip]
const ALLOCATION_IN: &[Spec] = &[
    TIME,
    spec("torque", &BODY, "_norm", "norm", Input, "normalized torque requested"),
    spec("thrust_norm", &ONE, "", "norm", Input, "collective thrust requested, fraction of the maximum"),
];

#[rustfmt::skip]
const ALLOCATION_OUT: &[Spec] = &[
    spec("made", &BODY, "_norm", "norm", Output, "torque the rotors make after saturation"),
    spec("made_thrust_norm", &ONE, "", "norm", Output, "collective the rotors make after saturation"),
    spec("sat_pos", &BODY, "", "1", Output, SAT_POS),
    spec("sat_neg", &BODY, "", "1", Output, SAT_NEG),
    spec("thrust_sat_pos", &ONE, "", "1", Output, "the collective fell short of the request (flag)"),
    spec("thrust_sat_neg", &ONE, "", "1", Output, "the collective exceeded the request (flag)"),
    spec("unallocated", &BODY, "_norm", "norm", Output, "requested minus made torque"),
    spec("unallocated_thrust_norm", &ONE, "", "norm", Output, "requested minus made collective"),
];

fn columns(specs: &[Spec]) -> Vec<Column> {
    let mut out = Vec::new();
    for s in specs {
        if s.axes.is_empty() {
            out.push(Column::new(s.name, s.unit, s.role, s.meaning));
        } else {
            out.extend(Column::axes(
                s.name, s.axes, s.suffix, s.unit, s.role, s.meaning,
            ));
        }
    }
    out
}

/// The allocation's columns: the request, each rotor's command and thrust, what they make.
fn allocation_columns(channels: &[usize]) -> Vec<Column> {
    let mut c = columns(ALLOCATION_IN);
    for (i, ch) in channels.iter().enumerate() {
        let (m, meaning) = (
            i + 1,
            format!("motor command 0..1 of rotor M{} on HIL channel {ch}", i + 1),
        );
        c.push(Column::new(
            &format!("u_m{m}_ch{ch}"),
            "1",
            Output,
            &meaning,
        ));
    }
    for m in 1..=channels.len() {
        let meaning = format!("thrust fraction of rotor M{m}");
        c.push(Column::new(
            &format!("t_m{m}_norm"),
            "norm",
            Output,
            &meaning,
        ));
    }
    c.extend(columns(ALLOCATION_OUT));
    c
}
