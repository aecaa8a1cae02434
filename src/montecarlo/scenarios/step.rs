//! `step`: a 10 m position step north from a settled hover, flown by the flight core (as
//! `ten_metre_position_step`). Pass: overshoot under 5 % and within the band from 4 s after
//! the step on — 0.5 m in calm air, 1 m in wind or gusts (the crosswind pushes the vehicle
//! aside while it accelerates). Judged as the hover is.

use autopilot::control::TrajectorySetpoint;
use autopilot::flight::Setpoint;
use nalgebra::Vector3;
use sim_plant::sensors::SensorPreset;
use workbench::campaign::TrialOutcome;

use super::{TrialRun, Verdict, tilt_deg};
use crate::judge::GpsError;

const START_M: f64 = 10.0;
/// Holding the origin before the step, s: the estimator and the judge settle.
const SETTLE_S: f64 = 10.0;
/// Observed after the step, s (`--duration` changes it).
const DURATION_S: f64 = 12.0;
const STEP_NORTH_M: f64 = 10.0;
const OVERSHOOT_MAX: f64 = 0.05;
const SETTLED_BY_S: f64 = 4.0;
const BAND_CALM_M: f64 = 0.5;
const BAND_WINDY_M: f64 = 1.0;

fn hold(pos_ned_m: Vector3<f64>) -> Setpoint {
    Setpoint::Trajectory(TrajectorySetpoint::position(pos_ned_m, 0.0))
}

pub fn fly(run: &TrialRun) -> Result<TrialOutcome, String> {
    let mut f = run.flight_core(START_M)?;
    let ideal = run.setup.sensors == SensorPreset::Ideal;
    let band_m = if run.calm() {
        BAND_CALM_M
    } else {
        BAND_WINDY_M
    };
    f.sim.set_setpoint(hold(Vector3::zeros()));
    let mut gps = GpsError::default_sensors();
    let judged = |f: &super::Flight, gps: &GpsError| {
        if ideal {
            f.sim.true_state().pos_ned_m
        } else {
            gps.judged_pos_ned_m(&f.sim)
        }
    };
    let settled_s = f.start_s + SETTLE_S;
    while f.sim.time_s() < settled_s {
        f.step();
        gps.observe(&mut f.sim);
    }
    let origin = f
        .sim
        .local_origin_in_plant_ned()
        .ok_or("no position fix before the step")?;
    let target = origin + Vector3::new(STEP_NORTH_M, 0.0, 0.0);
    let start = judged(&f, &gps);
    f.sim
        .set_setpoint(hold(Vector3::new(STEP_NORTH_M, 0.0, 0.0)));
    let t0 = f.sim.time_s();
    let end = t0 + run.setup.duration_s.unwrap_or(DURATION_S);
    let (mut peak, mut aside, mut last_outside, mut peak_tilt) = (0.0f64, 0.0f64, 0.0, 0.0f64);
    let (mut sum_sq, mut n) = (0.0, 0u64);
    while f.sim.time_s() < end {
        f.step();
        gps.observe(&mut f.sim);
        let t = f.sim.time_s() - t0;
        let off = judged(&f, &gps) - target;
        peak = peak.max(off.x);
        aside = aside.max(off.y.abs());
        peak_tilt = peak_tilt.max(tilt_deg(&f.sim));
        if !off.norm().is_finite() || off.norm() > band_m {
            last_outside = t;
        }
        if t >= SETTLED_BY_S {
            sum_sq += off.norm_squared();
            n += 1;
        }
    }
    f.finish()?;
    let overshoot = peak.max(0.0) / (target - start).x;
    let mut v = Verdict::default();
    v.metric("overshoot_pct", overshoot * 100.0);
    v.metric("settling_time_s", last_outside);
    v.metric("aside_max_m", aside);
    v.metric("peak_tilt_deg", peak_tilt);
    if n > 0 {
        v.metric("tracking_rms_m", (sum_sq / n as f64).sqrt());
    }
    v.require(overshoot < OVERSHOOT_MAX, || {
        format!("overshoot {:.1} % (limit 5 %)", overshoot * 100.0)
    });
    v.require(last_outside < SETTLED_BY_S, || {
        format!("outside {band_m} m of the target at {last_outside:.2} s after the step")
    });
    Ok(v.outcome())
}
