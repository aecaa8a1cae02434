//! The text reports of `analyze`: what an engineer reads at a terminal.

use std::fmt::Write;

use nalgebra::DMatrix;

use super::{Design, Linear, Point};

const RADPS_TO_RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

fn trim_text(out: &mut String, pt: &Point) {
    let t = &pt.trim;
    let a = &pt.plant.airframe;
    let v = t.velocity_ned_mps;
    let _ = writeln!(
        out,
        "airframe {}: trim at velocity N,E,D = {},{},{} m/s",
        a.name, v.x, v.y, v.z
    );
    let _ = writeln!(
        out,
        "attitude: roll {:.4}°, pitch {:.4}°, yaw {:.4}°",
        t.roll_rad.to_degrees(),
        t.pitch_rad.to_degrees(),
        t.yaw_rad.to_degrees()
    );
    for ((r, &w), &f) in a.rotors.iter().zip(&t.rotor_radps).zip(&t.thrust_n) {
        let _ = writeln!(
            out,
            "rotor {}: {:.3} rad/s = {:.1} rpm, thrust {:.4} N",
            r.name,
            w,
            w * RADPS_TO_RPM,
            f
        );
    }
    let _ = writeln!(
        out,
        "collective: total thrust {:.4} N = {:.4} of full thrust; mean command u {:.4}",
        t.thrust_n.iter().sum::<f64>(),
        t.thrust_fraction(&pt.plant),
        t.mean_command(&pt.plant)
    );
    let _ = writeln!(
        out,
        "residual: {:.3e} (largest |derivative| of any dynamic state; {} Newton steps)",
        t.residual, t.iterations
    );
}

fn matrix(out: &mut String, title: &str, m: &DMatrix<f64>, rows: &[String], cols: &[String]) {
    let _ = writeln!(
        out,
        "{title} (rows: {}; columns: {})",
        rows.len(),
        cols.len()
    );
    let _ = write!(out, "{:>14}", "");
    for c in cols {
        let _ = write!(out, " {:>12}", short(c));
    }
    out.push('\n');
    for (i, r) in rows.iter().enumerate() {
        let _ = write!(out, "{:>14}", short(r));
        for j in 0..m.ncols() {
            let _ = write!(out, " {:>12.5e}", m[(i, j)]);
        }
        out.push('\n');
    }
}

/// Names without their units, so columns stay narrow (the units are in the JSON).
fn short(name: &str) -> String {
    name.chars().take(12).collect()
}

fn linear_text(out: &mut String, lin: &Linear) {
    let n = lin.ss.a.nrows();
    let _ = writeln!(
        out,
        "states ({n}): {} — velocity NED, attitude error δθ in body axes{}",
        lin.ss.states.join(" "),
        if lin.motors {
            ", rotor speeds behind the motor lag"
        } else {
            "; rotor speed = command (motor lag folded out)"
        }
    );
    let _ = writeln!(
        out,
        "inputs ({}): {}",
        lin.ss.inputs.len(),
        lin.ss.inputs.join(" ")
    );
    matrix(out, "A", &lin.ss.a, &lin.ss.states, &lin.ss.states);
    matrix(out, "B", &lin.ss.b, &lin.ss.states, &lin.ss.inputs);
    let _ = writeln!(out, "eigenvalues of A:");
    for m in &lin.modes {
        let _ = writeln!(
            out,
            "  {:>+12.6} {:>+12.6}i  {}  [{}]",
            m.eigenvalue.re,
            m.eigenvalue.im,
            m.meaning,
            m.states.join(" ")
        );
    }
    let _ = writeln!(out, "controllability rank: {} of {n}", lin.rank);
}

/// `analyze trim`.
pub fn trim(pt: &Point) -> String {
    let mut out = String::new();
    trim_text(&mut out, pt);
    out
}

/// `analyze linearize`.
pub fn linearize(pt: &Point, lin: &Linear) -> String {
    let mut out = String::new();
    trim_text(&mut out, pt);
    linear_text(&mut out, lin);
    out
}

/// `analyze lqr|discretize`.
pub fn design(pt: &Point, lin: &Linear, d: &Design) -> String {
    let mut out = String::new();
    trim_text(&mut out, pt);
    let n = lin.ss.a.nrows();
    let _ = writeln!(out, "states ({n}): {}", lin.ss.states.join(" "));
    let _ = writeln!(
        out,
        "inputs ({}): {}",
        lin.ss.inputs.len(),
        lin.ss.inputs.join(" ")
    );
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6e}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let _ = writeln!(out, "Q diagonal: {}", fmt(&d.q_diag));
    let _ = writeln!(out, "R diagonal: {}", fmt(&d.r_diag));
    match &d.discrete {
        Some(ssd) => {
            let _ = writeln!(
                out,
                "zero-order hold at {} Hz (dt = {:.6e} s)",
                d.rate_hz,
                1.0 / d.rate_hz
            );
            matrix(&mut out, "Phi", &ssd.a, &ssd.states, &ssd.states);
            matrix(&mut out, "Gamma", &ssd.b, &ssd.states, &ssd.inputs);
            let _ = writeln!(
                out,
                "discrete algebraic Riccati equation: relative residual {:.3e}",
                d.lqr.residual
            );
        }
        None => {
            let _ = writeln!(
                out,
                "continuous algebraic Riccati equation: relative residual {:.3e}",
                d.lqr.residual
            );
        }
    }
    matrix(
        &mut out,
        "K (u = u_trim − K·x)",
        &d.lqr.k,
        &lin.ss.inputs,
        &lin.ss.states,
    );
    let _ = writeln!(out, "closed-loop eigenvalues:");
    for l in &d.lqr.closed_loop {
        if d.discrete.is_some() {
            let _ = writeln!(
                out,
                "  {:>+12.8} {:>+12.8}i  |z| {:.8}",
                l.re,
                l.im,
                l.norm()
            );
        } else {
            let _ = writeln!(out, "  {:>+12.6} {:>+12.6}i", l.re, l.im);
        }
    }
    out
}

/// `analyze margins`: the two columns side by side, then the flight's figure if flown.
pub(super) fn margins(r: &super::margins::MarginsRun) -> String {
    use workbench::analysis::margins::Margins;
    let m = &r.margins;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "airframe {}: {} loop, {} axis, at hover; controller at {:.0} Hz, {} frame(s) of delay",
        r.airframe,
        m.which.name(),
        r.axis.name(),
        1.0 / m.period_s,
        r.delay_frames
    );
    let _ = writeln!(out, "{:<24}{:>12}{:>12}", "", "continuous", "sampled");
    type Figure = fn(&Margins) -> Option<f64>;
    let rows: [(&str, Figure); 5] = [
        ("gain margin (dB)", |x| x.gain_margin_db),
        ("phase crossover (Hz)", |x| x.phase_crossover_hz),
        ("phase margin (°)", |x| x.phase_margin_deg),
        ("gain crossover (Hz)", |x| x.gain_crossover_hz),
        ("delay margin (ms)", |x| x.delay_margin_s.map(|s| s * 1e3)),
    ];
    let cell = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v:.2}"));
    for (name, get) in rows {
        let _ = writeln!(
            out,
            "{name:<24}{:>12}{:>12}",
            cell(get(&m.continuous)),
            cell(get(&m.discrete))
        );
    }
    for (name, side) in [("continuous", &m.continuous), ("sampled", &m.discrete)] {
        if side.phase_margin_deg.is_some_and(|p| p < 0.0) {
            let _ = writeln!(
                out,
                "the {name} loop is unstable at these gains: its phase margin is negative"
            );
        }
    }
    if let Some(f) = &r.flown {
        let last = f.steps.last().map_or(0.0, |s| s.gain_db);
        match f.gain_margin_db() {
            Some(g) => {
                let _ = writeln!(
                    out,
                    "flown: gain margin {g:.2} dB (the {} rate gains ×{:.3}: decaying up to {:.2} dB, growing at {last:.2} dB); predicted {} dB, difference {}",
                    r.axis.name(),
                    10f64.powf(g / 20.0),
                    last - super::flown_margin::STEP_DB,
                    cell(m.discrete.gain_margin_db),
                    m.discrete
                        .gain_margin_db
                        .map_or("none".into(), |p| format!("{:+.2} dB", g - p)),
                );
            }
            None if f.steps.len() == 1 => {
                let _ = writeln!(
                    out,
                    "flown: the vehicle oscillates with growing amplitude already at the set gains (this loop or another is unstable as set)"
                );
            }
            None => {
                let _ = writeln!(
                    out,
                    "flown: no growing oscillation up to {last:.2} dB above the set gains"
                );
            }
        }
    }
    out
}
