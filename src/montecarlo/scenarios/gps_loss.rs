//! `gps-loss`: the whole vehicle started 15 m up holds, learns the wind, and loses its GPS
//! (`gps-off@25` unless `--fault` says otherwise); it dead-reckons, holds, lands on the
//! position-loss failsafe and disarms. Pass (as the calm case of `gps_loss`): the loss said
//! within 1.5 s, the height within 1 m while holding, a touchdown under 1 m/s and a disarm.

use autopilot::commander::Mode;
use sim_plant::faults::SensorFault;
use workbench::campaign::TrialOutcome;

use super::{TrialRun, Verdict, tilt_deg};

const START_M: f64 = 15.0;
const DEFAULT_FAULT: &str = "gps-off@25";
/// Until the vehicle disarms, or this long, s (`--duration` changes it).
const DURATION_S: f64 = 150.0;
const ANNOUNCED_WITHIN_S: f64 = 1.5;
const ALT_ERR_MAX_M: f64 = 1.0;
const TOUCHDOWN_MAX_MPS: f64 = 1.0;

pub fn fly(run: &TrialRun) -> Result<TrialOutcome, String> {
    let mut f = run.vehicle(START_M, &[DEFAULT_FAULT])?;
    let end = run.end_s(&f, DURATION_S);
    let mut gps_lost_at: Option<(f64, f64)> = None;
    let (mut announced_s, mut land_s, mut disarmed) = (None, None, false);
    let (mut alt_err, mut drift_10s, mut peak_tilt) = (0.0f64, 0.0f64, 0.0f64);
    let mut p0 = None;
    while f.sim.time_s() < end {
        let notices = f.step();
        let t = f.sim.time_s();
        let truth = f.sim.truth();
        // The loss's instant is the plant's: the first frame its GPS is faulted.
        if gps_lost_at.is_none() && f.sim.plant_mut().faults().sensors.gps != SensorFault::Ok {
            gps_lost_at = Some((t, -truth.state.pos_ned_m.z));
            p0 = Some(truth.state.pos_ned_m);
        }
        let v = f.sim.vehicle_mut().expect("the whole vehicle");
        let Some((t0, alt0)) = gps_lost_at else {
            continue;
        };
        if announced_s.is_none() && notices.iter().any(|n| n.text.contains("GPS lost")) {
            announced_s = Some(t - t0);
        }
        if land_s.is_none() && v.mode() == Mode::Land {
            land_s = Some(t - t0);
        }
        if !v.armed() {
            disarmed = true;
            break;
        }
        if land_s.is_none() {
            alt_err = alt_err.max((-truth.state.pos_ned_m.z - alt0).abs());
        }
        if !truth.in_contact {
            peak_tilt = peak_tilt.max(tilt_deg(&f.sim));
        }
        if t - t0 <= 10.0
            && let Some(p0) = p0
        {
            drift_10s = drift_10s.max((truth.state.pos_ned_m - p0).xy().norm());
        }
    }
    let touchdown = f.sim.truth().last_touchdown.map(|t| t.vel_ned_mps.z);
    f.finish()?;
    let mut v = Verdict::default();
    if gps_lost_at.is_none() {
        v.require(false, || {
            "the GPS was never lost (no gps fault in time)".into()
        });
        return Ok(v.outcome());
    }
    v.metric("altitude_error_max_m", alt_err);
    v.metric("drift_10s_m", drift_10s);
    v.metric("peak_tilt_deg", peak_tilt);
    if let Some(s) = land_s {
        v.metric("land_after_s", s);
    }
    if let Some(s) = touchdown {
        v.metric("touchdown_speed_mps", s);
    }
    v.require(announced_s.is_some_and(|s| s < ANNOUNCED_WITHIN_S), || {
        "the loss was not announced within 1.5 s".into()
    });
    v.require(alt_err < ALT_ERR_MAX_M, || {
        format!("height off by {alt_err:.2} m while holding (limit 1 m)")
    });
    v.require(
        touchdown.is_some_and(|s| s < TOUCHDOWN_MAX_MPS),
        || match touchdown {
            Some(s) => format!("touched down at {s:.2} m/s (limit 1 m/s)"),
            None => "did not touch down".into(),
        },
    );
    v.require(disarmed, || "did not disarm".into());
    Ok(v.outcome())
}
