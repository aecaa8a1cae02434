//! `--excite SIGNAL --axis AXES`: the identification manoeuvre's options, shared by `sitl`
//! (passed on to its autopilot), `autopilot` and `fly`, turned into the flight core's
//! [`Excitation`].

use autopilot::control::{Excitation, ExciteAxis, ExciteSignal};
use clap::{Args, ValueEnum};

/// The signal, as typed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SignalArg {
    Chirp,
    Multisine,
    Doublet,
}

/// An axis, as typed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AxisArg {
    Roll,
    Pitch,
    Yaw,
    Thrust,
}

/// The identification manoeuvre's options.
#[derive(Debug, Args, Clone, Default)]
pub struct ExciteArgs {
    /// Fly an identification manoeuvre on top of the hover: chirp | multisine | doublet,
    /// added to the rate setpoint (or the collective); the log (`--log`) then records the IMU,
    /// the motor commands and the ESC reports on every sample, for `quadsitl identify`.
    #[arg(long, value_name = "SIGNAL")]
    pub excite: Option<SignalArg>,
    /// The axes excited, one after another: roll | pitch | yaw | thrust, comma-separated.
    #[arg(
        long = "axis",
        value_name = "AXES",
        value_delimiter = ',',
        default_value = "roll",
        requires = "excite"
    )]
    pub axes: Vec<AxisArg>,
    /// When the manoeuvre starts, simulated seconds after lift-off (leave the takeoff time to
    /// finish); it is flown only while the vehicle is in the air holding a position or an
    /// attitude.
    #[arg(long = "excite-after", value_name = "S", default_value_t = 15.0, value_parser = positive_s, requires = "excite")]
    pub after_s: f64,
    /// How long each axis is excited, simulated seconds; 2 s of quiet separate the axes.
    #[arg(long = "excite-for", value_name = "S", default_value_t = 15.0, value_parser = positive_s, requires = "excite")]
    pub for_s: f64,
}

/// Quiet time between two axes' excitations, s.
const GAP_S: f64 = 2.0;

impl ExciteArgs {
    /// The flight core's excitation, or `None` without `--excite`.
    pub fn excitation(&self) -> Option<Excitation> {
        let signal = match self.excite? {
            SignalArg::Chirp => ExciteSignal::Chirp,
            SignalArg::Multisine => ExciteSignal::Multisine,
            SignalArg::Doublet => ExciteSignal::Doublet,
        };
        let axes = self
            .axes
            .iter()
            .map(|a| match a {
                AxisArg::Roll => ExciteAxis::Roll,
                AxisArg::Pitch => ExciteAxis::Pitch,
                AxisArg::Yaw => ExciteAxis::Yaw,
                AxisArg::Thrust => ExciteAxis::Thrust,
            })
            .collect();
        Some(Excitation {
            signal,
            axes,
            start_us: (self.after_s * 1e6) as u64,
            axis_duration_s: self.for_s,
            gap_s: GAP_S,
        })
    }

    /// The same options as `--flag=value` words, for a child's command line.
    pub fn to_args(&self) -> Vec<String> {
        let Some(signal) = self.excite else {
            return Vec::new();
        };
        let axes: Vec<String> = self.axes.iter().map(|a| typed(*a)).collect();
        vec![
            format!("--excite={}", typed(signal)),
            format!("--axis={}", axes.join(",")),
            format!("--excite-after={}", self.after_s),
            format!("--excite-for={}", self.for_s),
        ]
    }
}

/// A value as it is typed on the command line.
fn typed(v: impl ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_owned())
        .unwrap_or_default()
}

/// A time in seconds, finite and above zero.
fn positive_s(s: &str) -> Result<f64, String> {
    let t: f64 = s
        .trim_end_matches('s')
        .parse()
        .map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if t.is_finite() && t > 0.0 {
        Ok(t)
    } else {
        Err(format!("{s:?} must be a time above 0 s"))
    }
}
