//! `analyze margins`: the loop on one axis assembled from the airframe's linearized plant
//! (rotor speeds behind the motor lag), the autopilot's allocation at hover and its
//! controller parameters; `workbench::analysis::margins` does the rest.

use std::path::Path;

use autopilot::control::{Allocator, ControlParams};
use autopilot::params::ParamStore;
use nalgebra::{DVector, Vector3};
use workbench::analysis::linearize::linearize;
use workbench::analysis::margins::{
    AxisGains, AxisPlant, Loop, LoopMargins, Pid, Responses, loop_margins,
};
use workbench::analysis::plant_point::AnalysisPlant;
use workbench::analysis::trim::trim;

use super::args::{AxisName, LoopName, MarginsArgs};
use super::flown_margin::{self, FlownMargin};

/// Rows of the linearization's state (`linearize::RIGID_STATES`).
const PN_ROW: usize = 0;
const PE_ROW: usize = 1;
const VN_ROW: usize = 3;
const VE_ROW: usize = 4;
const DTHETA_X_ROW: usize = 6;
const P_ROW: usize = 9;

/// The analysis and, with `--flown`, the flight that checks it.
pub(super) struct MarginsRun {
    pub airframe: String,
    pub axis: AxisName,
    pub delay_frames: u32,
    pub margins: LoopMargins,
    pub flown: Option<FlownMargin>,
}

pub(super) fn run(args: &MarginsArgs) -> Result<String, String> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        return Err(format!(
            "--rate {}: the controller rate is a number of Hz above 0",
            args.rate
        ));
    }
    let airframe = crate::cli::load_airframe(&args.airframe).map_err(|e| e.to_string())?;
    let mut store = ParamStore::for_airframe(&airframe)
        .map_err(|e| format!("{}: [params]: {e}", args.airframe))?;
    for o in &args.param_overrides {
        store
            .set_for_run(&o.name, o.value)
            .map_err(|e| format!("--param {}={}: {e}", o.name, o.value))?;
    }
    let params = store.params().flight.clone();
    let which = match args.which {
        LoopName::Rate => Loop::Rate,
        LoopName::Attitude => Loop::Attitude,
        LoopName::Velocity => Loop::Velocity,
    };
    if which == Loop::Velocity && args.axis == AxisName::Yaw {
        return Err(
            "--loop velocity --axis yaw: yaw has no velocity loop (only roll and pitch tilt toward a velocity)"
                .into(),
        );
    }
    if args.flown && which != Loop::Rate {
        return Err(format!(
            "--flown: only the rate loop's gain margin is confirmed by flight, not the {} loop's",
            which.name()
        ));
    }
    let plant = AnalysisPlant::new(&airframe);
    let hover = trim(&plant, Vector3::zeros(), 0.0).map_err(|e| e.to_string())?;
    let ss = linearize(&plant, &hover, true);
    let ax = args.axis.index();
    let column = rotor_commands_per_torque(&airframe, hover.thrust_fraction(&plant), ax);
    let axis_plant = AxisPlant {
        b: &ss.b * column,
        a: ss.a,
        rate_row: P_ROW + ax,
        attitude_row: DTHETA_X_ROW + ax,
        velocity_row: match args.axis {
            AxisName::Roll => Some((VE_ROW, 1.0)),
            AxisName::Pitch => Some((VN_ROW, -1.0)),
            AxisName::Yaw => None,
        },
        position_row: match args.axis {
            AxisName::Roll => Some((PE_ROW, 1.0)),
            AxisName::Pitch => Some((PN_ROW, -1.0)),
            AxisName::Yaw => None,
        },
    };
    let responses =
        Responses::new(axis_plant, args.rate, args.delay_frames).map_err(|e| e.to_string())?;
    let gains = axis_gains(&params.control, args.axis);
    let margins = loop_margins(&responses, &gains, which).map_err(|e| e.to_string())?;
    let flown = if args.flown {
        Some(flown_margin::fly(
            &airframe,
            &params,
            args.axis,
            args.rate,
            args.delay_frames,
        )?)
    } else {
        None
    };
    let result = MarginsRun {
        airframe: airframe.name.clone(),
        axis: args.axis,
        delay_frames: args.delay_frames,
        margins,
        flown,
    };
    let mut out = if args.json {
        super::json::margins(&result)
    } else {
        super::text::margins(&result)
    };
    if let Some(dir) = &args.out {
        let written = write_bode(dir, &result)?;
        if !args.json {
            out.push_str(&format!("bode: {written}\n"));
        }
    }
    Ok(out)
}

/// The rotor speed commands (rad/s, M1..Mn) per unit of normalized torque on `axis`, by the
/// autopilot's own allocator at the hover collective: central differences of ω = ω_max·√t
/// (the allocation is linear in torque away from the limits, so the step size hardly
/// matters).
fn rotor_commands_per_torque(
    airframe: &airframe::Airframe,
    collective: f64,
    axis: usize,
) -> DVector<f64> {
    const H: f64 = 1e-4;
    let allocator = Allocator::new(airframe);
    let omega_max = airframe.rotor.omega_max_radps;
    let speeds = |sign: f64| {
        let mut torque = Vector3::zeros();
        torque[axis] = sign * H;
        let a = allocator.allocate(torque, collective);
        a.rotor_thrust_norm.map(|t| omega_max * t.max(0.0).sqrt())
    };
    let (up, down) = (speeds(1.0), speeds(-1.0));
    DVector::from_fn(airframe.rotor_count(), |i, _| (up[i] - down[i]) / (2.0 * H))
}

/// The controllers on `axis` as the autopilot's parameters set them.
fn axis_gains(c: &ControlParams, axis: AxisName) -> AxisGains {
    let (k, p, i, d, ff, att) = match axis {
        AxisName::Roll => (
            c.mc_rollrate_k,
            c.mc_rollrate_p,
            c.mc_rollrate_i,
            c.mc_rollrate_d,
            c.mc_rollrate_ff,
            c.mc_roll_p,
        ),
        AxisName::Pitch => (
            c.mc_pitchrate_k,
            c.mc_pitchrate_p,
            c.mc_pitchrate_i,
            c.mc_pitchrate_d,
            c.mc_pitchrate_ff,
            c.mc_pitch_p,
        ),
        AxisName::Yaw => (
            c.mc_yawrate_k,
            c.mc_yawrate_p,
            c.mc_yawrate_i,
            c.mc_yawrate_d,
            c.mc_yawrate_ff,
            c.mc_yaw_p,
        ),
    };
    AxisGains {
        rate: Pid {
            p: k * p,
            i: k * i,
            d: k * d,
            ff,
            d_cutoff_hz: c.mc_dterm_cutoff,
        },
        attitude_p: att,
        position_p: c.mpc_xy_p,
        velocity: (axis != AxisName::Yaw).then_some(Pid {
            p: c.mpc_xy_vel_p_acc,
            i: c.mpc_xy_vel_i_acc,
            d: c.mpc_xy_vel_d_acc,
            ff: 0.0,
            d_cutoff_hz: c.mpc_veld_lp,
        }),
    }
}

/// Writes `bode-LOOP-AXIS.csv` and `.png` into `dir`; returns how to name them.
fn write_bode(dir: &Path, r: &MarginsRun) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: {e}", dir.display()))?;
    let stem = format!("bode-{}-{}", r.margins.which.name(), r.axis.name());
    let csv = dir.join(format!("{stem}.csv"));
    let png = dir.join(format!("{stem}.png"));
    std::fs::write(&csv, workbench::plot::bode::csv(&r.margins))
        .map_err(|e| format!("{}: {e}", csv.display()))?;
    let title = format!(
        "{} loop, {}: L(jω) continuous and sampled at {:.0} Hz",
        r.margins.which.name(),
        r.axis.name(),
        1.0 / r.margins.period_s
    );
    workbench::plot::bode::draw(&png, &title, &r.margins)
        .map_err(|e| format!("{}: {e}", png.display()))?;
    Ok(format!("{} and {}", csv.display(), png.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use autopilot::control::Effectiveness;

    /// One unit of normalized torque, through the allocation's rotor commands and the plant's
    /// rotor derivatives, is the airframe's full-scale torque over the inertia once the
    /// rotors have settled on their commands (the normalization PX4's gains are tuned on).
    #[test]
    fn a_unit_of_torque_is_the_full_scale_torque() {
        for name in ["quad-x", "hexa-x"] {
            let airframe = airframe::resolve(name).unwrap().airframe;
            let plant = AnalysisPlant::new(&airframe);
            let hover = trim(&plant, Vector3::zeros(), 0.0).unwrap();
            let without_motors = linearize(&plant, &hover, false);
            let full_scale = Effectiveness::new(&airframe).full_scale;
            let inertia = airframe.inertia_kgm2;
            for axis in 0..3 {
                let column =
                    rotor_commands_per_torque(&airframe, hover.thrust_fraction(&plant), axis);
                let rate_dot = (&without_motors.b * &column)[P_ROW + axis];
                let want = full_scale[axis] / inertia[(axis, axis)];
                assert!(
                    (rate_dot - want).abs() < 1e-5 * want,
                    "{} axis {axis}: {rate_dot} vs {want}",
                    airframe.name
                );
            }
        }
    }
}
