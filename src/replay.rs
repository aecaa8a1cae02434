//! `quadsitl plant replay`: open-loop replay of rotor-speed commands through the plant
//! dynamics, for parameter identification and cross-checks against other implementations.
//!
//! Input CSV `t,w1,…,wn` (s, rad/s, physical rotor order), each row held until the next.
//! Output one row every dt from t = 0 to the last input t:
//! `t,pn,pe,pd,u,v,w,phi,theta,psi,p,q,r,w1,…,wn` (SI, radians, actual rotor speeds).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use airframe::frames::Euler;
use airframe::{Airframe, Effects, MAX_ROTORS};
use nalgebra::Vector3;
use sim_plant::dynamics::{Inputs, Model, State, derivative, rk4_step};
use sim_plant::environment::density_ratio;

use crate::init::InitOverrides;

/// One replay run.
pub struct ReplayJob {
    pub airframe: Airframe,
    pub inputs: PathBuf,
    pub out: PathBuf,
    pub dt_s: f64,
    pub init: InitOverrides,
    pub home_alt_m: f64,
    pub core: bool,
}

/// A rotor-speed command row.
#[derive(Debug, Clone, Copy)]
struct Row {
    t: f64,
    w: [f64; MAX_ROTORS],
}

/// Read and check the input CSV: header exactly `t,w1..wn`, numbers finite, t increasing.
fn read_inputs(path: &Path, rotor_count: usize) -> Result<Vec<Row>, String> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| format!("{name}: line 1: empty file, expected a header"))?;
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let expected: Vec<String> = std::iter::once("t".to_string())
        .chain((1..=rotor_count).map(|i| format!("w{i}")))
        .collect();
    for (i, want) in expected.iter().enumerate() {
        match columns.get(i) {
            Some(got) if got == want => {}
            Some(got) => {
                return Err(format!(
                    "{name}: line 1: column {}: expected {want}, got {got:?}",
                    i + 1
                ));
            }
            None => return Err(format!("{name}: line 1: missing column {want}")),
        }
    }
    if columns.len() > expected.len() {
        return Err(format!(
            "{name}: line 1: unexpected column {:?} (this airframe has {rotor_count} rotors)",
            columns[expected.len()]
        ));
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != expected.len() {
            return Err(format!(
                "{name}: line {line_no}: expected {} fields, got {}",
                expected.len(),
                cells.len()
            ));
        }
        let mut values = [0.0; MAX_ROTORS + 1];
        for (j, cell) in cells.iter().enumerate() {
            let field = &expected[j];
            let v: f64 = cell.parse().map_err(|_| {
                format!("{name}: line {line_no}: {field}: {cell:?} is not a number")
            })?;
            if !v.is_finite() {
                return Err(format!(
                    "{name}: line {line_no}: {field}: must be finite, got {cell}"
                ));
            }
            if j > 0 && v < 0.0 {
                return Err(format!(
                    "{name}: line {line_no}: {field}: rotor speed must not be negative"
                ));
            }
            values[j] = v;
        }
        let row = Row {
            t: values[0],
            w: values[1..].try_into().unwrap_or([0.0; MAX_ROTORS]),
        };
        if let Some(prev) = rows.last() {
            let prev: &Row = prev;
            if row.t <= prev.t {
                return Err(format!(
                    "{name}: line {line_no}: t: must increase (previous {})",
                    prev.t
                ));
            }
        } else if row.t != 0.0 {
            return Err(format!(
                "{name}: line {line_no}: t: the first row must be at t = 0"
            ));
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(format!("{name}: no input rows after the header"));
    }
    Ok(rows)
}

/// Run the replay; writes `out` only when the whole run succeeded.
pub fn run(job: &ReplayJob) -> Result<usize, String> {
    if !(job.dt_s.is_finite() && job.dt_s > 0.0) {
        return Err(format!(
            "--dt: must be a positive number of seconds, got {}",
            job.dt_s
        ));
    }
    if !job.home_alt_m.is_finite() {
        return Err("--home-alt: must be finite".into());
    }
    let n = job.airframe.rotor_count();
    let rows = read_inputs(&job.inputs, n)?;
    let effects = if job.core {
        Effects::CORE
    } else {
        job.airframe.effects
    };
    let model = Model::new(&job.airframe, effects);

    let mut x = State::at_rest(Vector3::new(0.0, 0.0, -10.0));
    x.rotor_radps = rows[0].w;
    job.init
        .apply(&mut x, n)
        .map_err(|e| format!("--init: {e}"))?;

    let t_end = rows[rows.len() - 1].t;
    let steps = (t_end / job.dt_s + 1e-9).floor() as usize;
    let mut out = String::with_capacity((steps + 2) * 24 * (13 + n));
    out.push_str("t,pn,pe,pd,u,v,w,phi,theta,psi,p,q,r");
    for i in 1..=n {
        let _ = write!(out, ",w{i}");
    }
    out.push('\n');

    let mut next_row = 0;
    let mut inputs = Inputs::new(rows[0].w);
    for k in 0..=steps {
        let t = k as f64 * job.dt_s;
        write_row(&mut out, t, &x, n);
        if k == steps {
            break;
        }
        // The command in force over [t, t+dt) is the last row at or before t.
        while next_row < rows.len() && rows[next_row].t <= t + 1e-9 * job.dt_s {
            inputs.rotor_cmd_radps = rows[next_row].w;
            next_row += 1;
        }
        inputs.density_ratio = if effects.density_scaling {
            density_ratio(job.home_alt_m - x.pos_ned_m.z)
        } else {
            1.0
        };
        x = rk4_step(
            &|s: &State, d: &mut State| {
                derivative(&model, s, &inputs, d);
            },
            &x,
            job.dt_s,
        );
        x.renormalize();
        if !x.is_finite() {
            return Err(format!(
                "the state became non-finite at t = {t}: inputs drive the model out of range"
            ));
        }
    }
    let tmp = job.out.with_extension("partial");
    std::fs::write(&tmp, out).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &job.out).map_err(|e| format!("{}: {e}", job.out.display()))?;
    Ok(steps + 1)
}

fn write_row(out: &mut String, t: f64, x: &State, n: usize) {
    let e = Euler::from_quaternion(&x.attitude());
    let _ = write!(out, "{t}");
    let values = [
        x.pos_ned_m.x,
        x.pos_ned_m.y,
        x.pos_ned_m.z,
        x.vel_body_mps.x,
        x.vel_body_mps.y,
        x.vel_body_mps.z,
        e.roll_rad,
        e.pitch_rad,
        e.yaw_rad,
        x.rate_body_radps.x,
        x.rate_body_radps.y,
        x.rate_body_radps.z,
    ];
    for v in values.iter().chain(x.rotor_radps[..n].iter()) {
        let _ = write!(out, ",{v}");
    }
    out.push('\n');
}
