//! AUTO.RTL, as PX4 flies it: climb to RTL_RETURN_ALT above the destination if lower (not
//! when already over it), fly there at cruise speed facing it, descend to RTL_DESCEND_ALT
//! above it if higher, wait RTL_LAND_DELAY (< 0: for ever), then land. The destination is
//! home or a rally point, as RTL_TYPE picks it ([`return_destination`]). The climb stops
//! below GF_MAX_VER_DIST, so a return does not breach the fence it flies home inside.

use airframe::frames::Geodetic;
use missions::GlobalPosition;
use nalgebra::Vector3;

use super::land::Descent;
use super::params::RTL_BELOW_FENCE_M;
use super::{Ctx, Guide};

/// Where a return goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReturnTo {
    Home,
    /// Rally point `i` (0-based, as uploaded).
    Rally(usize),
}

/// The destination RTL_TYPE picks for a return starting at `from`: 0 the horizontally
/// closest of home and the rally points, 1 the closest rally point (home when there is none;
/// PX4's 1 also weighs a mission's landing, which is not built here). Without a home only a
/// rally point can be chosen; `Home` is then the answer the caller cannot fly.
pub fn return_destination(
    rtl_type: i32,
    from: &Geodetic,
    home: Option<&Geodetic>,
    rally: &[GlobalPosition],
) -> ReturnTo {
    let distance = |lat_deg: f64, lon_deg: f64| {
        let to = Geodetic {
            lat_deg,
            lon_deg,
            alt_amsl_m: from.alt_amsl_m,
        };
        from.ned_to(&to).xy().norm()
    };
    let home_m = match (rtl_type, home) {
        (0, Some(h)) => distance(h.lat_deg, h.lon_deg),
        _ => f64::INFINITY,
    };
    let closest = rally
        .iter()
        .enumerate()
        .map(|(i, r)| (i, distance(r.lat_deg, r.lon_deg)))
        .filter(|(_, d)| d.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match closest {
        Some((i, d)) if d < home_m => ReturnTo::Rally(i),
        _ => ReturnTo::Home,
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Climb, return and descend: all planned in the trajectory.
    Return,
    /// Hovering over the destination until `until` (None: for ever).
    Wait {
        until: Option<f64>,
    },
    Land(Descent),
}

/// A return in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rtl {
    phase: Phase,
    /// The destination's down-coordinate (local NED): the descent's heights count from it.
    dest_z: f64,
}

impl Rtl {
    /// Plan the return to `dest` (local NED) from where the trajectory comes to rest.
    pub fn start(ctx: &mut Ctx, dest: Vector3<f64>) -> Self {
        let (p, t) = (ctx.p, ctx.t);
        let stop = ctx.traj.end_point();
        let over_dest = (stop - dest).xy().norm() < p.nav_acc_rad;
        let mut return_z = if over_dest {
            stop.z
        } else {
            stop.z.min(dest.z - p.rtl_return_alt)
        };
        if p.gf_max_ver_dist > RTL_BELOW_FENCE_M {
            // Down is +: no higher than the fence's ceiling less the margin.
            let ceiling_z = ctx.frame.home().z - (p.gf_max_ver_dist - RTL_BELOW_FENCE_M);
            return_z = return_z.max(ceiling_z);
        }
        let up = Vector3::new(stop.x, stop.y, return_z);
        let climb = ctx.speeds(*ctx.cruise);
        ctx.traj.push_leg(up, climb, None, None, t);
        let over = Vector3::new(dest.x, dest.y, return_z);
        let yaw = ctx.leg_yaw(None, &up, &over);
        ctx.traj.push_leg(over, climb, None, yaw, t);
        let descend_z = dest.z - p.rtl_descend_alt;
        if return_z < descend_z {
            let down = Vector3::new(dest.x, dest.y, descend_z);
            ctx.traj.push_leg(down, climb, None, None, t);
        }
        Self {
            phase: Phase::Return,
            dest_z: dest.z,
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
                let h = self.dest_z - ctx.input.pos_ned_m.z;
                Guide {
                    descent: Some(d.update(ctx.p, h, ctx.dt)),
                    yaw: None,
                }
            }
            _ => Guide::default(),
        }
    }
}
