//! `motor-failure`: the whole vehicle started 15 m up and holding loses a motor
//! (`motor1-off@10` unless `--fault` says otherwise) and flies on until it disarms. Pass (as
//! `assert_landed_under_control` for a quad): a touchdown under 1.5 m/s, at rest upright
//! (under 10°), disarmed, the thrust axis within 45° of vertical in the air.

use workbench::campaign::TrialOutcome;

use super::{TrialRun, Verdict, tilt_deg};

const START_M: f64 = 15.0;
const DEFAULT_FAULT: &str = "motor1-off@10";
/// Until the vehicle disarms, or this long, s (`--duration` changes it).
const DURATION_S: f64 = 60.0;
const TOUCHDOWN_MAX_MPS: f64 = 1.5;
const UPRIGHT_DEG: f64 = 10.0;
const AIR_TILT_MAX_DEG: f64 = 45.0;

pub fn fly(run: &TrialRun) -> Result<TrialOutcome, String> {
    let mut f = run.vehicle(START_M, &[DEFAULT_FAULT])?;
    let end = run.end_s(&f, DURATION_S);
    let (mut peak_tilt, mut detected_s, mut drop_1s) = (0.0f64, None, 0.0f64);
    let mut alt_at_detection = None;
    let mut disarmed_s = None;
    while f.sim.time_s() < end {
        let notices = f.step();
        let t = f.sim.time_s();
        if detected_s.is_none() && notices.iter().any(|n| n.text.contains("lost at")) {
            detected_s = Some(t);
            alt_at_detection = Some(-f.sim.true_state().pos_ned_m.z);
        }
        let truth = f.sim.truth();
        // The height kept through the switch to three rotors: lost in the first second.
        if let (Some(t0), Some(alt0)) = (detected_s, alt_at_detection)
            && t - t0 <= 1.0
        {
            drop_1s = drop_1s.max(alt0 + truth.state.pos_ned_m.z);
        }
        if !truth.in_contact {
            peak_tilt = peak_tilt.max(tilt_deg(&f.sim));
        }
        if !f.sim.vehicle_mut().expect("the whole vehicle").armed() {
            disarmed_s = Some(t);
            break;
        }
    }
    let truth = f.sim.truth();
    let final_tilt = tilt_deg(&f.sim);
    f.finish()?;
    let touchdown = truth.last_touchdown.map(|t| t.vel_ned_mps.z);
    let mut v = Verdict::default();
    v.metric("peak_tilt_deg", peak_tilt);
    v.metric("final_tilt_deg", final_tilt);
    v.metric("altitude_lost_1s_m", drop_1s);
    if let Some(t) = detected_s {
        v.metric("detected_at_s", t);
    }
    if let Some(s) = touchdown {
        v.metric("touchdown_speed_mps", s);
    }
    v.require(
        touchdown.is_some_and(|s| s < TOUCHDOWN_MAX_MPS),
        || match touchdown {
            Some(s) => format!("touched down at {s:.2} m/s (limit 1.5 m/s)"),
            None => "did not touch down".into(),
        },
    );
    v.require(final_tilt < UPRIGHT_DEG, || {
        format!("at rest {final_tilt:.0}° from upright")
    });
    v.require(peak_tilt < AIR_TILT_MAX_DEG, || {
        format!("tilted {peak_tilt:.0}° in the air")
    });
    v.require(disarmed_s.is_some(), || "did not disarm".into());
    Ok(v.outcome())
}
