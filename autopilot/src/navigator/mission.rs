//! AUTO.MISSION: flies the mission from its current item. A waypoint flown through has its
//! leg planned with the next one, so the trajectory rounds the corner; the next leg is
//! planned as soon as the waypoint before it becomes current, early enough to start the
//! turn. Items are reached by the estimated position (PX4's acceptance radius and
//! NAV_MC_ALT_RAD); a flown-through waypoint also counts as reached once the trajectory has
//! passed it, so a tracking error never stalls a mission. A delay (NAV_DELAY) plans no leg:
//! the vehicle flies out the trajectory the item before left, stopping where it ends, and
//! holds there; its time counts from the moment it becomes current, as PX4 counts it, and a
//! delay resumed after a pause starts over (PX4 resets an item's timer on every start).

use nalgebra::Vector3;

use super::land::Descent;
use super::progress::{Ahead, Progress, Target};
use super::trajectory::{Trajectory, Turn};
use super::{Ctx, Guide, NavEvent};
use crate::status::MissionState;

/// The part of the mission being flown.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Climbing to MIS_TAKEOFF_ALT above the start before the first item (started landed).
    Takeoff { z: f64 },
    /// Flying to item `seq` along leg `leg`; `inside_since`: when it came within reach (a
    /// delay: when it began).
    Fly {
        seq: usize,
        target: Target,
        leg: Option<u64>,
        inside_since: Option<f64>,
    },
    /// Flying to the landing point of item `seq`, then descending (`descent`).
    Land {
        seq: usize,
        descent: Option<Descent>,
        landed: bool,
    },
    /// Done, handed over to RTL, or the mission was replaced: hold.
    Hold,
}

/// A mission being flown.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MissionRun {
    phase: Phase,
    /// The item whose leg is already planned (the one after a rounded corner), and the leg.
    planned: Option<(usize, u64)>,
}

impl MissionRun {
    /// Holding where the trajectory ends, flying nothing.
    pub fn holding() -> Self {
        Self {
            phase: Phase::Hold,
            planned: None,
        }
    }

    /// Start (or resume) at the current item; a completed mission starts over.
    pub fn start(ctx: &mut Ctx, prog: &mut Progress) -> Self {
        let mut run = Self::holding();
        if prog.mission.items.is_empty() {
            prog.state = MissionState::NoMission;
            return run;
        }
        if prog.state == MissionState::Complete {
            // Flown again from the top, as the first time: its own speed changes undone.
            prog.rewind();
            *ctx.cruise = None;
            ctx.events.push(NavEvent::CurrentChanged(0));
        }
        prog.state = MissionState::Active;
        let Some(first) = run.resolve(ctx, prog, prog.current as usize) else {
            return run;
        };
        let is_takeoff = matches!(
            prog.mission.items.get(first),
            Some(missions::MissionItem::Takeoff { .. })
        );
        if ctx.input.landed && !is_takeoff {
            let z = ctx.input.pos_ned_m.z - ctx.p.mis_takeoff_alt;
            let end = ctx.traj.end_point();
            let speeds = ctx.takeoff_speeds();
            let t = ctx.t;
            ctx.traj
                .push_leg(Vector3::new(end.x, end.y, z), speeds, None, None, t);
            run.phase = Phase::Takeoff { z };
        } else {
            run.enter(ctx, prog, first);
        }
        run
    }

    /// Flying to a point along a leg that is the only motion under way and not slowing
    /// down yet (not in its hold time): a new cruise speed can take over at once.
    pub fn cruising(&self, traj: &Trajectory, t: f64) -> bool {
        matches!(
            self.phase,
            Phase::Fly {
                target: Target::Point { .. },
                leg: Some(id),
                inside_since: None,
                ..
            } if traj.cruising(id, t)
        )
    }

    /// In the final descent of a land item.
    pub fn is_landing(&self) -> bool {
        matches!(
            self.phase,
            Phase::Land {
                descent: Some(_),
                ..
            }
        )
    }

    /// One step: check the item in flight, move on when it is done.
    pub fn step(&mut self, ctx: &mut Ctx, prog: &mut Progress) -> Guide {
        let alt_rad = ctx.p.nav_mc_alt_rad;
        let pos = ctx.input.pos_ned_m;
        match &mut self.phase {
            Phase::Takeoff { z } => {
                if (pos.z - *z).abs() < alt_rad {
                    let seq = prog.current as usize;
                    self.enter(ctx, prog, seq);
                }
            }
            Phase::Fly {
                seq,
                target,
                leg,
                inside_since,
            } => {
                let done = match *target {
                    Target::Point {
                        pos: to,
                        radius_m,
                        hold_s,
                        through,
                        ..
                    } => {
                        let inside =
                            (pos - to).xy().norm() < radius_m && (pos.z - to.z).abs() < alt_rad;
                        if through {
                            inside || leg.is_none_or(|id| ctx.traj.finished(id, ctx.t))
                        } else {
                            if inside && inside_since.is_none() {
                                *inside_since = Some(ctx.t);
                            }
                            inside_since.is_some_and(|t0| ctx.t - t0 >= hold_s - 1e-9)
                        }
                    }
                    Target::Climb { z } => (pos.z - z).abs() < alt_rad,
                    Target::Delay { time_s } => {
                        inside_since.is_some_and(|t0| ctx.t - t0 >= time_s - 1e-9)
                    }
                    Target::Land { .. } | Target::Return => true,
                };
                let seq = *seq;
                if done && let Some(next) = self.next(ctx, prog, seq, true) {
                    self.enter(ctx, prog, next);
                }
            }
            Phase::Land {
                seq,
                descent,
                landed,
            } => {
                if descent.is_none() && ctx.traj.is_done(ctx.t) {
                    *descent = Some(Descent::new(0.0, 0.0));
                }
                if let Some(d) = descent {
                    if ctx.input.landed && !*landed {
                        *landed = true;
                        ctx.events.push(NavEvent::ItemReached(*seq as u16));
                        ctx.events.push(NavEvent::MissionDone);
                        prog.state = MissionState::Complete;
                    }
                    let h = ctx.frame.height_above_home(pos.z);
                    return Guide {
                        descent: Some(d.update(ctx.p, h, ctx.dt)),
                        yaw: None,
                    };
                }
            }
            Phase::Hold => {}
        }
        Guide::default()
    }

    /// Apply the DO items from `seq` on and make the NAV item found current (None: the
    /// mission is over).
    fn resolve(&mut self, ctx: &mut Ctx, prog: &mut Progress, seq: usize) -> Option<usize> {
        let mut applied = Vec::new();
        let found = prog.resolve(seq, ctx.cruise, &mut applied);
        ctx.events
            .extend(applied.into_iter().map(NavEvent::ItemReached));
        match found {
            Some(n) => {
                if prog.current as usize != n {
                    prog.current = n as u16;
                    ctx.events.push(NavEvent::CurrentChanged(n as u16));
                }
                Some(n)
            }
            None => {
                prog.state = MissionState::Complete;
                ctx.events.push(NavEvent::MissionDone);
                self.phase = Phase::Hold;
                None
            }
        }
    }

    /// Item `seq` is done: report it and make the next NAV item current.
    fn next(
        &mut self,
        ctx: &mut Ctx,
        prog: &mut Progress,
        seq: usize,
        reached: bool,
    ) -> Option<usize> {
        if reached {
            ctx.events.push(NavEvent::ItemReached(seq as u16));
        }
        self.resolve(ctx, prog, seq + 1)
    }

    /// Fly item `seq`, passing over the items that are done at once.
    fn enter(&mut self, ctx: &mut Ctx, prog: &mut Progress, mut seq: usize) {
        for _ in 0..=prog.mission.items.len() {
            let Some(reached) = self.begin(ctx, prog, seq) else {
                return;
            };
            match self.next(ctx, prog, seq, reached) {
                Some(n) => seq = n,
                None => return,
            }
        }
        self.phase = Phase::Hold;
    }

    /// Plan item `seq`; Some(reached) when it is over at once (an unusable item is passed
    /// over unreached).
    fn begin(&mut self, ctx: &mut Ctx, prog: &mut Progress, seq: usize) -> Option<bool> {
        let planned = self.planned.take();
        let Some(target) = prog.target(seq, &ctx.frame, ctx.p) else {
            return Some(false);
        };
        let t = ctx.t;
        match target {
            Target::Point {
                pos, yaw, through, ..
            } => {
                let ahead = prog.ahead(seq, *ctx.cruise, &ctx.frame, ctx.p);
                let leg = match planned {
                    Some((s, id)) if s == seq => Some(id),
                    _ => {
                        let turn = turn(ctx, &target, ahead[0]);
                        let yaw = ctx.leg_yaw(yaw, &ctx.traj.end_point(), &pos);
                        let speeds = ctx.speeds(*ctx.cruise);
                        ctx.traj.push_leg(pos, speeds, turn, yaw, t)
                    }
                };
                if let (true, Some(a1)) = (through, ahead[0])
                    && let Some(Target::Point {
                        pos: p1, yaw: y1, ..
                    }) = a1.target
                    && turn(ctx, &target, Some(a1)).is_some()
                {
                    let turn2 = a1.target.and_then(|t1| turn(ctx, &t1, ahead[1]));
                    let yaw = ctx.leg_yaw(y1, &pos, &p1);
                    let speeds = ctx.speeds(a1.speed);
                    self.planned = ctx
                        .traj
                        .push_leg(p1, speeds, turn2, yaw, t)
                        .map(|id| (a1.seq, id));
                }
                self.fly(seq, target, leg)
            }
            Target::Climb { z } => {
                if ctx.input.pos_ned_m.z <= z + ctx.p.nav_mc_alt_rad {
                    return Some(true);
                }
                let end = ctx.traj.end_point();
                let speeds = ctx.takeoff_speeds();
                let leg = ctx
                    .traj
                    .push_leg(Vector3::new(end.x, end.y, z), speeds, None, None, t);
                self.fly(seq, target, leg)
            }
            Target::Land { north_east } => {
                if let Some((n, e)) = north_east {
                    let end = ctx.traj.end_point();
                    let to = Vector3::new(n, e, end.z);
                    let yaw = ctx.leg_yaw(None, &end, &to);
                    let speeds = ctx.speeds(*ctx.cruise);
                    ctx.traj.push_leg(to, speeds, None, yaw, t);
                }
                self.phase = Phase::Land {
                    seq,
                    descent: None,
                    landed: false,
                };
                None
            }
            Target::Delay { time_s } => {
                if time_s <= 0.0 {
                    return Some(true);
                }
                self.phase = Phase::Fly {
                    seq,
                    target,
                    leg: None,
                    inside_since: Some(t),
                };
                None
            }
            Target::Return => {
                // The commander switches to RTL; what follows stays current for later.
                ctx.events.push(NavEvent::ItemReached(seq as u16));
                ctx.events.push(NavEvent::ReturnRequested);
                let mut applied = Vec::new();
                match prog.resolve(seq + 1, ctx.cruise, &mut applied) {
                    Some(n) => {
                        ctx.events
                            .extend(applied.into_iter().map(NavEvent::ItemReached));
                        prog.current = n as u16;
                        ctx.events.push(NavEvent::CurrentChanged(n as u16));
                    }
                    None => prog.state = MissionState::Complete,
                }
                self.phase = Phase::Hold;
                None
            }
        }
    }

    /// Fly to item `seq` along `leg` (not over yet).
    fn fly(&mut self, seq: usize, target: Target, leg: Option<u64>) -> Option<bool> {
        self.phase = Phase::Fly {
            seq,
            target,
            leg,
            inside_since: None,
        };
        None
    }
}

/// The corner to round after `target` into the item `ahead`: only between a waypoint
/// flown through and a point to fly to.
fn turn(ctx: &Ctx, target: &Target, ahead: Option<Ahead>) -> Option<Turn> {
    let Target::Point {
        radius_m,
        through: true,
        ..
    } = *target
    else {
        return None;
    };
    let a = ahead?;
    let Some(Target::Point { pos: to, .. }) = a.target else {
        return None;
    };
    Some(Turn {
        to,
        speeds: ctx.speeds(a.speed),
        radius_m,
    })
}
