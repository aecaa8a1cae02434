//! `mission:FILE`: the plan flown by the whole vehicle from the ground, as `quadsitl fly
//! FILE --in-process` flies it, on the trial's dispersed plant. Pass: what `fly` calls
//! completed — every item reached, landed intact, disarmed, within the time limit.

use std::path::Path;

use nalgebra::Vector3;
use workbench::campaign::TrialOutcome;

use super::{TrialRun, Verdict};
use crate::cli::{FlyArgs, Speed, Triple};

pub fn fly(run: &TrialRun, file: &Path) -> Result<TrialOutcome, String> {
    let setup = run.setup;
    let w = setup.wind.mean_ned_mps;
    let args = FlyArgs {
        file: file.to_path_buf(),
        in_process: true,
        speed: Speed::Max,
        home: None,
        airframe: setup.airframe_arg.clone(),
        sensors: setup.sensors,
        wind: Triple([w.x, w.y, w.z]),
        gusts: setup.wind.gusts,
        faults: setup.faults.clone(),
        seed: run.trial.seed,
        time_limit_s: setup.duration_s,
        arm_at_s: crate::fly::ARM_AT_S,
        instance: 0,
        log: run.log_dir.map(Path::to_path_buf),
        view: None,
        controller: setup.controller.clone(),
        plant_airframe: None,
        excite: Default::default(),
    };
    let (plan, _warnings) = missions::read_file(file).map_err(|e| e.to_string())?;
    let flight = crate::fly::prepare(&args, plan)?;
    let plant_args = crate::fly::plant_args(&args, flight.home);
    let (mut plant, opts) = crate::plant_cmd::build_on(&plant_args, run.plant_airframe.clone())?;
    let (g, a) = (
        run.trial.draw.gyro_bias_radps,
        run.trial.draw.accel_bias_mps2,
    );
    plant.offset_imu_biases(&Vector3::from(g), &Vector3::from(a));
    let report = crate::fly::in_process::fly(&flight, plant, opts.frame_period_us);
    let mut v = Verdict::default();
    v.metric("sim_time_s", report.sim_time_s);
    v.metric("distance_flown_m", report.distance_flown_m);
    v.metric("energy_used_wh", report.energy_used_wh);
    v.metric("items_reached", report.items_reached.len() as f64);
    if let Some(p) = &report.path_error {
        v.metric("tracking_rms_m", p.rms_m);
        v.metric("tracking_max_m", p.max_m);
    }
    if let Some(t) = &report.touchdown {
        v.metric("touchdown_speed_mps", t.speed_mps);
        v.metric("touchdown_from_home_m", t.from_home_m);
    }
    v.require(report.completed, || {
        report
            .failure
            .clone()
            .unwrap_or_else(|| "the mission did not complete".into())
    });
    Ok(v.outcome())
}
