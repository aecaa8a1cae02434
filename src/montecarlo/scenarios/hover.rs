//! `hover` and `wind`: the whole vehicle started 10 m up holds where it first fixed its
//! position. Pass: armed in AUTO.LOITER throughout, no divergence, and within the hold bound
//! (1 m in calm air as `hundred_dispersed_plants_all_hold_hover`; 3 m in 5 m/s and moderate
//! gusts, its windy guard). Judged against the truth moved by the GPS's slow error
//! ([`GpsError`]) once that judge has settled, the truth itself with ideal sensors.

use autopilot::commander::Mode;
use sim_plant::sensors::SensorPreset;
use workbench::campaign::TrialOutcome;

use super::{TrialRun, Verdict, tilt_deg};
use crate::judge::GpsError;

/// The hold bound in calm air, m.
pub const HOVER_BOUND_M: f64 = 1.0;
/// The hold bound in wind and gusts, m.
pub const WIND_BOUND_M: f64 = 3.0;
/// Where the hover starts, m above home.
const START_M: f64 = 10.0;
/// The scenario's length, s of simulated time.
const DURATION_S: f64 = 20.0;
/// The GPS-error judge's low-pass starts from one fix and has settled after its 5 s.
const JUDGE_SETTLED_S: f64 = 5.0;
/// Off by this much (truth, m) or tipped past 90°, the hover has diverged.
const DIVERGED_M: f64 = 10.0;

/// Flies the hover; `bound_m` is the hold bound.
pub fn fly(run: &TrialRun, bound_m: f64) -> Result<TrialOutcome, String> {
    let mut f = run.vehicle(START_M, &[])?;
    let t_start = f.start_s;
    let ideal = run.setup.sensors == SensorPreset::Ideal;
    let mut gps = GpsError::default_sensors();
    let end_s = run.end_s(&f, DURATION_S);
    let (mut worst_m, mut sum_sq, mut n, mut peak_tilt) = (0.0f64, 0.0, 0u64, 0.0f64);
    let (mut hold_point, mut left) = (None, None);
    let mut diverged = false;
    while f.sim.time_s() < end_s {
        f.step();
        gps.observe(&mut f.sim);
        let t_s = f.sim.time_s();
        let v = f.sim.vehicle_mut().expect("the whole vehicle");
        if left.is_none() && !(v.armed() && v.mode() == Mode::Loiter) {
            left = Some((t_s, v.armed(), v.mode()));
        }
        peak_tilt = peak_tilt.max(tilt_deg(&f.sim));
        // Where the hold began, in the plant's frame: the estimate's position then (the
        // navigator's loiter point), moved by the GPS error as every judged position is.
        if hold_point.is_none() {
            hold_point = f.sim.estimated_pos_in_plant_ned();
        }
        let Some(p) = hold_point else { continue };
        let truth = f.sim.true_state().pos_ned_m;
        if !(truth - p).norm().is_finite() || (truth - p).norm() > DIVERGED_M || peak_tilt > 90.0 {
            diverged = true;
            break;
        }
        if t_s >= t_start + JUDGE_SETTLED_S {
            let judged = if ideal {
                truth
            } else {
                gps.judged_pos_ned_m(&f.sim)
            };
            let off = (judged - p).norm();
            worst_m = worst_m.max(off);
            sum_sq += off * off;
            n += 1;
        }
    }
    let sim_time_s = f.sim.time_s();
    f.finish()?;
    let mut v = Verdict::default();
    v.metric("peak_tilt_deg", peak_tilt);
    // All the simulated time the trial took, the held start included (what it cost).
    v.metric("sim_time_s", sim_time_s);
    if n > 0 {
        v.metric("hold_error_max_m", worst_m);
        v.metric("tracking_rms_m", (sum_sq / n as f64).sqrt());
    }
    v.require(hold_point.is_some(), || "no position fix".into());
    v.require(!diverged, || "diverged".into());
    if let Some((t, armed, mode)) = left {
        v.require(false, || {
            let what = if armed { mode.name() } else { "disarmed" };
            format!("left the hold at {t:.1} s ({what})")
        });
    }
    v.require(worst_m < bound_m, || {
        format!("{worst_m:.2} m from the hold point (bound {bound_m} m)")
    });
    Ok(v.outcome())
}
