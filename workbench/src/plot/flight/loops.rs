//! `loop_rate.png`, `loop_attitude.png`, `loop_velocity.png`, `loop_position.png`: each
//! control loop's setpoint against the vehicle's response, one subplot per axis. Vertical
//! axes are drawn up (altitude, v_up) as in `states.png`.

use super::figure::{Figure, Grid, Panel, Role};
use super::quantities::{Who, euler, north_east_up, position, rates_degps, velocity};
use super::series::Series;
use super::topics::Topics;

const SETPOINT: &str = "trajectory_setpoint";

/// One loop's figure: three axes of setpoint over response; skipped when the setpoint has
/// no finite sample (the loop was never commanded, or the log lacks the topic).
fn figure(
    title: &str,
    setpoint_topic: &str,
    y_labels: [&str; 3],
    setpoint: [Option<Series>; 3],
    response: [Option<Series>; 3],
) -> Result<Figure, String> {
    if setpoint.iter().flatten().all(Series::is_empty) {
        return Err(format!("no finite {setpoint_topic} samples for this loop"));
    }
    let panels = setpoint
        .into_iter()
        .zip(response)
        .zip(y_labels)
        .map(|((sp, r), y_label)| {
            // A panel's title is its quantity: the y label without its unit.
            let axis = y_label.split(" (").next().unwrap_or(y_label);
            // The setpoint last, on top: it is drawn dashed.
            Panel::new(axis, y_label)
                .line(r, "response", Role::Estimate)
                .line(sp, "setpoint", Role::Setpoint)
        })
        .collect();
    Ok(Figure::Grid(Grid {
        title: title.into(),
        cols: 1,
        panels,
    }))
}

/// Body rates: `vehicle_rates_setpoint` against `vehicle_angular_velocity`.
pub fn rate(src: &dyn Topics) -> Result<Figure, String> {
    let topic = "vehicle_rates_setpoint";
    figure(
        "Rate loop: setpoint and response",
        topic,
        [
            "roll rate (deg/s)",
            "pitch rate (deg/s)",
            "yaw rate (deg/s)",
        ],
        rates_degps(src, topic, ["roll", "pitch", "yaw"], Who::Setpoint),
        rates_degps(
            src,
            "vehicle_angular_velocity",
            ["xyz[0]", "xyz[1]", "xyz[2]"],
            Who::Estimate,
        ),
    )
}

/// Attitude: Euler angles of `vehicle_attitude_setpoint.q_d` against `vehicle_attitude.q`.
pub fn attitude(src: &dyn Topics) -> Result<Figure, String> {
    let topic = "vehicle_attitude_setpoint";
    figure(
        "Attitude loop: setpoint and response",
        topic,
        ["roll (deg)", "pitch (deg)", "yaw (deg)"],
        euler(src, topic, "q_d", Who::Setpoint),
        euler(src, "vehicle_attitude", "q", Who::Estimate),
    )
}

/// Velocity: `trajectory_setpoint.velocity` against the local velocity estimate.
pub fn velocity_loop(src: &dyn Topics) -> Result<Figure, String> {
    let fields = ["velocity[0]", "velocity[1]", "velocity[2]"];
    figure(
        "Velocity loop: setpoint and response",
        "trajectory_setpoint.velocity",
        ["v_north (m/s)", "v_east (m/s)", "v_up (m/s)"],
        north_east_up(src, SETPOINT, fields, "v_up", Who::Setpoint, "mps"),
        velocity(src, "vehicle_local_position", Who::Estimate),
    )
}

/// Position: `trajectory_setpoint.position` against the local position estimate.
pub fn position_loop(src: &dyn Topics) -> Result<Figure, String> {
    let fields = ["position[0]", "position[1]", "position[2]"];
    figure(
        "Position loop: setpoint and response",
        "trajectory_setpoint.position",
        ["north (m)", "east (m)", "altitude (m)"],
        north_east_up(src, SETPOINT, fields, "altitude", Who::Setpoint, "m"),
        position(src, "vehicle_local_position", Who::Estimate),
    )
}
