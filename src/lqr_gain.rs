//! `--controller lqr --lqr-gain FILE`: the gain file `quadsitl analyze lqr --out` writes,
//! checked against the vehicle it is to fly and handed to the flight core as plain numbers
//! (the autopilot never reads the workbench's format itself).

use std::path::{Path, PathBuf};

use airframe::{Airframe, MAX_ROTORS};
use autopilot::control::{LQR_STATES, LqrGain};
use clap::{Args, ValueEnum};
use nalgebra::SMatrix;
use workbench::analysis::gain_file::GainFile;
use workbench::analysis::linearize::RIGID_STATES;

/// Which law flies the trajectories.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum ControllerName {
    /// PX4's cascade: position P, velocity PID, attitude P, rate PID, allocation.
    #[default]
    Cascade,
    /// Full-state feedback near hover from `--lqr-gain`.
    Lqr,
}

/// `--controller` and `--lqr-gain`, on `sitl`, `autopilot`, `fly` and `montecarlo`.
#[derive(Debug, Args, Clone, Default)]
pub struct ControllerArgs {
    /// The law flying position and velocity setpoints: cascade | lqr (manual modes and a
    /// vehicle that lost a rotor always fly the cascade).
    #[arg(long, value_enum, default_value = "cascade")]
    pub controller: ControllerName,
    /// The gain file for `--controller lqr`, as `quadsitl analyze lqr --out` writes it.
    #[arg(long, value_name = "FILE")]
    pub lqr_gain: Option<PathBuf>,
}

impl ControllerArgs {
    /// The gain to fly, if the LQR flies; checked for `airframe`, and for `frame_rate_hz`
    /// where the caller knows the frame rate (the launcher and `fly` do; the autopilot
    /// process alone takes the frames as they come).
    pub fn gain(
        &self,
        airframe: &Airframe,
        frame_rate_hz: Option<f64>,
    ) -> Result<Option<LqrGain>, String> {
        match (self.controller, &self.lqr_gain) {
            (ControllerName::Cascade, None) => Ok(None),
            (ControllerName::Cascade, Some(p)) => Err(format!(
                "--lqr-gain {}: only --controller lqr reads a gain",
                p.display()
            )),
            (ControllerName::Lqr, None) => Err("--controller lqr needs --lqr-gain FILE".into()),
            (ControllerName::Lqr, Some(p)) => load(p, airframe, frame_rate_hz)
                .map(Some)
                .map_err(|e| format!("--lqr-gain {}: {e}", p.display())),
        }
    }

    /// The options as a child's command line repeats them (`--flag=value`).
    pub fn command_line(&self) -> Vec<std::ffi::OsString> {
        let mut out = Vec::new();
        if self.controller == ControllerName::Lqr {
            out.push("--controller=lqr".into());
        }
        if let Some(p) = &self.lqr_gain {
            let mut arg = std::ffi::OsString::from("--lqr-gain=");
            arg.push(p);
            out.push(arg);
        }
        out
    }
}

/// Reads and checks the gain file at `path`.
pub fn load(
    path: &Path,
    airframe: &Airframe,
    frame_rate_hz: Option<f64>,
) -> Result<LqrGain, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let file = GainFile::parse(&text)?;
    of_file(&file, airframe, frame_rate_hz)
}

/// The flight core's gain from a parsed file: the airframe, the state and input orders, the
/// rate and the trim must be the ones this vehicle flies.
pub fn of_file(
    file: &GainFile,
    airframe: &Airframe,
    frame_rate_hz: Option<f64>,
) -> Result<LqrGain, String> {
    if file.airframe != airframe.name {
        return Err(format!(
            "it is for airframe {:?}, not {:?}",
            file.airframe, airframe.name
        ));
    }
    if file.states.len() != LQR_STATES || file.states.iter().zip(RIGID_STATES).any(|(a, b)| a != b)
    {
        return Err(format!(
            "its states are {:?}; the autopilot flies the 12 rigid-body states {:?} (no rotor states: design without --motors)",
            file.states, RIGID_STATES
        ));
    }
    let n = airframe.rotor_count();
    let inputs: Vec<String> = (1..=n).map(|i| format!("cmd_M{i}_radps")).collect();
    if file.inputs != inputs || n > MAX_ROTORS {
        return Err(format!(
            "its inputs are {:?}; this airframe's rotors are {inputs:?}",
            file.inputs
        ));
    }
    if let Some(rate) = frame_rate_hz.filter(|r| (file.rate_hz - r).abs() > 1e-9 * r) {
        return Err(format!(
            "it is for {} Hz; this vehicle's controller runs at {rate} Hz",
            file.rate_hz
        ));
    }
    let v = file.trim.velocity_ned_mps;
    let q = file.trim.attitude_wxyz;
    let level = (q[0].abs() - 1.0).abs() < 1e-6;
    if v.iter().any(|x| x.abs() > 1e-9) || !level {
        return Err(format!(
            "it is designed at velocity {v:?} m/s, attitude {q:?}; the law flies a hover's gain (level, at rest)"
        ));
    }
    if file.trim.rotor_radps.len() != n {
        return Err(format!(
            "its trim has {} rotor speeds for {n} rotors",
            file.trim.rotor_radps.len()
        ));
    }
    let mut k = SMatrix::<f64, MAX_ROTORS, LQR_STATES>::zeros();
    for (i, row) in file.k.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            if !x.is_finite() {
                return Err(format!("k[{i}][{j}] = {x} is not a finite number"));
            }
            k[(i, j)] = x;
        }
    }
    let mut trim = [0.0; MAX_ROTORS];
    for (t, &w) in trim.iter_mut().zip(&file.trim.rotor_radps) {
        if !(w.is_finite() && w > 0.0) {
            return Err(format!("its trim rotor speed {w} rad/s is not above 0"));
        }
        *t = w;
    }
    Ok(LqrGain {
        k,
        trim_rotor_radps: trim,
        rotor_count: n,
    })
}
