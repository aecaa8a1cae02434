//! The JSON documents of `analyze --json`: matrices as lists of rows, with the state and
//! input orders named beside them.

use serde_json::{Value, json};

use super::{Design, Linear, Point, rows};

const RADPS_TO_RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

fn trim_value(pt: &Point) -> Value {
    let t = &pt.trim;
    let a = &pt.plant.airframe;
    let q = t.attitude.quaternion();
    let rotors: Vec<Value> = a
        .rotors
        .iter()
        .zip(&t.rotor_radps)
        .zip(&t.thrust_n)
        .map(|((r, &w), &f)| {
            json!({
                "name": r.name,
                "omega_radps": w,
                "rpm": w * RADPS_TO_RPM,
                "thrust_n": f,
                "command": airframe::command_from_omega(w, a.rotor.omega_min_radps, a.rotor.omega_max_radps),
            })
        })
        .collect();
    json!({
        "velocity_ned_mps": [t.velocity_ned_mps.x, t.velocity_ned_mps.y, t.velocity_ned_mps.z],
        "roll_deg": t.roll_rad.to_degrees(),
        "pitch_deg": t.pitch_rad.to_degrees(),
        "yaw_deg": t.yaw_rad.to_degrees(),
        "attitude_wxyz": [q.w, q.i, q.j, q.k],
        "rotors": rotors,
        "total_thrust_n": t.thrust_n.iter().sum::<f64>(),
        "thrust_fraction": t.thrust_fraction(&pt.plant),
        "mean_command": t.mean_command(&pt.plant),
        "residual": t.residual,
        "iterations": t.iterations,
    })
}

fn complex(z: &nalgebra::Complex<f64>) -> Value {
    json!({ "re": z.re, "im": z.im, "magnitude": z.norm() })
}

fn linear_value(lin: &Linear) -> Value {
    let modes: Vec<Value> = lin
        .modes
        .iter()
        .map(|m| {
            json!({
                "re": m.eigenvalue.re,
                "im": m.eigenvalue.im,
                "states": m.states,
                "meaning": m.meaning,
            })
        })
        .collect();
    json!({
        "motors": lin.motors,
        "velocity_frame": "ned",
        "attitude_error": "rotation vector in body axes, q = q_trim ⊗ exp(δθ/2)",
        "states": lin.ss.states,
        "inputs": lin.ss.inputs,
        "a": rows(&lin.ss.a),
        "b": rows(&lin.ss.b),
        "eigenvalues": modes,
        "controllability_rank": lin.rank,
        "state_count": lin.ss.a.nrows(),
    })
}

fn document(v: Value) -> String {
    let mut s =
        serde_json::to_string_pretty(&v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}

/// `analyze trim --json`.
pub fn trim(pt: &Point) -> String {
    document(json!({
        "command": "trim",
        "airframe": pt.plant.airframe.name,
        "trim": trim_value(pt),
    }))
}

/// `analyze linearize --json`.
pub fn linearize(pt: &Point, lin: &Linear) -> String {
    document(json!({
        "command": "linearize",
        "airframe": pt.plant.airframe.name,
        "trim": trim_value(pt),
        "model": linear_value(lin),
    }))
}

/// `analyze lqr|discretize --json`.
pub fn design(pt: &Point, lin: &Linear, d: &Design) -> String {
    let closed: Vec<Value> = d.lqr.closed_loop.iter().map(complex).collect();
    let mut v = json!({
        "command": if d.discrete.is_some() { "discretize" } else { "lqr" },
        "airframe": pt.plant.airframe.name,
        "trim": trim_value(pt),
        "model": linear_value(lin),
        "rate_hz": d.rate_hz,
        "q_diag": d.q_diag,
        "r_diag": d.r_diag,
        "states": lin.ss.states,
        "inputs": lin.ss.inputs,
        "k": rows(&d.lqr.k),
        "p": rows(&d.lqr.p),
        "riccati_residual": d.lqr.residual,
        "closed_loop_eigenvalues": closed,
    });
    if let Some(ssd) = &d.discrete {
        v["phi"] = json!(rows(&ssd.a));
        v["gamma"] = json!(rows(&ssd.b));
    }
    document(v)
}

/// `analyze margins --json`.
pub(super) fn margins(r: &super::margins::MarginsRun) -> String {
    use workbench::analysis::margins::Margins;
    let m = &r.margins;
    let side = |x: &Margins| {
        json!({
            "gain_margin_db": x.gain_margin_db,
            "phase_crossover_hz": x.phase_crossover_hz,
            "phase_margin_deg": x.phase_margin_deg,
            "gain_crossover_hz": x.gain_crossover_hz,
            "delay_margin_s": x.delay_margin_s,
        })
    };
    let flown = r.flown.as_ref().map(|f| {
        json!({
            "gain_margin_db": f.gain_margin_db(),
            "step_db": super::flown_margin::STEP_DB,
            "steps": f.steps.iter().map(|s| json!({"gain_db": s.gain_db, "growth": s.growth})).collect::<Vec<_>>(),
        })
    });
    let doc = json!({
        "airframe": r.airframe,
        "loop": m.which.name(),
        "axis": r.axis.name(),
        "rate_hz": 1.0 / m.period_s,
        "delay_frames": r.delay_frames,
        "continuous": side(&m.continuous),
        "sampled": side(&m.discrete),
        "flown": flown,
    });
    format!("{doc:#}\n")
}
