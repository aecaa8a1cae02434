//! The navigator itself: the mission's progress, the task being flown as an activity, the
//! trajectory they share and the heading follower; `step` turns them into one setpoint.

use missions::{GlobalPosition, Mission};
use nalgebra::Vector3;

use super::frame::Frame;
use super::land::Descent;
use super::mission::MissionRun;
use super::progress::Progress;
use super::rtl::{ReturnTo, Rtl, return_destination};
use super::smooth::{Follower, wrap};
use super::trajectory::{Limits, Trajectory};
use super::{Ctx, Guide, NavEvent, NavInput, NavigatorParams, Task};
use crate::control::TrajectorySetpoint;
use crate::status::{MissionState, MissionStatus};

/// A setpoint at most this old is continued from when an activity starts, µs; an older one
/// means the navigator was not flying the vehicle.
const FRESH_US: u64 = 200_000;
/// An axis continues from the last setpoint only while the vehicle is this close to it, m.
const CONTINUE_WITHIN_M: f64 = 5.0;

/// The activity being flown.
#[derive(Debug, Clone, PartialEq)]
enum Activity {
    /// Nothing usable yet: the next usable input starts the task (or a hold).
    Idle,
    /// Fly the trajectory out and hold where it ends (Loiter, GoTo).
    Hold,
    /// Climb to `z`; `done` once TakeoffDone was reported.
    Takeoff {
        z: f64,
        done: bool,
    },
    Mission(MissionRun),
    Rtl(Rtl),
    Land(Descent),
}

/// How `begin` plans a task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Begin {
    /// A new start.
    New,
    /// The same task again after an interruption (an unusable input, a new current item).
    Resume,
    /// The same task again at a new cruise speed: a leg along the motion carries it on
    /// without stopping.
    ChangeSpeed,
}

/// Where an activity starts from.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StartState {
    pos: Vector3<f64>,
    vel: Vector3<f64>,
    acc: Vector3<f64>,
    yaw: f64,
    yaw_rate: f64,
}

/// The navigator: the mission, the task being flown and its trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Navigator {
    params: NavigatorParams,
    progress: Progress,
    /// Rally points: where a return may go instead of home (RTL_TYPE).
    rally: Vec<GlobalPosition>,
    cruise: Option<f64>,
    task: Option<Task>,
    activity: Activity,
    traj: Trajectory,
    yaw: Follower,
    yaw_target: f64,
    /// Events raised outside `step` (by `start`), reported at the next step.
    pending: Vec<NavEvent>,
    /// The last setpoint and its time.
    last: Option<(u64, TrajectorySetpoint)>,
    last_input: Option<NavInput>,
    /// An unusable input was held through: restart the task from the hold when usable.
    restart: bool,
    /// A cruise speed set during the mission that the leg under way has not taken yet.
    speed_changed: bool,
    landing_announced: bool,
}

impl Navigator {
    /// A navigator with no mission and no task.
    pub fn new(params: NavigatorParams) -> Self {
        let params = params.sanitized();
        Self {
            traj: Trajectory::new(limits(&params)),
            params,
            progress: Progress::new(),
            rally: Vec::new(),
            cruise: None,
            task: None,
            activity: Activity::Idle,
            yaw: Follower::angle(0.0, 0.0),
            yaw_target: 0.0,
            pending: Vec::new(),
            last: None,
            last_input: None,
            restart: false,
            speed_changed: false,
            landing_announced: false,
        }
    }

    /// New parameters (unusable values fall back to defaults); legs already planned keep
    /// their limits.
    pub fn set_params(&mut self, params: NavigatorParams) {
        self.params = params.sanitized();
        self.traj.set_limits(limits(&self.params));
    }

    /// Replace the mission: current item 0, not started (no mission if empty). A mission
    /// being flown stops and holds.
    pub fn set_mission(&mut self, mission: Mission) {
        self.progress = Progress::with(mission);
        self.cruise = None;
        self.speed_changed = false;
        if self.task == Some(Task::Mission) {
            // The next step brakes from the last setpoint and holds (a mission resumed
            // while not active only holds).
            self.activity = Activity::Mission(MissionRun::holding());
            self.restart = true;
        }
    }

    /// The mission.
    pub fn mission(&self) -> &Mission {
        &self.progress.mission
    }

    /// Replace the rally points; a return under way keeps the destination it chose.
    pub fn set_rally(&mut self, rally: Vec<GlobalPosition>) {
        self.rally = rally;
    }

    /// The rally points.
    pub fn rally(&self) -> &[GlobalPosition] {
        &self.rally
    }

    /// Where a return starting now would go (RTL_TYPE).
    pub fn return_destination(&self, input: &NavInput) -> ReturnTo {
        let here = input.origin.offset_ned(&input.pos_ned_m);
        let home = input.home.map(|h| h.position);
        return_destination(self.params.rtl_type, &here, home.as_ref(), &self.rally)
    }

    /// Make item `seq` current (false if there is no such item); a mission being flown
    /// heads for it at once.
    pub fn set_current(&mut self, seq: u16) -> bool {
        if seq as usize >= self.progress.mission.items.len() {
            return false;
        }
        self.progress.current = seq;
        if self.progress.state == MissionState::Complete {
            self.progress.state = MissionState::NotStarted;
        }
        if self.task == Some(Task::Mission)
            && let Some(input) = self.last_input
        {
            self.begin(Task::Mission, &input, Begin::Resume);
        }
        true
    }

    /// The mission as telemetry reports it.
    pub fn mission_status(&self) -> MissionStatus {
        self.progress.status()
    }

    /// Cruise speed (DO_CHANGE_SPEED), m/s; None or an unusable value: MPC_XY_CRUISE. A
    /// mission leg under way changes to it at once without stopping, as PX4 does (a leg
    /// still rounding the corner into it, once that is done); takeoff, a hold time, a delay,
    /// landing, RTL and a leg already slowing down for its end keep their speed and the new
    /// one applies from the next leg on.
    pub fn set_cruise_speed(&mut self, speed_mps: Option<f64>) {
        self.cruise = speed_mps.filter(|s| s.is_finite() && *s > 0.0);
        self.speed_changed = self.task == Some(Task::Mission);
        if let Some(input) = self.last_input {
            self.take_speed_change(&input);
        }
    }

    /// Replan the mission leg under way at the cruise speed set since, if it is flown at a
    /// steady state the speed change can start from.
    fn take_speed_change(&mut self, input: &NavInput) {
        if self.speed_changed
            && self.task == Some(Task::Mission)
            && !self.restart
            && let Activity::Mission(run) = &self.activity
            && run.cruising(&self.traj, seconds(input.time_us))
        {
            self.speed_changed = false;
            self.begin(Task::Mission, input, Begin::ChangeSpeed);
        }
    }

    /// Begin `task` from the present state.
    pub fn start(&mut self, task: Task, input: &NavInput) {
        if self.progress.state == MissionState::Active && task != Task::Mission {
            self.progress.state = MissionState::Paused;
        }
        self.task = Some(task);
        self.landing_announced = false;
        self.activity = Activity::Idle;
        self.restart = false;
        self.speed_changed = false;
        self.begin(task, input, Begin::New);
    }

    /// The task being flown.
    pub fn task(&self) -> Option<Task> {
        self.task
    }

    /// The estimate stepped by `delta`, m, with the vehicle where it was (a reset to a
    /// sensor): move the plan and the last setpoint with it, so the vehicle stays where it
    /// is instead of darting to where the old estimate put the setpoint (PX4 moves its
    /// setpoints by the reset's delta alike). A plan toward a place — a mission, a return,
    /// a go-to — is planned again from there to the place as the new estimate sees it.
    pub fn shift(&mut self, delta: &Vector3<f64>) {
        self.traj.shift(delta);
        if let Some((_, sp)) = &mut self.last {
            sp.pos_ned_m += delta;
        }
        if let Some(input) = &mut self.last_input {
            input.pos_ned_m += delta;
        }
        if let Activity::Takeoff { z, .. } = &mut self.activity {
            *z += delta.z;
        }
        let toward_a_place = matches!(self.activity, Activity::Mission(_) | Activity::Rtl(_))
            || matches!(self.task, Some(Task::GoTo { .. }));
        if toward_a_place {
            self.restart = true;
        }
    }

    /// The heading estimate stepped by `delta_rad` (a reset): the heading held moves with it,
    /// so the vehicle does not turn; headings along legs are the legs' own and stay.
    pub fn shift_yaw(&mut self, delta_rad: f64) {
        self.yaw = Follower::angle(self.yaw.value + delta_rad, self.yaw.rate);
        self.yaw_target = wrap(self.yaw_target + delta_rad);
        if let Some((_, sp)) = &mut self.last {
            sp.yaw_rad = wrap(sp.yaw_rad + delta_rad);
        }
        self.traj.shift_held_yaw(delta_rad);
    }

    /// In the final descent of a landing (for the landed state LANDING).
    pub fn is_landing(&self) -> bool {
        match &self.activity {
            Activity::Land(_) => true,
            Activity::Rtl(r) => r.is_landing(),
            Activity::Mission(m) => m.is_landing(),
            _ => false,
        }
    }

    /// One step at `input.time_us`: the setpoint to fly, events pushed to `events`.
    pub fn step(&mut self, input: &NavInput, events: &mut Vec<NavEvent>) -> TrajectorySetpoint {
        events.append(&mut self.pending);
        let frame = Frame::new(input);
        let Some(frame) = frame.filter(|_| usable(input)) else {
            self.restart = true;
            return self.hold(input);
        };
        if self.restart || self.activity == Activity::Idle {
            self.begin(self.task.unwrap_or(Task::Loiter), input, Begin::Resume);
            events.append(&mut self.pending);
        }
        // From the last setpoint at its own time, so the plan joins it exactly.
        if let Some(last_input) = self.last_input {
            self.take_speed_change(&last_input);
            events.append(&mut self.pending);
        }
        let t = seconds(input.time_us);
        let dt = self.last.map_or(0.0, |(tl, _)| {
            input.time_us.saturating_sub(tl) as f64 * 1e-6
        });
        let mut ctx = Ctx {
            p: &self.params,
            traj: &mut self.traj,
            input,
            frame,
            t,
            dt,
            cruise: &mut self.cruise,
            events,
        };
        let guide = match &mut self.activity {
            Activity::Idle | Activity::Hold => Guide::default(),
            Activity::Takeoff { z, done } => {
                if !*done && (input.pos_ned_m.z - *z).abs() < ctx.p.nav_mc_alt_rad {
                    *done = true;
                    ctx.events.push(NavEvent::TakeoffDone);
                }
                Guide::default()
            }
            Activity::Mission(run) => run.step(&mut ctx, &mut self.progress),
            Activity::Rtl(rtl) => rtl.step(&mut ctx),
            Activity::Land(d) => {
                let h = frame.height_above_home(input.pos_ned_m.z);
                Guide {
                    descent: Some(d.update(ctx.p, h, dt)),
                    yaw: None,
                }
            }
        };
        let m = self.traj.eval(t);
        if let Some(y) = guide.yaw.or(self.traj.heading(t)).filter(|y| y.is_finite()) {
            self.yaw_target = y;
        }
        self.yaw.update(
            self.yaw_target,
            dt,
            self.params.mpc_yawrauto_max.to_radians(),
            self.params.mpc_yawrauto_acc.to_radians(),
        );
        let mut sp = TrajectorySetpoint {
            pos_ned_m: m.pos,
            vel_ned_mps: m.vel,
            acc_ned_mps2: m.acc,
            yaw_rad: self.yaw.value,
            yaw_rate_radps: self.yaw.rate,
        };
        if let Some((vz, az)) = guide.descent {
            sp.pos_ned_m.z = f64::NAN;
            sp.vel_ned_mps.z = vz;
            sp.acc_ned_mps2.z = az;
            if !self.landing_announced {
                self.landing_announced = true;
                events.push(NavEvent::LandingStarted);
            }
        }
        if !(sp.pos_ned_m.xy().iter().all(|v| v.is_finite())
            && (sp.pos_ned_m.z.is_finite() || guide.descent.is_some())
            && sp.vel_ned_mps.iter().all(|v| v.is_finite())
            && sp.acc_ned_mps2.iter().all(|v| v.is_finite())
            && sp.yaw_rad.is_finite()
            && sp.yaw_rate_radps.is_finite())
        {
            self.restart = true;
            return self.hold(input);
        }
        self.last = Some((input.time_us, sp));
        self.last_input = Some(*input);
        sp
    }

    /// Plan `task` from the present state, as `how` says. Without a usable state nothing
    /// changes and the next usable step tries again.
    fn begin(&mut self, task: Task, input: &NavInput, how: Begin) {
        let resume = how != Begin::New;
        self.last_input = Some(*input);
        let (Some(s), Some(frame)) = (self.start_state(input), Frame::new(input)) else {
            self.restart = true;
            return;
        };
        let t = seconds(input.time_us);
        let took_off = resume && matches!(self.activity, Activity::Takeoff { done: true, .. });
        // An RTL interrupted in its final descent carries on descending.
        let task = match &self.activity {
            Activity::Rtl(r) if resume && r.is_landing() => Task::Land,
            _ => task,
        };
        // A mission resumed while it is not active (replaced meanwhile) only holds.
        let hold_mission = resume && self.progress.state != MissionState::Active;
        self.yaw = Follower::angle(s.yaw, s.yaw_rate);
        // Hold the heading the present yaw rate can stop at.
        let yaw_acc = self.params.mpc_yawrauto_acc.to_radians();
        self.yaw_target = s.yaw + s.yaw_rate * s.yaw_rate.abs() / (2.0 * yaw_acc);
        let return_to = match task {
            Task::Rtl => match self.return_destination(input) {
                ReturnTo::Rally(i) => self.rally.get(i).and_then(|r| frame.position(r)),
                ReturnTo::Home => None,
            },
            _ => None,
        };
        let horizontal = Vector3::new(1.0, 1.0, 0.0);
        if task == Task::Land {
            self.traj.start(
                s.pos,
                s.vel.component_mul(&horizontal),
                s.acc.component_mul(&horizontal),
                t,
            );
        } else if how == Begin::ChangeSpeed {
            self.traj.start_carrying(s.pos, s.vel, s.acc, t);
        } else {
            self.traj.start(s.pos, s.vel, s.acc, t);
        }
        self.restart = false;
        let mut ctx = Ctx {
            p: &self.params,
            traj: &mut self.traj,
            input,
            frame,
            t,
            dt: 0.0,
            cruise: &mut self.cruise,
            events: &mut self.pending,
        };
        self.activity = match task {
            Task::Takeoff { alt_amsl_m } => match frame.z_of_amsl(alt_amsl_m) {
                Some(z) => {
                    let end = ctx.traj.end_point();
                    let speeds = ctx.takeoff_speeds();
                    ctx.traj
                        .push_leg(Vector3::new(end.x, end.y, z), speeds, None, None, t);
                    Activity::Takeoff { z, done: took_off }
                }
                None => Activity::Hold,
            },
            Task::Loiter => Activity::Hold,
            Task::Mission if hold_mission => Activity::Mission(MissionRun::holding()),
            Task::Mission => Activity::Mission(MissionRun::start(&mut ctx, &mut self.progress)),
            Task::Rtl => Activity::Rtl(Rtl::start(&mut ctx, return_to.unwrap_or(frame.home()))),
            Task::Land => Activity::Land(Descent::new(s.vel.z, s.acc.z)),
            Task::GoTo { target, yaw_rad } => {
                if let Some(to) = frame.geodetic(&target) {
                    let from = ctx.traj.end_point();
                    let yaw = ctx.leg_yaw(yaw_rad.filter(|y| y.is_finite()), &from, &to);
                    let speeds = ctx.speeds(*ctx.cruise);
                    ctx.traj.push_leg(to, speeds, None, yaw, t);
                }
                Activity::Hold
            }
        };
    }

    /// The state to start from: the last setpoint where it is fresh and near the vehicle,
    /// else the vehicle's estimate (None: neither is usable).
    fn start_state(&self, input: &NavInput) -> Option<StartState> {
        let mut s = StartState {
            pos: input.pos_ned_m,
            vel: input.vel_ned_mps,
            acc: Vector3::zeros(),
            yaw: if input.yaw_rad.is_finite() {
                input.yaw_rad
            } else {
                self.last.map_or(0.0, |(_, sp)| sp.yaw_rad)
            },
            yaw_rate: 0.0,
        };
        if let Some((t_last, sp)) = self.last
            && input.time_us >= t_last
            && input.time_us - t_last <= FRESH_US
        {
            for i in 0..3 {
                let (p, v, a) = (sp.pos_ned_m[i], sp.vel_ned_mps[i], sp.acc_ned_mps2[i]);
                let near = (p - input.pos_ned_m[i]).abs() < CONTINUE_WITHIN_M;
                if p.is_finite() && (near || !s.pos[i].is_finite()) {
                    s.pos[i] = p;
                    s.vel[i] = v;
                    s.acc[i] = a;
                } else if !p.is_finite() && v.is_finite() {
                    // Under velocity control (a descent): continue its velocity.
                    s.vel[i] = v;
                    s.acc[i] = a;
                }
            }
            if sp.yaw_rad.is_finite() {
                s.yaw = sp.yaw_rad;
                s.yaw_rate = sp.yaw_rate_radps;
            }
        }
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        let ok = finite(&s.pos) && finite(&s.vel) && s.yaw.is_finite() && s.yaw_rate.is_finite();
        if !finite(&s.acc) {
            s.acc = Vector3::zeros();
        }
        ok.then_some(s)
    }

    /// Hold still at the last setpoint's position (an unusable input).
    fn hold(&mut self, input: &NavInput) -> TrajectorySetpoint {
        let last = self.last.map(|(_, sp)| sp);
        let mut pos = last.map_or(Vector3::repeat(f64::NAN), |sp| sp.pos_ned_m);
        for i in 0..3 {
            if !pos[i].is_finite() {
                pos[i] = input.pos_ned_m[i];
            }
        }
        let yaw = [last.map(|sp| sp.yaw_rad), Some(input.yaw_rad)]
            .into_iter()
            .flatten()
            .find(|y| y.is_finite())
            .unwrap_or(f64::NAN);
        // Axes with no position known are held by velocity (zero).
        let sp = TrajectorySetpoint {
            pos_ned_m: pos,
            vel_ned_mps: Vector3::zeros(),
            acc_ned_mps2: Vector3::zeros(),
            yaw_rad: yaw,
            yaw_rate_radps: 0.0,
        };
        let time_us = self
            .last
            .map_or(input.time_us, |(t, _)| t.max(input.time_us));
        self.last = Some((time_us, sp));
        sp
    }
}

/// Whether the vehicle state in `input` can be navigated from.
fn usable(input: &NavInput) -> bool {
    input.pos_ned_m.iter().all(|v| v.is_finite()) && input.vel_ned_mps.iter().all(|v| v.is_finite())
}

fn seconds(time_us: u64) -> f64 {
    time_us as f64 * 1e-6
}

fn limits(p: &NavigatorParams) -> Limits {
    Limits {
        acc_xy: p.mpc_acc_hor,
        acc_z: p.mpc_acc_up_max.min(p.mpc_acc_down_max),
        jerk: p.mpc_jerk_auto,
    }
}
