//! The LQR gain file: what `analyze lqr|discretize --out FILE` writes and an LQR flight
//! controller reads. TOML, one file per design:
//!
//! ```toml
//! format = "quadsitl-lqr-gain"   # always this
//! version = 1                    # bumped on any change a reader must know about
//! airframe = "quad-x"            # the airframe's name
//! discretization = "zoh"         # "continuous" (K of the CARE) or "zoh" (K of the DARE)
//! rate_hz = 250.0                # the controller rate the gain is for (the ZOH sample rate)
//! states = ["pn_m", …]           # the state order of K's columns (units in the names)
//! inputs = ["cmd_M1_radps", …]   # the input order of K's rows: rotor speed commands, rad/s
//! k = [[…], …]                   # K, one row per input: u = u_trim − K·(x − x_trim)
//!
//! [trim]
//! velocity_ned_mps = [0.0, 0.0, 0.0]
//! attitude_wxyz = [1.0, 0.0, 0.0, 0.0]   # body → NED
//! rotor_radps = […]                      # u_trim, in the input order
//!
//! [weights]
//! q_diag = […]                   # the design's Q and R diagonals, for the record
//! r_diag = […]
//! ```
//!
//! The state x is position NED (m), velocity NED (m/s), the attitude error δθ in body axes
//! (rad, q = q_trim ⊗ exp(δθ/2)), body rates (rad/s), then the rotor speeds when the motors
//! were states.

use serde::{Deserialize, Serialize};

/// The `format` every gain file carries.
pub const FORMAT: &str = "quadsitl-lqr-gain";
/// The schema version this code writes and reads.
pub const VERSION: u32 = 1;

/// The operating point the gain regulates about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainTrim {
    pub velocity_ned_mps: [f64; 3],
    pub attitude_wxyz: [f64; 4],
    pub rotor_radps: Vec<f64>,
}

/// The weights the gain was designed with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainWeights {
    pub q_diag: Vec<f64>,
    pub r_diag: Vec<f64>,
}

/// One gain file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainFile {
    pub format: String,
    pub version: u32,
    pub airframe: String,
    pub discretization: String,
    pub rate_hz: f64,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub k: Vec<Vec<f64>>,
    pub trim: GainTrim,
    pub weights: GainWeights,
}

impl GainFile {
    /// The file's text.
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string(self).map_err(|e| format!("the gain file does not serialize: {e}"))
    }

    /// Read and check a gain file: format and version, K's shape against the orders, the
    /// trim's rotor count, every number finite.
    pub fn parse(text: &str) -> Result<GainFile, String> {
        let g: GainFile = toml::from_str(text).map_err(|e| e.message().to_string())?;
        if g.format != FORMAT {
            return Err(format!("format is {:?}, not {FORMAT:?}", g.format));
        }
        if g.version != VERSION {
            return Err(format!("version {} is not {VERSION}", g.version));
        }
        if !matches!(g.discretization.as_str(), "continuous" | "zoh") {
            return Err(format!(
                "discretization {:?} is neither \"continuous\" nor \"zoh\"",
                g.discretization
            ));
        }
        if !(g.rate_hz.is_finite() && g.rate_hz > 0.0) {
            return Err(format!("rate_hz {} is not above 0", g.rate_hz));
        }
        if g.k.len() != g.inputs.len() || g.k.iter().any(|row| row.len() != g.states.len()) {
            return Err(format!(
                "k must be {}×{} (inputs × states)",
                g.inputs.len(),
                g.states.len()
            ));
        }
        if g.trim.rotor_radps.len() != g.inputs.len() {
            return Err(format!(
                "trim.rotor_radps has {} entries for {} inputs",
                g.trim.rotor_radps.len(),
                g.inputs.len()
            ));
        }
        let mut numbers =
            g.k.iter()
                .flatten()
                .chain(&g.trim.rotor_radps)
                .chain(&g.trim.velocity_ned_mps)
                .chain(&g.trim.attitude_wxyz);
        if numbers.any(|v| !v.is_finite()) {
            return Err("a number in k or trim is not finite".into());
        }
        Ok(g)
    }
}
