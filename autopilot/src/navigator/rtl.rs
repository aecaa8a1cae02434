//! AUTO.RTL, as PX4 flies it: climb to RTL_RETURN_ALT above home if lower (not when already
//! over home), fly home at cruise speed facing it, descend to RTL_DESCEND_ALT if above it,
//! wait RTL_LAND_DELAY (< 0: for ever), then land.

use nalgebra::Vector3;

use super::land::Descent;
use super::{Ctx, Guide};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Climb, return and descend: all planned in the trajectory.
    Return,
    /// Hovering over home until `until` (None: for ever).
    Wait {
        until: Option<f64>,
    },
    Land(Descent),
}

/// A return to home in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rtl {
    phase: Phase,
}

impl Rtl {
    /// Plan the return from where the trajectory comes to rest.
    pub fn start(ctx: &mut Ctx) -> Self {
        let (p, t) = (ctx.p, ctx.t);
        let home = ctx.frame.home();
        let stop = ctx.traj.end_point();
        let over_home = (stop - home).xy().norm() < p.nav_acc_rad;
        let return_z = if over_home {
            stop.z
        } else {
            stop.z.min(home.z - p.rtl_return_alt)
        };
        let up = Vector3::new(stop.x, stop.y, return_z);
        let climb = ctx.speeds(*ctx.cruise);
        ctx.traj.push_leg(up, climb, None, None, t);
        let over = Vector3::new(home.x, home.y, return_z);
        let yaw = ctx.leg_yaw(None, &up, &over);
        ctx.traj.push_leg(over, climb, None, yaw, t);
        let descend_z = home.z - p.rtl_descend_alt;
        if return_z < descend_z {
            let down = Vector3::new(home.x, home.y, descend_z);
            ctx.traj.push_leg(down, climb, None, None, t);
        }
        Self {
            phase: Phase::Return,
        }
    }

    /// In the final descent.
    pub fn is_landing(&self) -> bool {
        matches!(self.phase, Phase::Land(_))
    }

    /// One step.
    pub fn step(&mut self, ctx: &mut Ctx) -> Guide {
        if self.phase == Phase::Return && ctx.traj.is_done(ctx.t) {
            let delay = ctx.p.rtl_land_delay;
            self.phase = Phase::Wait {
                until: (delay >= 0.0).then_some(ctx.t + delay),
            };
        }
        if let Phase::Wait { until: Some(u) } = self.phase
            && ctx.t >= u
        {
            self.phase = Phase::Land(Descent::new(0.0, 0.0));
        }
        match &mut self.phase {
            Phase::Land(d) => {
                let h = ctx.frame.height_above_home(ctx.input.pos_ned_m.z);
                Guide {
                    descent: Some(d.update(ctx.p, h, ctx.dt)),
                    yaw: None,
                }
            }
            _ => Guide::default(),
        }
    }
}
