//! The Riccati solvers and the ZOH against SciPy and python-control, through the committed
//! fixtures of `fixtures/make_lqr_fixtures.py` (CI never runs SciPy).

use nalgebra::DMatrix;
use serde_json::Value;
use workbench::analysis::discretize::zoh_matrices;
use workbench::analysis::riccati_care::lqr;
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

#[test]
fn care_matches_scipy_and_python_control() {
    let mut worst = 0.0_f64;
    for c in cases() {
        let (a, b, q, r) = (
            matrix(&c["a"]),
            matrix(&c["b"]),
            matrix(&c["q"]),
            matrix(&c["r"]),
        );
        let ours = lqr(&a, &b, &q, &r).unwrap_or_else(|e| panic!("{}: {e}", c["name"]));
        for (what, err) in [
            ("scipy P", rel(&ours.p, &matrix(&c["care_p"]))),
            ("scipy K", rel(&ours.k, &matrix(&c["care_k"]))),
            ("control.lqr K", rel(&ours.k, &matrix(&c["control_lqr_k"]))),
            ("control.lqr S", rel(&ours.p, &matrix(&c["control_lqr_s"]))),
        ] {
            assert!(
                err < MATCH,
                "{} {what}: relative error {err:.2e}",
                c["name"]
            );
            worst = worst.max(err);
        }
    }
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
    let mut worst = 0.0_f64;
    for c in cases() {
        let (phi, gamma, q, r) = (
            matrix(&c["phi"]),
            matrix(&c["gamma"]),
            matrix(&c["q"]),
            matrix(&c["r"]),
        );
        let ours = dlqr(&phi, &gamma, &q, &r).unwrap_or_else(|e| panic!("{}: {e}", c["name"]));
        for (what, err) in [
            ("scipy P", rel(&ours.p, &matrix(&c["dare_p"]))),
            ("scipy K", rel(&ours.k, &matrix(&c["dare_k"]))),
            (
                "control.dlqr K",
                rel(&ours.k, &matrix(&c["control_dlqr_k"])),
            ),
            (
                "control.dlqr S",
                rel(&ours.p, &matrix(&c["control_dlqr_s"])),
            ),
        ] {
            assert!(
                err < MATCH,
                "{} {what}: relative error {err:.2e}",
                c["name"]
            );
            worst = worst.max(err);
        }
    }
    println!("DARE: worst relative error against SciPy/python-control {worst:.2e}");
}
