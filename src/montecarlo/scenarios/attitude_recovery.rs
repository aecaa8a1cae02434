//! `attitude-recovery`: from a settled hover holding its position (the flight core), the
//! plant's attitude is set 60° off about a horizontal axis, its heading drawn from the
//! trial's seed. Pass (as `attitude_recovery_from_sixty_degrees`): level (thrust axis within
//! 5° of vertical, and staying so) within 2 s, under 2 m of altitude lost.

use autopilot::control::TrajectorySetpoint;
use autopilot::flight::Setpoint;
use nalgebra::{Unit, UnitQuaternion, Vector3};
use workbench::campaign::TrialOutcome;

use super::{TrialRun, Verdict, tilt_deg};

const START_M: f64 = 10.0;
/// Holding the origin before the upset, s.
const SETTLE_S: f64 = 5.0;
/// Observed after the upset, s (`--duration` changes it).
const DURATION_S: f64 = 4.0;
const UPSET_DEG: f64 = 60.0;
const LEVEL_DEG: f64 = 5.0;
const LEVEL_BY_S: f64 = 2.0;
const LOST_MAX_M: f64 = 2.0;

pub fn fly(run: &TrialRun) -> Result<TrialOutcome, String> {
    let mut f = run.flight_core(START_M)?;
    f.sim
        .set_setpoint(Setpoint::Trajectory(TrajectorySetpoint::position(
            Vector3::zeros(),
            0.0,
        )));
    let settled_s = f.start_s + SETTLE_S;
    while f.sim.time_s() < settled_s {
        f.step();
    }
    // The axis's heading from the seed's top bits, so every direction is sampled over a
    // campaign and a trial replays its own.
    let heading_rad = (run.trial.seed >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU;
    let axis = Unit::new_normalize(Vector3::new(heading_rad.cos(), heading_rad.sin(), 0.0));
    let mut x = *f.sim.true_state();
    let upset = UnitQuaternion::from_axis_angle(&axis, UPSET_DEG.to_radians());
    x.att = *(x.attitude() * upset).quaternion();
    f.sim.plant_mut().set_state(x);
    let alt0 = -x.pos_ned_m.z;
    let t0 = f.sim.time_s();
    let end = t0 + run.setup.duration_s.unwrap_or(DURATION_S);
    let (mut level_since, mut lowest, mut peak_tilt) = (None, alt0, 0.0f64);
    while f.sim.time_s() < end {
        f.step();
        let t = f.sim.time_s() - t0;
        let tilt = tilt_deg(&f.sim);
        peak_tilt = peak_tilt.max(tilt);
        lowest = lowest.min(-f.sim.true_state().pos_ned_m.z);
        if tilt >= LEVEL_DEG || !tilt.is_finite() {
            level_since = None;
        } else if level_since.is_none() {
            level_since = Some(t);
        }
    }
    f.finish()?;
    let lost = alt0 - lowest;
    let mut v = Verdict::default();
    v.metric("upset_heading_deg", heading_rad.to_degrees());
    v.metric("altitude_lost_m", lost);
    v.metric("peak_tilt_deg", peak_tilt);
    if let Some(t) = level_since {
        v.metric("settling_time_s", t);
    }
    v.require(
        level_since.is_some_and(|t| t < LEVEL_BY_S),
        || match level_since {
            Some(t) => format!("level only from {t:.2} s on (limit 2 s)"),
            None => "not level at the end".into(),
        },
    );
    v.require(lost < LOST_MAX_M, || {
        format!("lost {lost:.2} m of altitude (limit 2 m)")
    });
    Ok(v.outcome())
}
