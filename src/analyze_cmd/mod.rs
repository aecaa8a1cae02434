//! `quadsitl analyze trim|linearize|lqr|discretize`: parses, calls `workbench::analysis`,
//! and prints text or one JSON document. Any refusal is one line and exit code 2.

mod args;
mod flown_margin;
mod json;
mod margins;
mod text;

use nalgebra::Vector3;
use workbench::analysis::design::{default_q_diag, default_r_diag, diag, parse_diag};
use workbench::analysis::discretize::zoh;
use workbench::analysis::eig::{Mode, controllability_rank, modes};
use workbench::analysis::gain_file::{self, GainFile, GainTrim, GainWeights};
use workbench::analysis::linearize::{StateSpace, linearize};
use workbench::analysis::plant_point::AnalysisPlant;
use workbench::analysis::riccati_care::{Lqr, lqr};
use workbench::analysis::riccati_dare::dlqr;
use workbench::analysis::trim::{Trim, trim};

pub use args::{AnalyzeAction, AnalyzeCommand, DesignArgs, LinearizeArgs, PointArgs};

/// The trim and what was built on it.
pub(crate) struct Point {
    pub plant: AnalysisPlant,
    pub trim: Trim,
}

/// A linear model with its modes.
pub(crate) struct Linear {
    pub ss: StateSpace,
    pub motors: bool,
    pub modes: Vec<Mode>,
    pub rank: usize,
}

/// An LQR design (continuous, or discrete at `rate_hz`).
pub(crate) struct Design {
    pub q_diag: Vec<f64>,
    pub r_diag: Vec<f64>,
    pub lqr: Lqr,
    pub rate_hz: f64,
    /// The ZOH model the discrete design used (none for the continuous one).
    pub discrete: Option<StateSpace>,
}

/// Exit code: 0 done, 2 bad input or no solution.
pub fn run(cmd: &AnalyzeCommand) -> i32 {
    let (name, result) = match &cmd.action {
        AnalyzeAction::Trim(p) => ("trim", run_trim(p)),
        AnalyzeAction::Linearize(l) => ("linearize", run_linearize(l)),
        AnalyzeAction::Lqr(d) => ("lqr", run_design(d, false)),
        AnalyzeAction::Discretize(d) => ("discretize", run_design(d, true)),
        AnalyzeAction::Margins(m) => ("margins", margins::run(m)),
    };
    match result {
        Ok(out) => {
            print!("{out}");
            0
        }
        Err(e) => {
            eprintln!("quadsitl: error: analyze {name}: {e}");
            2
        }
    }
}

fn point(p: &PointArgs) -> Result<Point, String> {
    let airframe = crate::cli::load_airframe(&p.airframe).map_err(|e| e.to_string())?;
    let plant = AnalysisPlant::new(&airframe);
    let trim = trim(&plant, Vector3::from(p.velocity.0), 0.0).map_err(|e| e.to_string())?;
    Ok(Point { plant, trim })
}

fn linear(pt: &Point, motors: bool) -> Result<Linear, String> {
    let ss = linearize(&pt.plant, &pt.trim, motors);
    let modes = modes(&ss.a, &ss.states).map_err(|e| e.to_string())?;
    let rank = controllability_rank(&ss.a, &ss.b);
    Ok(Linear {
        ss,
        motors,
        modes,
        rank,
    })
}

fn run_trim(p: &PointArgs) -> Result<String, String> {
    let pt = point(p)?;
    Ok(if p.json {
        json::trim(&pt)
    } else {
        text::trim(&pt)
    })
}

fn run_linearize(l: &LinearizeArgs) -> Result<String, String> {
    let pt = point(&l.point)?;
    let lin = linear(&pt, l.motors)?;
    Ok(if l.point.json {
        json::linearize(&pt, &lin)
    } else {
        text::linearize(&pt, &lin)
    })
}

fn run_design(d: &DesignArgs, discrete: bool) -> Result<String, String> {
    if !(d.rate.is_finite() && d.rate > 0.0) {
        return Err(format!(
            "--rate {}: the controller rate is a number of Hz above 0",
            d.rate
        ));
    }
    let pt = point(&d.lin.point)?;
    let lin = linear(&pt, d.lin.motors)?;
    let (n, m) = (lin.ss.a.nrows(), lin.ss.b.ncols());
    let q_diag = match &d.q {
        Some(t) => parse_diag("--q", t, n).map_err(|e| e.to_string())?,
        None => default_q_diag(n),
    };
    let r_diag = match &d.r {
        Some(t) => parse_diag("--r", t, m).map_err(|e| e.to_string())?,
        None => default_r_diag(m),
    };
    let (q, r) = (diag(&q_diag), diag(&r_diag));
    let (lqr, discrete) = if discrete {
        let ssd = zoh(&lin.ss, d.rate).map_err(|e| e.to_string())?;
        (
            dlqr(&ssd.a, &ssd.b, &q, &r).map_err(|e| e.to_string())?,
            Some(ssd),
        )
    } else {
        (
            lqr(&lin.ss.a, &lin.ss.b, &q, &r).map_err(|e| e.to_string())?,
            None,
        )
    };
    let design = Design {
        q_diag,
        r_diag,
        lqr,
        rate_hz: d.rate,
        discrete,
    };
    if let Some(path) = &d.out {
        let file = gain_file_of(&pt, &lin, &design).to_toml()?;
        std::fs::write(path, file).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let mut out = if d.lin.point.json {
        json::design(&pt, &lin, &design)
    } else {
        text::design(&pt, &lin, &design)
    };
    if let (Some(path), false) = (&d.out, d.lin.point.json) {
        out.push_str(&format!("gain file: {}\n", path.display()));
    }
    Ok(out)
}

fn gain_file_of(pt: &Point, lin: &Linear, d: &Design) -> GainFile {
    let q = pt.trim.attitude.quaternion();
    GainFile {
        format: gain_file::FORMAT.into(),
        version: gain_file::VERSION,
        airframe: pt.plant.airframe.name.clone(),
        discretization: if d.discrete.is_some() {
            "zoh"
        } else {
            "continuous"
        }
        .into(),
        rate_hz: d.rate_hz,
        states: lin.ss.states.clone(),
        inputs: lin.ss.inputs.clone(),
        k: rows(&d.lqr.k),
        trim: GainTrim {
            velocity_ned_mps: pt.trim.velocity_ned_mps.into(),
            attitude_wxyz: [q.w, q.i, q.j, q.k],
            rotor_radps: pt.trim.rotor_radps.clone(),
        },
        weights: GainWeights {
            q_diag: d.q_diag.clone(),
            r_diag: d.r_diag.clone(),
        },
    }
}

/// A matrix as a list of rows.
pub(crate) fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}
