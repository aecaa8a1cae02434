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
