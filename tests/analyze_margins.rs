//! `quadsitl analyze margins` from the outside: the README's lines, the margins against the
//! flight that confirms them, what a frame of delay costs, the Bode files, and each refusal
//! as one line with exit code 2.

use std::path::Path;

use serde_json::Value;

mod common;

use common::cli::{readme_sh_lines, run_in, run_ok};
use common::{TempPath, scratch_dir};

fn readme_lines() -> Vec<String> {
    readme_sh_lines("### Loop margins: analyze margins")
}

/// A scratch directory for one test, removed on drop.
struct Scratch(TempPath);

impl Scratch {
    fn new(test: &str) -> Scratch {
        Scratch(scratch_dir(&format!("margins-{test}")))
    }

    fn dir(&self) -> &Path {
        self.0.path()
    }
}

fn json(dir: &Path, line: &str) -> Value {
    serde_json::from_str(&run_ok(dir, line)).unwrap_or_else(|e| panic!("{line}: {e}"))
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for key in path {
        x = &x[*key];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number in {v:#}"))
}

#[test]
fn the_readme_lines_run_as_written() {
    let s = Scratch::new("readme");
    let lines = readme_lines();
    assert_eq!(lines.len(), 4, "{lines:?}");
    for line in &lines {
        run_ok(s.dir(), line);
    }
    let csv = std::fs::read_to_string(s.dir().join("bode/bode-rate-roll.csv")).expect("Bode CSV");
    let png = std::fs::read(s.dir().join("bode/bode-rate-roll.png")).expect("Bode PNG");
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let mut rows = csv.lines();
    assert_eq!(
        rows.next(),
        Some("freq_hz,cont_mag_db,cont_phase_deg,disc_mag_db,disc_phase_deg")
    );
    // The sampled magnitude crosses 0 dB where the report puts the gain crossover.
    let report = json(s.dir(), "quadsitl analyze margins --delay-frames 1 --json");
    let crossover_hz = num(&report, &["sampled", "gain_crossover_hz"]);
    let points: Vec<(f64, f64)> = rows
        .filter_map(|r| {
            let c: Vec<&str> = r.split(',').collect();
            Some((c[0].parse().ok()?, c[3].parse().ok()?))
        })
        .collect();
    assert!(points.len() > 100, "{} sampled points", points.len());
    let crossing = points
        .windows(2)
        .find(|w| w[0].1 > 0.0 && w[1].1 <= 0.0)
        .expect("a 0 dB crossing in the CSV");
    assert!(
        crossing[0].0 <= crossover_hz * 1.001 && crossover_hz <= crossing[1].0 * 1.001,
        "CSV crossing {crossing:?} vs {crossover_hz} Hz"
    );
}

/// Raising the rate loop's gains until the rate oscillates with growing amplitude, in
/// flight, lands within ±2 dB of the predicted gain margin (issue 16's target): roll on
/// quad-x and hexa-x, yaw (whose loop oscillates at half the frame rate), at 500 Hz, and
/// with a frame of delay on the ESC link.
#[test]
fn the_flown_gain_margin_is_the_predicted_one() {
    let s = Scratch::new("flown");
    for line in [
        "quadsitl analyze margins --flown --json",
        "quadsitl analyze margins --flown --json --axis yaw",
        "quadsitl analyze margins --flown --json --airframe hexa-x",
        "quadsitl analyze margins --flown --json --rate 500",
        "quadsitl analyze margins --flown --json --delay-frames 1",
    ] {
        let r = json(s.dir(), line);
        let predicted = num(&r, &["sampled", "gain_margin_db"]);
        let flown = num(&r, &["flown", "gain_margin_db"]);
        println!("{line}: predicted {predicted:.2} dB, flown {flown:.2} dB");
        assert!(
            (flown - predicted).abs() <= 2.0,
            "{line}: flown {flown:.2} dB vs predicted {predicted:.2} dB"
        );
        // The steps below the margin decayed: each flown step is a real test.
        let steps = r["flown"]["steps"].as_array().unwrap();
        assert!(steps.len() > 10, "{line}: {} steps", steps.len());
        assert!(
            steps[..steps.len() - 1]
                .iter()
                .all(|s| num(s, &["growth"]) <= 1.0)
        );
    }
}

/// A frame of delay moves neither crossover's gain but takes ω_c·T of phase at the gain
/// crossover, and sampling itself costs phase against the continuous loop.
#[test]
fn delay_and_sampling_cost_what_they_should() {
    let s = Scratch::new("delay");
    let none = json(s.dir(), "quadsitl analyze margins --json");
    let one = json(s.dir(), "quadsitl analyze margins --delay-frames 1 --json");
    let f_c = num(&none, &["sampled", "gain_crossover_hz"]);
    assert!((num(&one, &["sampled", "gain_crossover_hz"]) - f_c).abs() < 1e-6 * f_c);
    let lost =
        num(&none, &["sampled", "phase_margin_deg"]) - num(&one, &["sampled", "phase_margin_deg"]);
    let expected = 360.0 * f_c * 0.004;
    assert!(
        (lost - expected).abs() < 1e-6,
        "lost {lost}°, expected {expected}°"
    );
    assert!(num(&one, &["sampled", "gain_margin_db"]) < num(&none, &["sampled", "gain_margin_db"]));
    // The rate loop, a tenth of the frame rate across, pays for the hold and the sampled
    // derivative; the outer loops, far slower, differ from continuous by less than a frame's
    // phase at their crossover (their closed inner loops differ too, either way).
    let (c, d) = (
        num(&none, &["continuous", "phase_margin_deg"]),
        num(&none, &["sampled", "phase_margin_deg"]),
    );
    assert!(
        d < c - 0.5 * expected && d > 0.0,
        "rate: continuous {c}°, sampled {d}°"
    );
    for which in ["attitude", "velocity"] {
        let r = json(
            s.dir(),
            &format!("quadsitl analyze margins --loop {which} --json"),
        );
        let (c, d) = (
            num(&r, &["continuous", "phase_margin_deg"]),
            num(&r, &["sampled", "phase_margin_deg"]),
        );
        let frame = 360.0 * num(&r, &["sampled", "gain_crossover_hz"]) * 0.004;
        assert!(
            (c - d).abs() < frame && d > 0.0,
            "{which}: continuous {c}°, sampled {d}°"
        );
    }
    // A faster loop loses less.
    let fast = json(s.dir(), "quadsitl analyze margins --rate 1000 --json");
    assert!(
        num(&fast, &["sampled", "gain_margin_db"]) > num(&none, &["sampled", "gain_margin_db"])
    );
    // Raising every rate gain by 6.02 dB (×2) takes 6.02 dB off the gain margin.
    let doubled = json(
        s.dir(),
        "quadsitl analyze margins --param MC_ROLLRATE_K=2 --json",
    );
    let taken =
        num(&none, &["sampled", "gain_margin_db"]) - num(&doubled, &["sampled", "gain_margin_db"]);
    assert!((taken - 20.0 * 2f64.log10()).abs() < 1e-6, "{taken} dB");
}

/// Two frames of ESC delay leave yaw unstable at the default gains: the analysis says so, and
/// the flight agrees.
#[test]
fn an_unstable_loop_is_named_and_flies_unstable() {
    let s = Scratch::new("unstable");
    let text = run_ok(
        s.dir(),
        "quadsitl analyze margins --axis yaw --delay-frames 2 --flown",
    );
    assert!(
        text.contains("the sampled loop is unstable at these gains"),
        "{text}"
    );
    assert!(
        text.contains("growing amplitude already at the set gains"),
        "{text}"
    );
    let stable = run_ok(
        s.dir(),
        "quadsitl analyze margins --axis yaw --delay-frames 1",
    );
    assert!(!stable.contains("unstable"), "{stable}");
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let s = Scratch::new("bad");
    let cases = [
        (
            "quadsitl analyze margins --flown --loop attitude",
            "only the rate loop",
        ),
        (
            "quadsitl analyze margins --loop velocity --axis yaw",
            "no velocity loop",
        ),
        ("quadsitl analyze margins --rate 0", "--rate 0"),
        ("quadsitl analyze margins --rate nan", "--rate NaN"),
        (
            "quadsitl analyze margins --flown --rate 300",
            "whole number of microseconds",
        ),
        (
            "quadsitl analyze margins --param MC_ROLLRATE_K=-1",
            "MC_ROLLRATE_K",
        ),
        (
            "quadsitl analyze margins --param NOPE=1",
            "unknown parameter NOPE",
        ),
        ("quadsitl analyze margins --out /proc/nope", "/proc/nope"),
        (
            "quadsitl analyze margins --airframe /nonexistent.toml",
            "/nonexistent.toml",
        ),
        ("quadsitl analyze margins --axis sideways", "sideways"),
    ];
    for (line, why) in cases {
        let o = run_in(s.dir(), line);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert_eq!(err.lines().count(), 1, "{line}: {err}");
        assert!(err.contains(why), "{line}: {err}");
        assert!(o.stdout.is_empty(), "{line}");
    }
}
