//! The quantities the plots show, read from PX4 topics: north and east as logged, altitude
//! and vertical speed turned up (−z), attitude as ZYX Euler angles and rates in degrees.
//! Derived series are named `<quantity><who>_<unit>` where `<who>` is empty for the
//! estimate, `_truth` for simulation truth and `_sp` for a setpoint.

use super::frames::euler_deg;
use super::series::Series;
use super::topics::{Topics, fields};

/// Whose values a series holds, for derived names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Who {
    Estimate,
    Truth,
    Setpoint,
}

impl Who {
    fn suffix(self) -> &'static str {
        match self {
            Who::Estimate => "",
            Who::Truth => "_truth",
            Who::Setpoint => "_sp",
        }
    }
}

/// `<quantity><who>_<unit>`.
fn name(quantity: &str, who: Who, unit: &str) -> String {
    format!("{quantity}{}_{unit}", who.suffix())
}

/// North and east as logged (`topic.<n>`, `topic.<e>`) and up = −`topic.<d>` under
/// `<up>_<unit>`; each None when the log lacks it.
pub fn north_east_up(
    src: &dyn Topics,
    topic: &str,
    [n, e, d]: [&str; 3],
    up: &str,
    who: Who,
    unit: &str,
) -> [Option<Series>; 3] {
    [
        Series::raw(src, topic, n),
        Series::raw(src, topic, e),
        Series::raw(src, topic, d).map(|s| s.map(name(up, who, unit), |v| -v)),
    ]
}

/// Local position: north, east (m, as logged) and `altitude<who>_m`.
pub fn position(src: &dyn Topics, topic: &str, who: Who) -> [Option<Series>; 3] {
    north_east_up(src, topic, ["x", "y", "z"], "altitude", who, "m")
}

/// Local velocity: v_north, v_east (m/s, as logged) and `v_up<who>_mps`.
pub fn velocity(src: &dyn Topics, topic: &str, who: Who) -> [Option<Series>; 3] {
    north_east_up(src, topic, ["vx", "vy", "vz"], "v_up", who, "mps")
}

/// Roll, pitch and yaw of the quaternion `topic.<q>[0..3]` as `roll<who>_deg`,
/// `pitch<who>_deg`, `yaw<who>_deg`.
pub fn euler(src: &dyn Topics, topic: &str, q: &str, who: Who) -> [Option<Series>; 3] {
    let q_fields = [0, 1, 2, 3].map(|i| format!("{q}[{i}]"));
    let Some((t_s, [w, x, y, z])) = fields(src, topic, q_fields.each_ref().map(|s| s.as_str()))
    else {
        return [None, None, None];
    };
    let angles: Vec<[f64; 3]> = (0..t_s.len())
        .map(|i| euler_deg([w[i], x[i], y[i], z[i]]))
        .collect();
    let axes = ["roll", "pitch", "yaw"];
    std::array::from_fn(|k| {
        let values = angles.iter().map(|a| a[k]).collect();
        Some(Series::derived(
            name(axes[k], who, "deg"),
            t_s.clone(),
            values,
        ))
    })
}

/// Body rates `topic.<roll|pitch|yaw field>` (rad/s) in degrees per second, as
/// `roll_rate<who>_degps`, `pitch_rate<who>_degps`, `yaw_rate<who>_degps`.
pub fn rates_degps(
    src: &dyn Topics,
    topic: &str,
    axes: [&str; 3],
    who: Who,
) -> [Option<Series>; 3] {
    let names = ["roll_rate", "pitch_rate", "yaw_rate"];
    std::array::from_fn(|k| {
        Series::raw(src, topic, axes[k])
            .map(|s| s.map(name(names[k], who, "degps"), f64::to_degrees))
    })
}
