//! The Riccati solvers and the ZOH against SciPy and python-control, through the committed
//! fixtures of `fixtures/make_lqr_fixtures.py` (CI never runs SciPy).

use nalgebra::DMatrix;
use serde_json::Value;
use workbench::analysis::discretize::zoh_matrices;
use workbench::analysis::riccati_care::{Lqr, lqr};
use workbench::analysis::riccati_dare::dlqr;

const FIXTURES: &str = include_str!("fixtures/lqr_fixtures.json");
/// P and K must match SciPy's to this, relative to the largest entry.
const MATCH: f64 = 1e-8;

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).expect("a list of rows");
    let (n, m) = (rows.len(), rows[0].len());
    DMatrix::from_fn(n, m, |r, c| rows[r][c])
}

fn rel(ours: &DMatrix<f64>, theirs: &DMatrix<f64>) -> f64 {
    assert_eq!(ours.shape(), theirs.shape());
    (ours - theirs).amax() / theirs.amax()
}

fn cases() -> Vec<Value> {
    let doc: Value = serde_json::from_str(FIXTURES).expect("fixtures parse");
    doc["cases"].as_array().expect("cases").clone()
}

/// The worst relative error of one solver's P and K against SciPy's and python-control's
/// over every case; `solve` gets (A, B, Q, R), with A and B read from `ab`'s keys and the
/// references from `refs` (SciPy P, SciPy K, python-control K, python-control S).
fn worst_against_references(
    ab: [&str; 2],
    refs: [&str; 4],
    solve: impl Fn(&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>) -> Lqr,
) -> f64 {
    let mut worst = 0.0_f64;
    for c in cases() {
        let (a, b, q, r) = (
            matrix(&c[ab[0]]),
            matrix(&c[ab[1]]),
            matrix(&c["q"]),
            matrix(&c["r"]),
        );
        let ours = solve(&a, &b, &q, &r);
        let mut case_worst = 0.0_f64;
        for (key, err) in [
            (refs[0], rel(&ours.p, &matrix(&c[refs[0]]))),
            (refs[1], rel(&ours.k, &matrix(&c[refs[1]]))),
            (refs[2], rel(&ours.k, &matrix(&c[refs[2]]))),
            (refs[3], rel(&ours.p, &matrix(&c[refs[3]]))),
        ] {
            assert!(err < MATCH, "{} {key}: relative error {err:.2e}", c["name"]);
            case_worst = case_worst.max(err);
        }
        println!("{}: P and K within {case_worst:.2e}", c["name"]);
        worst = worst.max(case_worst);
    }
    worst
}

#[test]
fn care_matches_scipy_and_python_control() {
    let worst = worst_against_references(
        ["a", "b"],
        ["care_p", "care_k", "control_lqr_k", "control_lqr_s"],
        |a, b, q, r| lqr(a, b, q, r).expect("CARE solves"),
    );
    println!("CARE: worst relative error against SciPy/python-control {worst:.2e}");
}

#[test]
fn zoh_matches_scipy_expm() {
    for c in cases() {
        let (a, b) = (matrix(&c["a"]), matrix(&c["b"]));
        let (phi, gamma) = zoh_matrices(&a, &b, c["dt"].as_f64().expect("dt"));
        let e_phi = rel(&phi, &matrix(&c["phi"]));
        let e_gamma = rel(&gamma, &matrix(&c["gamma"]));
        println!("{}: Φ {e_phi:.2e}, Γ {e_gamma:.2e}", c["name"]);
        assert!(
            e_phi < 1e-12 && e_gamma < 1e-12,
            "{}: Φ {e_phi:.2e}, Γ {e_gamma:.2e}",
            c["name"]
        );
    }
}

#[test]
fn dare_matches_scipy_and_python_control() {
    let worst = worst_against_references(
        ["phi", "gamma"],
        ["dare_p", "dare_k", "control_dlqr_k", "control_dlqr_s"],
        |a, b, q, r| dlqr(a, b, q, r).expect("DARE solves"),
    );
    println!("DARE: worst relative error against SciPy/python-control {worst:.2e}");
}
