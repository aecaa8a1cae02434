//! A campaign's identity from the command line, and back: what every trial shares, rebuilt
//! from the identity alone (the campaign's `options` spell it as the command line did), so a
//! run, a shard on another machine and `--replay K` fly the same trials.

use crate::lqr_gain::{ControllerArgs, ControllerName};
use autopilot::control::LqrGain;
use std::collections::BTreeMap;

use airframe::Airframe;
use autopilot::params::VehicleParams;
use nalgebra::Vector3;
use sim_plant::environment::{Gusts, WindConfig};
use sim_plant::sensors::SensorPreset;
use workbench::campaign::{Campaign, Dispersion, Draw};

use super::scenarios::Scenario;
use crate::cli::{MontecarloArgs, Triple};

/// The option names of a campaign's identity.
const AIRFRAME: &str = "airframe";
const SENSORS: &str = "sensors";
const WIND: &str = "wind";
const GUSTS: &str = "gusts";
const FAULTS: &str = "faults";
/// The frame rate trials fly at (`SimOptions`' default frame period).
const CONTROLLER_RATE_HZ: f64 = 250.0;
/// Present only when a campaign flies the LQR (a cascade campaign's files stay as they were).
const LQR_GAIN: &str = "lqr_gain";

/// What every trial of a campaign flies, before its draw.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    pub scenario: Scenario,
    /// The nominal airframe: the autopilot's model, and the plant's before dispersion.
    pub airframe: Airframe,
    /// `--airframe` as given (a built-in name or a file).
    pub airframe_arg: String,
    pub params: VehicleParams,
    pub sensors: SensorPreset,
    pub wind: WindConfig,
    /// `--fault` entries, as given; checked against the airframe when the setup is made.
    pub faults: Vec<String>,
    /// `--duration`, s; `None`: the scenario's own.
    pub duration_s: Option<f64>,
    /// `--controller lqr --lqr-gain FILE`, and the gain (checked for the airframe).
    pub controller: ControllerArgs,
    pub lqr_gain: Option<LqrGain>,
}

/// The campaign `args` describe, or the one-line refusal.
pub fn campaign(args: &MontecarloArgs) -> Result<Campaign, String> {
    let label = args
        .scenario
        .as_deref()
        .ok_or("--scenario is required (hover, step, attitude-recovery, mission:FILE, motor-failure, gps-loss, wind)")?;
    let scenario = Scenario::parse(label)?;
    let trials = args.trials.ok_or("--trials N is required")?;
    if trials == 0 {
        return Err("--trials: a campaign has at least one trial".into());
    }
    let dispersion = match &args.disperse {
        Some(text) => Dispersion::parse(text).map_err(|e| e.to_string())?,
        None => Dispersion::default(),
    };
    let (wind, gusts) = scenario.default_wind();
    let Triple(wind) = args.wind.unwrap_or(Triple(wind));
    let gusts = args.gusts.unwrap_or(gusts);
    let mut options = BTreeMap::new();
    options.insert(AIRFRAME.to_string(), args.airframe.clone());
    options.insert(SENSORS.to_string(), lower(args.sensors));
    options.insert(
        WIND.to_string(),
        format!("{},{},{}", wind[0], wind[1], wind[2]),
    );
    options.insert(GUSTS.to_string(), lower(gusts));
    options.insert(FAULTS.to_string(), args.faults.join(" "));
    match (&args.controller.controller, &args.controller.lqr_gain) {
        (ControllerName::Lqr, Some(path)) => {
            options.insert(LQR_GAIN.to_string(), path.display().to_string());
        }
        _ => {
            // Refused here with its reason, or nothing to record.
            args.controller.gain(
                &crate::cli::load_airframe(&args.airframe).map_err(|e| e.to_string())?,
                None,
            )?;
        }
    }
    let campaign = Campaign {
        scenario: label.to_string(),
        seed: args.seed,
        trials,
        duration_s: args.duration_s,
        dispersion,
        options,
    };
    // Everything is checked before the first trial: the airframe, the faults, the file.
    setup(&campaign)?;
    Ok(campaign)
}

/// What every trial of `campaign` shares, or why it cannot be flown (a bad option or file).
pub fn setup(campaign: &Campaign) -> Result<TrialSetup, String> {
    let option = |name: &str| {
        campaign
            .options
            .get(name)
            .map(String::as_str)
            .ok_or_else(|| format!("the campaign has no '{name}' option"))
    };
    let scenario = Scenario::parse(&campaign.scenario)?;
    let airframe = crate::cli::load_airframe(option(AIRFRAME)?).map_err(|e| e.to_string())?;
    let controller = match campaign.options.get(LQR_GAIN) {
        Some(path) => ControllerArgs {
            controller: ControllerName::Lqr,
            lqr_gain: Some(path.into()),
        },
        None => ControllerArgs::default(),
    };
    let params = VehicleParams::for_airframe(&airframe).map_err(|e| e.to_string())?;
    let sensors: SensorPreset = option(SENSORS)?
        .parse()
        .map_err(|e| format!("--sensors: {e}"))?;
    let Triple(wind) = option(WIND)?.parse().map_err(|e| format!("--wind: {e}"))?;
    let gusts: Gusts = option(GUSTS)?
        .parse()
        .map_err(|e| format!("--gusts: {e}"))?;
    let faults: Vec<String> = option(FAULTS)?
        .split_whitespace()
        .map(str::to_string)
        .collect();
    crate::plant_cmd::fault_schedule(&faults, &airframe)?;
    if let Some(d) = campaign.duration_s
        && !(d > 0.0 && d <= 3600.0)
    {
        return Err(format!(
            "--duration {d}: a trial lasts 0 < s ≤ 3600 simulated seconds"
        ));
    }
    scenario.check(&airframe)?;
    let lqr_gain = controller.gain(&airframe, Some(CONTROLLER_RATE_HZ))?;
    Ok(TrialSetup {
        scenario,
        airframe,
        airframe_arg: option(AIRFRAME)?.to_string(),
        params,
        sensors,
        wind: WindConfig {
            mean_ned_mps: Vector3::from(wind),
            gusts,
        },
        faults,
        duration_s: campaign.duration_s,
        lqr_gain,
        controller,
    })
}

/// The plant's airframe of a trial: the nominal one with the draw's factors (the biases are
/// the sensors', applied to the plant itself).
pub fn dispersed(nominal: &Airframe, draw: &Draw) -> Airframe {
    let mut a = nominal.clone();
    a.mass_kg *= draw.mass_factor;
    a.inertia_kgm2[(0, 0)] *= draw.ixx_factor;
    a.inertia_kgm2[(1, 1)] *= draw.iyy_factor;
    a.inertia_kgm2[(2, 2)] *= draw.izz_factor;
    a.rotor.kt *= draw.kt_factor;
    a.rotor.kq *= draw.kq_factor;
    a.rotor.tau_motor_s *= draw.tau_motor_factor;
    a
}

/// A clap value's name as the command line spells it (`Default` → `default`).
fn lower(value: impl std::fmt::Debug) -> String {
    format!("{value:?}").to_ascii_lowercase()
}
