//! `quadsitl analyze` from the outside: the executable's text and JSON, the gain file, and
//! each refusal as one line with exit code 2.

mod common;

use std::path::PathBuf;
use std::process::Output;

use common::cli::{readme_sh_lines, run_in};
use serde_json::Value;

/// The README's `analyze` lines, exactly as written there (the workbench section's first
/// `sh` block), run in a scratch directory, so `--out` writes beside nothing else.
fn readme_lines() -> Vec<String> {
    readme_sh_lines("## The control engineer's workbench: analyze")
}

/// A scratch directory for one test, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Scratch {
        let p =
            std::env::temp_dir().join(format!("quadsitl-{}-analyze-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("scratch directory");
        Scratch(p)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn ok(dir: &std::path::Path, line: &str) -> String {
    let o = run_in(dir, line);
    assert!(
        o.status.success(),
        "{line}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout(&o)
}

fn json(dir: &std::path::Path, line: &str) -> Value {
    serde_json::from_str(&ok(dir, line)).unwrap_or_else(|e| panic!("{line}: {e}"))
}

/// The number after `label` on the line that starts with it.
fn figure(text: &str, label: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no {label:?} line in\n{text}"));
    line[label.len()..]
        .split_whitespace()
        .next()
        .and_then(|w| w.trim_end_matches(',').parse().ok())
        .unwrap_or_else(|| panic!("no number in {line:?}"))
}

#[test]
fn the_readme_lines_run_as_written() {
    let s = Scratch::new("readme");
    let lines = readme_lines();
    assert_eq!(lines.len(), 6, "{lines:?}");
    for line in &lines {
        ok(&s.0, line);
    }
    let gain = std::fs::read_to_string(s.0.join("quad-x-lqr.toml")).expect("gain file written");
    let g = workbench::analysis::gain_file::GainFile::parse(&gain).expect("gain file reads back");
    assert_eq!(
        (g.airframe.as_str(), g.k.len(), g.k[0].len()),
        ("quad-x", 4, 12)
    );
    assert_eq!(g.discretization, "continuous");
    assert_eq!(g.rate_hz, 250.0);
}

#[test]
fn trim_text_and_json_hold_the_equilibrium() {
    let s = Scratch::new("trim");
    let text = ok(&s.0, "quadsitl analyze trim");
    assert!(figure(&text, "residual:") < 1e-10, "{text}");
    let w = figure(&text, "rotor M1:");
    assert!((w - 1020.76).abs() < 0.01, "hover speed {w}");
    let doc = json(&s.0, "quadsitl analyze trim --velocity 5,0,0 --json");
    let t = &doc["trim"];
    assert!(t["residual"].as_f64().unwrap() < 1e-10);
    let pitch = t["pitch_deg"].as_f64().unwrap();
    assert!((-13.3..-12.3).contains(&pitch), "pitch {pitch}");
    let rotors = t["rotors"].as_array().unwrap();
    assert_eq!(rotors.len(), 4);
    let rpm = rotors[0]["rpm"].as_f64().unwrap();
    let radps = rotors[0]["omega_radps"].as_f64().unwrap();
    assert!((rpm - radps * 60.0 / std::f64::consts::TAU).abs() < 1e-9);
}

#[test]
fn linearize_reports_modes_and_full_controllability() {
    let s = Scratch::new("linearize");
    let text = ok(&s.0, "quadsitl analyze linearize");
    assert!(text.contains("controllability rank: 12 of 12"), "{text}");
    assert!(text.contains("position integrator") || text.contains("attitude/position integrator"));
    let doc = json(&s.0, "quadsitl analyze linearize --motors --json");
    let m = &doc["model"];
    assert_eq!(m["controllability_rank"], 16);
    assert_eq!(m["states"].as_array().unwrap().len(), 16);
    assert_eq!(m["inputs"][0], "cmd_M1_radps");
    assert_eq!(m["velocity_frame"], "ned");
    let a = m["a"].as_array().unwrap();
    assert_eq!(a.len(), 16);
    // Row vn, column δθy: −g (tilt into horizontal acceleration).
    assert!((a[3][7].as_f64().unwrap() + 9.80665).abs() < 1e-9);
    let eig = m["eigenvalues"].as_array().unwrap();
    let zeros = eig
        .iter()
        .filter(|e| e["re"] == 0.0 && e["im"] == 0.0)
        .count();
    let lag = eig
        .iter()
        .filter(|e| (e["re"].as_f64().unwrap() + 40.0).abs() < 1e-6)
        .count();
    assert_eq!((zeros, lag), (4, 4), "{eig:?}");
}

#[test]
fn lqr_and_discretize_give_stabilizing_gains() {
    let s = Scratch::new("lqr");
    let text = ok(&s.0, "quadsitl analyze lqr");
    assert!(
        figure(
            &text,
            "continuous algebraic Riccati equation: relative residual"
        ) < 1e-9
    );
    let doc = json(&s.0, "quadsitl analyze lqr --json");
    assert!(doc["riccati_residual"].as_f64().unwrap() < 1e-9);
    let cl = doc["closed_loop_eigenvalues"].as_array().unwrap();
    assert_eq!(cl.len(), 12);
    assert!(cl.iter().all(|e| e["re"].as_f64().unwrap() < 0.0), "{cl:?}");
    assert_eq!(doc["k"].as_array().unwrap().len(), 4);
    let doc = json(&s.0, "quadsitl analyze discretize --json");
    assert_eq!(doc["rate_hz"], 250.0);
    assert!(doc["riccati_residual"].as_f64().unwrap() < 1e-9);
    let cl = doc["closed_loop_eigenvalues"].as_array().unwrap();
    assert!(
        cl.iter().all(|e| e["magnitude"].as_f64().unwrap() < 1.0),
        "{cl:?}"
    );
    assert_eq!(doc["phi"].as_array().unwrap().len(), 12);
    let out = ok(&s.0, "quadsitl analyze discretize --rate 500 --out d.toml");
    assert!(out.contains("zero-order hold at 500 Hz"));
    let g = std::fs::read_to_string(s.0.join("d.toml")).expect("written");
    let g = workbench::analysis::gain_file::GainFile::parse(&g).expect("reads back");
    assert_eq!((g.discretization.as_str(), g.rate_hz), ("zoh", 500.0));
}

/// quad-x with every rotor on the x axis: no roll authority at all.
fn inline_airframe(dir: &std::path::Path) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/airframe/airframes/quad-x.toml"
    ))
    .expect("quad-x.toml");
    let text = text
        .replace("name = \"quad-x\"", "name = \"inline\"")
        .replace("y_m = 0.120208", "y_m = 0.0")
        .replace("y_m = -0.120208", "y_m = 0.0");
    let p = dir.join("inline.toml");
    std::fs::write(&p, text).expect("write");
    p
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let s = Scratch::new("bad");
    let inline = inline_airframe(&s.0);
    let inline = inline.to_string_lossy();
    let twelve_ones = "1,1,1,1,1,1,1,1,1,1,1";
    let cases = [
        (
            "quadsitl analyze trim --velocity 150,0,0".to_string(),
            "beyond 80°",
        ),
        (
            "quadsitl analyze lqr --velocity 0,0,70".to_string(),
            "push down",
        ),
        (
            format!("quadsitl analyze lqr --q -1,{twelve_ones}"),
            "not positive semidefinite",
        ),
        (
            "quadsitl analyze lqr --r 1,0,1,1".to_string(),
            "not positive definite",
        ),
        (
            format!("quadsitl analyze discretize --q nan,{twelve_ones}"),
            "non-finite",
        ),
        (
            "quadsitl analyze lqr --r 1,1".to_string(),
            "the model needs 4",
        ),
        ("quadsitl analyze discretize --rate 0".to_string(), "--rate"),
        (
            format!("quadsitl analyze lqr --airframe {inline}"),
            "not stabilizable",
        ),
        (
            format!("quadsitl analyze discretize --airframe {inline}"),
            "not stabilizable",
        ),
        (
            "quadsitl analyze trim --airframe /nonexistent.toml".to_string(),
            "/nonexistent.toml",
        ),
        ("quadsitl analyze trim --velocity 1,2".to_string(), "three"),
    ];
    for (line, why) in cases {
        let o = run_in(&s.0, &line);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert_eq!(err.lines().count(), 1, "{line}: {err}");
        assert!(err.contains(why), "{line}: {err}");
        assert!(o.stdout.is_empty(), "{line}: {}", stdout(&o));
    }
    // The inline frame still trims and linearizes: its rank says what is missing.
    let text = ok(
        &s.0,
        &format!("quadsitl analyze linearize --airframe {inline}"),
    );
    let rank = figure(&text, "controllability rank:");
    assert!(rank < 12.0, "{text}");
}
