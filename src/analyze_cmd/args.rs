//! The options of `quadsitl analyze` and its subcommands.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use crate::cli::Triple;

/// `quadsitl analyze` and its subcommands.
#[derive(Debug, Args, Clone)]
pub struct AnalyzeCommand {
    #[command(subcommand)]
    pub action: AnalyzeAction,
}

/// What to analyze.
#[derive(Debug, Subcommand, Clone)]
pub enum AnalyzeAction {
    /// The equilibrium of the full plant model in hover or in steady flight at `--velocity`:
    /// attitude, each rotor's speed (= command), thrust, collective, residual.
    Trim(PointArgs),
    /// A and B at the trim by central differences of the plant's derivative: 12 states
    /// (position NED, velocity NED, attitude error δθ in body axes, body rates), with
    /// `--motors` the rotor speeds too; inputs the rotor speed commands. The eigenvalues with
    /// what they mean, and the controllability rank.
    Linearize(LinearizeArgs),
    /// The continuous LQR gain at the trim: the CARE solved and checked, K = R⁻¹BᵀP, the
    /// closed-loop eigenvalues; `--out FILE` writes the gain file.
    Lqr(DesignArgs),
    /// The zero-order-hold model at `--rate` and the discrete LQR gain (the DARE solved and
    /// checked), with the closed-loop eigenvalue magnitudes; `--out FILE` writes the gain file.
    Discretize(DesignArgs),
    /// Gain and phase margins and crossovers of one loop on one axis, continuous and as
    /// flown (zero-order hold at `--rate`, `--delay-frames` of delay, the controllers'
    /// difference equations), from the linearized plant with the motor lag; `--out DIR` writes
    /// the Bode data as CSV and PNG; `--flown` confirms the gain margin by flight.
    Margins(MarginsArgs),
}

/// The operating point and the output form.
#[derive(Debug, Args, Clone)]
pub struct PointArgs {
    /// quad-x | hexa-x | FILE.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// Steady flight velocity N,E,D in m/s (NED); 0,0,0 is hover.
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    pub velocity: Triple,
    /// One JSON document on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `analyze linearize`.
#[derive(Debug, Args, Clone)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub point: PointArgs,
    /// Keep the rotor speeds as states behind the motor lag (inputs: the commands).
    #[arg(long)]
    pub motors: bool,
}

/// `analyze lqr` and `analyze discretize`.
#[derive(Debug, Args, Clone)]
pub struct DesignArgs {
    #[command(flatten)]
    pub lin: LinearizeArgs,
    /// Q's diagonal, one weight per state, comma-separated; default Bryson's rule on 0.5 m,
    /// 1 m/s, 0.2 rad, 1 rad/s (and 200 rad/s per rotor with `--motors`).
    #[arg(long, value_name = "DIAG", allow_hyphen_values = true)]
    pub q: Option<String>,
    /// R's diagonal, one weight per rotor command; default 1/200² (rad/s)⁻².
    #[arg(long, value_name = "DIAG", allow_hyphen_values = true)]
    pub r: Option<String>,
    /// The controller rate in Hz: the sample rate of `discretize`, and the rate a gain file
    /// from `lqr` says the gain is for.
    #[arg(long, default_value_t = workbench::analysis::discretize::DEFAULT_RATE_HZ, allow_hyphen_values = true)]
    pub rate: f64,
    /// Write the gain file (TOML) here.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `analyze margins`: which loop, on which axis.
#[derive(Debug, Args, Clone)]
pub struct MarginsArgs {
    /// quad-x | hexa-x | FILE.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// The loop broken: rate (at the torque), attitude (at the rate setpoint) or velocity (at
    /// the acceleration setpoint, around the closed attitude loop).
    #[arg(long = "loop", value_enum, default_value = "rate")]
    pub which: LoopName,
    /// The axis.
    #[arg(long, value_enum, default_value = "roll")]
    pub axis: AxisName,
    /// The controller rate in Hz (the frame rate: every loop runs once a frame).
    #[arg(long, default_value_t = workbench::analysis::discretize::DEFAULT_RATE_HZ, allow_hyphen_values = true)]
    pub rate: f64,
    /// Actuator delay in whole frames, beyond the zero-order hold.
    #[arg(long, default_value_t = 0)]
    pub delay_frames: u32,
    /// A controller parameter for this analysis, NAME=VALUE (repeatable), as on `sitl`.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub param_overrides: Vec<crate::cli::ParamOverride>,
    /// Write the Bode data here: `bode-LOOP-AXIS.csv` and `.png`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Confirm the gain margin by flight, in process (rate loop only): raise the axis's
    /// MC_xRATE_K step by step from a hover until the rate oscillates with growing amplitude.
    #[arg(long)]
    pub flown: bool,
    /// One JSON document on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `--loop`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LoopName {
    Rate,
    Attitude,
    Velocity,
}

/// `--axis`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AxisName {
    Roll,
    Pitch,
    Yaw,
}

impl AxisName {
    /// 0, 1, 2: x, y, z of the body.
    pub fn index(self) -> usize {
        match self {
            AxisName::Roll => 0,
            AxisName::Pitch => 1,
            AxisName::Yaw => 2,
        }
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        ["roll", "pitch", "yaw"][self.index()]
    }
}
