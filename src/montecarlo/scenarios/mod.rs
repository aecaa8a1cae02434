//! The scenarios a campaign flies: each its setup, its pass criteria (those of the
//! flight-core tests it comes from) and its figures. One file per scenario; what they share
//! — the trial's simulator, its log, the verdict — is here.

mod attitude_recovery;
mod gps_loss;
mod hover;
mod mission;
mod motor_failure;
mod step;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use airframe::Airframe;
use autopilot::commander::Notice;
use nalgebra::Vector3;
use sim_plant::environment::{Gusts, WindConfig};
use sim_plant::faults::FaultSchedule;
use sim_plant::sensors::SensorConfig;
use workbench::campaign::{Trial, TrialOutcome};

use super::setup::{TrialSetup, dispersed};
use crate::flight_log::files::{self, LogFiles};
use crate::flight_log::{FlightLog, LogStart};
use crate::sim::{Sim, SimOptions};

/// What a campaign flies.
#[derive(Debug, Clone, PartialEq)]
pub enum Scenario {
    /// Hold a hover from 10 m up, whole vehicle: within 1 m.
    Hover,
    /// A 10 m step north from a settled hover, flight core: overshoot < 5 %, settled by 4 s.
    Step,
    /// Recover from a 60° upset in a hover, flight core: level within 2 s, < 2 m lost.
    AttitudeRecovery,
    /// A mission file flown by the whole vehicle from the ground: completed, landed intact.
    Mission(PathBuf),
    /// A motor lost in a 15 m hold, whole vehicle: a landing under 1.5 m/s, upright.
    MotorFailure,
    /// GPS lost in a 15 m hold, whole vehicle: height kept within 1 m, a landing under 1 m/s.
    GpsLoss,
    /// Hold a hover in 5 m/s of wind and moderate gusts, whole vehicle: within 3 m.
    Wind,
}

impl Scenario {
    /// The scenario `label` names, or a refusal naming it.
    pub fn parse(label: &str) -> Result<Scenario, String> {
        Ok(match label {
            "hover" => Scenario::Hover,
            "step" => Scenario::Step,
            "attitude-recovery" => Scenario::AttitudeRecovery,
            "motor-failure" => Scenario::MotorFailure,
            "gps-loss" => Scenario::GpsLoss,
            "wind" => Scenario::Wind,
            _ => match label.strip_prefix("mission:") {
                Some(file) if !file.is_empty() => Scenario::Mission(PathBuf::from(file)),
                _ => {
                    return Err(format!(
                        "--scenario '{label}': unknown (hover, step, attitude-recovery, \
                         mission:FILE, motor-failure, gps-loss, wind)"
                    ));
                }
            },
        })
    }

    /// The wind and gusts the scenario flies in unless `--wind` and `--gusts` say otherwise.
    pub fn default_wind(&self) -> ([f64; 3], Gusts) {
        match self {
            // The flight-quality tests' windy case: 5 m/s toward the east, moderate gusts.
            Scenario::Wind => ([0.0, 5.0, 0.0], Gusts::Moderate),
            _ => ([0.0; 3], Gusts::None),
        }
    }

    /// Refuses what the scenario cannot fly: a mission file that does not read.
    pub fn check(&self, _airframe: &Airframe) -> Result<(), String> {
        if let Scenario::Mission(file) = self {
            let (plan, _) = missions::read_file(file).map_err(|e| e.to_string())?;
            if plan.mission.items.is_empty() {
                return Err(format!("{}: the mission has no items", file.display()));
            }
        }
        Ok(())
    }

    /// Flies `trial` of `setup`, its ULog into `log_dir` if given.
    pub fn fly(setup: &TrialSetup, trial: &Trial, log_dir: Option<&Path>) -> TrialOutcome {
        let plant_airframe = dispersed(&setup.airframe, &trial.draw);
        let run = TrialRun {
            setup,
            trial,
            plant_airframe,
            log_dir,
        };
        let result = match &setup.scenario {
            Scenario::Hover => hover::fly(&run, hover::HOVER_BOUND_M),
            Scenario::Wind => hover::fly(&run, hover::WIND_BOUND_M),
            Scenario::Step => step::fly(&run),
            Scenario::AttitudeRecovery => attitude_recovery::fly(&run),
            Scenario::Mission(file) => mission::fly(&run, file),
            Scenario::MotorFailure => motor_failure::fly(&run),
            Scenario::GpsLoss => gps_loss::fly(&run),
        };
        result.unwrap_or_else(|why| TrialOutcome {
            passed: false,
            reason: Some(why),
            metrics: BTreeMap::new(),
        })
    }
}

/// Simulated time the estimator may take to align while the plant is held, s.
const ESTIMATED_WITHIN_S: f64 = 15.0;

/// One trial being set up: the campaign's setup, the trial, its plant.
pub(super) struct TrialRun<'a> {
    setup: &'a TrialSetup,
    trial: &'a Trial,
    plant_airframe: Airframe,
    log_dir: Option<&'a Path>,
}

impl TrialRun<'_> {
    /// The trial's faults: `--fault` when given, else the scenario's own `defaults`.
    fn faults(&self, defaults: &[&str]) -> Result<FaultSchedule, String> {
        let given: Vec<String> = if self.setup.faults.is_empty() {
            defaults.iter().map(|s| s.to_string()).collect()
        } else {
            self.setup.faults.clone()
        };
        crate::plant_cmd::fault_schedule(&given, &self.plant_airframe)
    }

    fn options(&self, start_altitude_m: f64, faults: FaultSchedule) -> SimOptions {
        SimOptions {
            sensors: SensorConfig::preset(self.setup.sensors),
            start_altitude_m: Some(start_altitude_m),
            faults,
            wind: self.setup.wind,
            ..SimOptions::default()
        }
    }

    /// The whole vehicle, `start_altitude_m` up, holding (started in the air), let go once
    /// its estimate is valid ([`Sim::hold_until_estimated`]).
    fn vehicle(&self, start_altitude_m: f64, faults: &[&str]) -> Result<Flight, String> {
        let options = self.options(start_altitude_m, self.faults(faults)?);
        let sim = Sim::with_vehicle(
            &self.plant_airframe,
            &self.setup.airframe,
            self.setup.params.clone(),
            self.trial.seed,
            options,
        );
        self.let_go(self.flight(sim)?)
    }

    /// Lets the held plant go once the estimate is valid (the log sees the held frames:
    /// they are part of the trial).
    fn let_go(&self, mut f: Flight) -> Result<Flight, String> {
        let valid = match &mut f.log {
            Some(log) => f.sim.hold_until_estimated_with(ESTIMATED_WITHIN_S, log),
            None => f.sim.hold_until_estimated(ESTIMATED_WITHIN_S),
        };
        if !valid {
            return Err(format!("no valid estimate within {ESTIMATED_WITHIN_S} s"));
        }
        f.start_s = f.sim.time_s();
        Ok(f)
    }

    /// The flight core alone on its setpoints, `start_altitude_m` up.
    fn flight_core(&self, start_altitude_m: f64) -> Result<Flight, String> {
        let options = self.options(start_altitude_m, self.faults(&[])?);
        let sim = Sim::with_options(
            &self.plant_airframe,
            &self.setup.airframe,
            self.setup.params.flight.clone(),
            self.trial.seed,
            options,
        );
        self.let_go(self.flight(sim)?)
    }

    fn flight(&self, mut sim: Sim) -> Result<Flight, String> {
        if let Some(gain) = &self.setup.lqr_gain {
            sim.fly_lqr(gain.clone());
        }
        let (g, a) = (
            self.trial.draw.gyro_bias_radps,
            self.trial.draw.accel_bias_mps2,
        );
        sim.plant_mut()
            .offset_imu_biases(&Vector3::from(g), &Vector3::from(a));
        let log = match self.log_dir {
            Some(dir) => Some(open_log(dir, self.setup, &sim)?),
            None => None,
        };
        let start_s = sim.time_s();
        Ok(Flight { sim, log, start_s })
    }

    /// When the scenario's flight `f` ends, s of simulated time: `--duration` (else
    /// `default_s`) after it began.
    fn end_s(&self, f: &Flight, default_s: f64) -> f64 {
        f.start_s + self.setup.duration_s.unwrap_or(default_s)
    }

    /// Whether the air is calm (no mean wind, no gusts).
    fn calm(&self) -> bool {
        let WindConfig {
            mean_ned_mps,
            gusts,
        } = self.setup.wind;
        mean_ned_mps == Vector3::zeros() && gusts == Gusts::None
    }
}

/// A trial's simulator and, on a replay with `--log`, its ULog.
pub(super) struct Flight {
    sim: Sim,
    log: Option<FlightLog>,
    /// When the scenario's flight began (the plant let go, or the hold after a takeoff), s
    /// of simulated time: `--duration` counts from here.
    start_s: f64,
}

impl Flight {
    /// One frame, logged when there is a log; the vehicle's notices of the frame (taken,
    /// and logged), none for a bare flight core.
    fn step(&mut self) -> Vec<Notice> {
        match &mut self.log {
            Some(log) => self.sim.step_with(log),
            None => self.sim.step(),
        }
        let Some(v) = self.sim.vehicle_mut() else {
            return Vec::new();
        };
        let notices = v.take_notices();
        if let Some(log) = &mut self.log {
            for n in &notices {
                log.notice(v.time_us(), n);
            }
        }
        notices
    }

    /// Closes the log, if any.
    fn finish(self) -> Result<(), String> {
        match self.log {
            Some(log) => log.close().map(|_| ()),
            None => Ok(()),
        }
    }
}

/// The ULog of a replayed trial in `dir`, named as `fly --log` names its files.
fn open_log(dir: &Path, setup: &TrialSetup, sim: &Sim) -> Result<FlightLog, String> {
    let unix_s = files::unix_now_s();
    let file = LogFiles::create_in(dir, 0, unix_s)?.ulog;
    let store = autopilot::params::ParamStore::new(setup.params.clone());
    FlightLog::create(
        &file,
        &LogStart {
            system_id: crate::ports::system_id(0),
            airframe_name: &setup.airframe.name,
            rotor_count: setup.airframe.rotors.len(),
            params: &store,
            unix_us: unix_s * 1_000_000,
            start_us: (sim.time_s() * 1e6) as u64,
        },
    )
}

/// A trial's figures and the criteria it failed, becoming its outcome.
#[derive(Debug, Default)]
pub(super) struct Verdict {
    metrics: BTreeMap<String, f64>,
    failed: Vec<String>,
}

impl Verdict {
    fn metric(&mut self, name: &str, value: f64) {
        self.metrics.insert(name.to_string(), value);
    }

    /// Records `why` as a failed criterion unless `ok`.
    fn require(&mut self, ok: bool, why: impl FnOnce() -> String) {
        if !ok {
            self.failed.push(why());
        }
    }

    fn outcome(self) -> TrialOutcome {
        TrialOutcome {
            passed: self.failed.is_empty(),
            reason: (!self.failed.is_empty()).then(|| self.failed.join("; ")),
            metrics: self.metrics,
        }
    }
}

/// The true angle of the thrust axis from vertical, deg.
fn tilt_deg(sim: &Sim) -> f64 {
    crate::fly::tilt_deg(&sim.true_state().attitude())
}
