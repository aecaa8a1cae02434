//! The LQR designs on the hover model, and each bad input refused with one line.

use nalgebra::{DMatrix, Vector3};
use workbench::analysis::AnalysisError;
use workbench::analysis::design::{default_q_diag, default_r_diag, diag};
use workbench::analysis::discretize::zoh;
use workbench::analysis::gain_file::{FORMAT, GainFile, GainTrim, GainWeights, VERSION};
use workbench::analysis::linearize::{StateSpace, linearize};
use workbench::analysis::plant_point::AnalysisPlant;
use workbench::analysis::riccati_care::{RESIDUAL_LIMIT, care_residual, lqr};
use workbench::analysis::riccati_dare::{dare_residual, dlqr};
use workbench::analysis::trim::trim;

fn hover(name: &str, motors: bool) -> StateSpace {
    let p = AnalysisPlant::new(&airframe::resolve(name).expect("built in").airframe);
    let t = trim(&p, Vector3::zeros(), 0.0).expect("hover");
    linearize(&p, &t, motors)
}

fn weights(ss: &StateSpace) -> (DMatrix<f64>, DMatrix<f64>) {
    (
        diag(&default_q_diag(ss.a.nrows())),
        diag(&default_r_diag(ss.b.ncols())),
    )
}

#[test]
fn continuous_lqr_stabilizes_every_hover_model_with_a_tiny_residual() {
    for (name, motors) in [
        ("quad-x", false),
        ("quad-x", true),
        ("hexa-x", false),
        ("hexa-x", true),
    ] {
        let ss = hover(name, motors);
        let (q, r) = weights(&ss);
        let d = lqr(&ss.a, &ss.b, &q, &r).expect("designs");
        let r_inv = r.clone().try_inverse().expect("R");
        let g = &ss.b * r_inv * ss.b.transpose();
        let res = care_residual(&ss.a, &g, &q, &d.p);
        assert!(
            res < RESIDUAL_LIMIT && (res - d.residual).abs() < 1e-15,
            "{name}: {res:.2e}"
        );
        assert!(
            d.closed_loop.iter().all(|l| l.re < -0.1),
            "{name}: {:?}",
            d.closed_loop
        );
        // P is the stabilizing solution: symmetric positive definite.
        assert!((&d.p - d.p.transpose()).amax() < 1e-12 * d.p.amax());
        assert!(
            d.p.clone().cholesky().is_some(),
            "{name}: P not positive definite"
        );
    }
}

#[test]
fn discrete_lqr_at_250_hz_keeps_every_pole_inside_the_unit_circle() {
    let ss = hover("quad-x", false);
    let (q, r) = weights(&ss);
    let ssd = zoh(&ss, 250.0).expect("zoh");
    let d = dlqr(&ssd.a, &ssd.b, &q, &r).expect("designs");
    assert!(dare_residual(&ssd.a, &ssd.b, &q, &r, &d.p) < RESIDUAL_LIMIT);
    assert!(
        d.closed_loop.iter().all(|z| z.norm() < 0.9999),
        "{:?}",
        d.closed_loop
    );
    // Sampled fast, the discrete gain approaches the continuous one; they differ at the
    // order of the fastest closed-loop pole times dt (22 s⁻¹ × 4 ms ≈ 0.09).
    let c = lqr(&ss.a, &ss.b, &q, &r).expect("designs");
    let gap = (&d.k - &c.k).amax() / c.k.amax();
    assert!(
        gap < 0.1,
        "discrete and continuous gains differ by {gap:.3}"
    );
}

fn one_line(e: &AnalysisError) -> String {
    let s = e.to_string();
    assert!(!s.contains('\n'), "{s}");
    s
}

#[test]
fn bad_weights_and_matrices_are_refused() {
    let ss = hover("quad-x", false);
    let (q, r) = weights(&ss);
    let mut q_neg = q.clone();
    q_neg[(2, 2)] = -1.0;
    let e = lqr(&ss.a, &ss.b, &q_neg, &r).unwrap_err();
    assert!(matches!(e, AnalysisError::QNotPsd(_)) && one_line(&e).contains("semidefinite"));
    let mut q_asym = q.clone();
    q_asym[(0, 1)] = 0.5;
    assert!(matches!(
        lqr(&ss.a, &ss.b, &q_asym, &r),
        Err(AnalysisError::QNotPsd(_))
    ));
    let mut r_zero = r.clone();
    r_zero[(1, 1)] = 0.0;
    let e = dlqr(&ss.a, &ss.b, &q, &r_zero).unwrap_err();
    assert!(matches!(e, AnalysisError::RNotPd(_)) && one_line(&e).contains("Cholesky"));
    let mut a_nan = ss.a.clone();
    a_nan[(4, 6)] = f64::NAN;
    let e = lqr(&a_nan, &ss.b, &q, &r).unwrap_err();
    assert_eq!(one_line(&e), "A has a non-finite entry at (4, 6)");
    let mut b_inf = ss.b.clone();
    b_inf[(5, 0)] = f64::INFINITY;
    assert!(matches!(
        dlqr(&ss.a, &b_inf, &q, &r),
        Err(AnalysisError::NonFinite { name: "B", .. })
    ));
    let e = lqr(&ss.a, &ss.b, &diag(&[1.0; 3]), &r).unwrap_err();
    assert!(matches!(e, AnalysisError::Shape { name: "Q", .. }), "{e}");
}

#[test]
fn an_unstabilizable_pair_is_refused_in_both_times() {
    // Roll of the hover model with its roll inputs removed: B restricted to collective
    // thrust and yaw leaves the lateral chain (pe, ve, δθx, p) at λ = 0 unreachable.
    let ss = hover("quad-x", false);
    let (q, r) = weights(&ss);
    let collective = DMatrix::from_fn(12, 1, |i, _| ss.b.row(i).sum());
    let e = lqr(&ss.a, &collective, &q, &diag(&[r[(0, 0)]])).unwrap_err();
    assert!(matches!(e, AnalysisError::NotStabilizable { .. }), "{e}");
    assert!(one_line(&e).contains("not stabilizable"));
    // An unstable mode no input reaches, in discrete time.
    let a = DMatrix::from_row_slice(2, 2, &[1.2, 0.0, 0.0, 0.5]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let e = dlqr(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap_err();
    assert_eq!(
        one_line(&e),
        "(A, B) is not stabilizable: the mode at λ = 1.200000 is not reachable from the inputs"
    );
    // A mode on the imaginary axis that the input misses (an undamped oscillator).
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -4.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
    let e = lqr(&a, &b, &DMatrix::identity(3, 3), &DMatrix::identity(1, 1)).unwrap_err();
    assert!(matches!(e, AnalysisError::NotStabilizable { .. }), "{e}");
}

#[test]
fn a_gain_file_round_trips_and_a_wrong_one_is_refused() {
    let g = GainFile {
        format: FORMAT.into(),
        version: VERSION,
        airframe: "quad-x".into(),
        discretization: "zoh".into(),
        rate_hz: 250.0,
        states: vec!["pn_m".into(), "vn_mps".into()],
        inputs: vec!["cmd_M1_radps".into()],
        k: vec![vec![0.1 + 0.2, -1.0 / 3.0]],
        trim: GainTrim {
            velocity_ned_mps: [0.0; 3],
            attitude_wxyz: [1.0, 0.0, 0.0, 0.0],
            rotor_radps: vec![1020.7627],
        },
        weights: GainWeights {
            q_diag: vec![4.0, 1.0],
            r_diag: vec![2.5e-5],
        },
    };
    let text = g.to_toml().expect("serializes");
    assert_eq!(GainFile::parse(&text).expect("parses"), g, "{text}");
    let bad = text.replace("version = 1", "version = 2");
    assert!(GainFile::parse(&bad).unwrap_err().contains("version 2"));
    let mut short = g.clone();
    short.k[0].pop();
    let e = GainFile::parse(&short.to_toml().expect("serializes")).unwrap_err();
    assert!(e.contains("1×2"), "{e}");
}
