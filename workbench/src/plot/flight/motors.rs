//! `motors.png`: what the mixer asked of each motor (`actuator_motors.control[i]`, 0..1)
//! above what each rotor turned (`esc_status.esc[i].esc_rpm`).

use super::figure::{Figure, Grid, Panel, Role};
use super::series::Series;
use super::topics::{Topics, last_finite};

/// `actuator_motors` has twelve control channels; unused ones are NaN.
const MOTOR_CHANNELS: usize = 12;
/// `esc_status` reports up to eight ESCs.
const ESC_CHANNELS: usize = 8;

/// Motor commands and rotor speeds, or why neither can be drawn.
pub fn figure(src: &dyn Topics) -> Result<Figure, String> {
    let mut commands = Panel::new("motor commands", "command (0 to 1)");
    for i in 0..MOTOR_CHANNELS {
        let series = Series::raw(src, "actuator_motors", &format!("control[{i}]"));
        commands = commands.line(series, &format!("motor {}", i + 1), Role::Channel(i));
    }
    // Channels past esc_count are not ESCs; without the count, every channel logged.
    let escs = last_finite(src, "esc_status", "esc_count")
        .map_or(ESC_CHANNELS, |n| (n.max(0.0) as usize).min(ESC_CHANNELS));
    let mut speeds = Panel::new("rotor speeds", "speed (rpm)");
    for i in 0..escs {
        let series = Series::raw(src, "esc_status", &format!("esc[{i}].esc_rpm"));
        speeds = speeds.line(series, &format!("rotor {}", i + 1), Role::Channel(i));
    }
    if commands.lines.is_empty() && speeds.lines.is_empty() {
        return Err("no finite actuator_motors.control or esc_status.esc_rpm samples".into());
    }
    Ok(Figure::Grid(Grid {
        title: "Motors: commands and rotor speeds".into(),
        cols: 1,
        panels: vec![commands, speeds],
    }))
}
