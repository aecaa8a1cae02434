//! The numerical linearization against the hover linearization derived by hand from the
//! model's equations (sim-plant's dynamics/model.rs).

use nalgebra::{DMatrix, Matrix3, Vector3};
use workbench::analysis::eig::{controllability_rank, eigenvalues};
use workbench::analysis::linearize::linearize;
use workbench::analysis::plant_point::AnalysisPlant;
use workbench::analysis::trim::trim;

/// A and B of the 12-state hover model, written out. Level, at rest, every rotor at ω_i:
/// ṗ = v; v̇ = R·F/m + g·e_D with δ(R·F) = δθ × (0, 0, −T), T = m·g, linear drag −kd·v,
/// rotor drag −c·P(Σω_i·v + ω × h), h = Σω_i·r_i; δθ̇ = ω; I·ω̇ = thrust arms, reaction
/// torques, rotational drag −C·ω, rotor-drag torques and gyroscopic −ω × (0, 0, H).
fn analytic(p: &AnalysisPlant, w: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let a = &p.airframe;
    let m = a.mass_kg;
    let g = airframe::frames::GRAVITY_MPS2;
    let kd = a.linear_drag_n_per_mps;
    let c = a.rotor.rotor_drag_ns_per_m_rad;
    let (kt, kq, jr) = (a.rotor.kt, a.rotor.kq, a.rotor.jr_kgm2);
    let omega_sum: f64 = w.iter().sum();
    let mut h = Vector3::zeros();
    let (mut szz, mut szx, mut szy, mut sxy2, mut hr) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (r, &wi) in a.rotors.iter().zip(w) {
        let x = r.position_m;
        h += x * wi;
        szz += wi * x.z * x.z;
        szx += wi * x.z * x.x;
        szy += wi * x.z * x.y;
        sxy2 += wi * (x.x * x.x + x.y * x.y);
        hr += r.spin.momentum_sign() * jr * wi;
    }
    let i_inv = a.inertia_kgm2.try_inverse().expect("inertia");
    let mut am = DMatrix::zeros(12, 12);
    for k in 0..3 {
        am[(k, 3 + k)] = 1.0;
        am[(6 + k, 9 + k)] = 1.0;
    }
    am[(3, 3)] = -(kd + c * omega_sum) / m;
    am[(4, 4)] = -(kd + c * omega_sum) / m;
    am[(5, 5)] = -kd / m;
    am[(3, 7)] = -g;
    am[(4, 6)] = g;
    // Rotor drag force −c·P(ω × h): ∂/∂ω = c·P·[h]×.
    let hx = h.cross_matrix();
    for r in 0..2 {
        for k in 0..3 {
            am[(3 + r, 9 + k)] = c * hx[(r, k)] / m;
        }
    }
    // Rotor-drag torque −c·h × P·v, written per axis.
    let tau_v = Matrix3::new(
        0.0,
        c * h.z,
        0.0,
        -c * h.z,
        0.0,
        0.0,
        c * h.y,
        -c * h.x,
        0.0,
    );
    let tau_w = -Matrix3::from_diagonal(&a.rotational_drag_nm_s_per_rad)
        - Matrix3::new(szz, 0.0, -szx, 0.0, szz, -szy, -szx, -szy, sxy2) * c
        + Matrix3::new(0.0, -hr, 0.0, hr, 0.0, 0.0, 0.0, 0.0, 0.0);
    am.view_mut((9, 3), (3, 3)).copy_from(&(i_inv * tau_v));
    am.view_mut((9, 9), (3, 3)).copy_from(&(i_inv * tau_w));
    let n = a.rotor_count();
    let mut bm = DMatrix::zeros(12, n);
    for (i, (r, &wi)) in a.rotors.iter().zip(w).enumerate() {
        bm[(5, i)] = -2.0 * kt * wi / m;
        let x = r.position_m;
        let tau = Vector3::new(
            -x.y * 2.0 * kt * wi,
            x.x * 2.0 * kt * wi,
            r.spin.yaw_torque_sign() * 2.0 * kq * wi,
        );
        bm.view_mut((9, i), (3, 1)).copy_from(&(i_inv * tau));
    }
    (am, bm)
}

#[test]
fn hover_a_and_b_match_the_hand_derivation() {
    for name in ["quad-x", "hexa-x"] {
        let p = AnalysisPlant::new(&airframe::resolve(name).expect("built in").airframe);
        let t = trim(&p, Vector3::zeros(), 0.0).expect("hover");
        let ss = linearize(&p, &t, false);
        let (a, b) = analytic(&p, &t.rotor_radps);
        // Entry by entry, to 1e-8 of the matrix's largest entry (g for A): the central
        // differences are exact for the quadratic terms and within 1e-10 for the rotation.
        let ea = (&ss.a - &a).amax() / a.amax();
        let eb = (&ss.b - &b).amax() / b.amax();
        println!("{name}: A within {ea:.2e}, B within {eb:.2e} of the hand derivation");
        assert!(ea < 1e-8, "{name}: A differs by {ea:.2e}\n{}\n{}", ss.a, a);
        assert!(eb < 1e-8, "{name}: B differs by {eb:.2e}\n{}\n{}", ss.b, b);
        // The couplings that matter, exactly: g into horizontal acceleration, the thrust
        // derivative 2·kT·ω/m, the roll arm over Ixx.
        let g = airframe::frames::GRAVITY_MPS2;
        assert!((ss.a[(3, 7)] + g).abs() < 1e-9 && (ss.a[(4, 6)] - g).abs() < 1e-9);
        let kt = p.airframe.rotor.kt;
        let w0 = t.rotor_radps[0];
        assert!((ss.b[(5, 0)] + 2.0 * kt * w0 / p.airframe.mass_kg).abs() < 1e-12);
        let y0 = p.airframe.rotors[0].position_m.y;
        let ixx = p.airframe.inertia_kgm2[(0, 0)];
        assert!((ss.b[(9, 0)] + y0 * 2.0 * kt * w0 / ixx).abs() < 1e-12);
        assert_eq!(controllability_rank(&ss.a, &ss.b), 12, "{name}");
    }
}

#[test]
fn with_the_motors_the_rotor_states_lag_by_tau_and_spin_up_torques_yaw() {
    let p = AnalysisPlant::new(&airframe::quad_x());
    let t = trim(&p, Vector3::zeros(), 0.0).expect("hover");
    let ss = linearize(&p, &t, true);
    assert_eq!(ss.a.shape(), (16, 16));
    let inv_tau = 1.0 / p.airframe.rotor.tau_motor_s;
    let izz = p.airframe.inertia_kgm2[(2, 2)];
    let jr = p.airframe.rotor.jr_kgm2;
    for (i, r) in p.airframe.rotors.iter().enumerate() {
        assert!((ss.a[(12 + i, 12 + i)] + inv_tau).abs() < 1e-9);
        assert!((ss.b[(12 + i, i)] - inv_tau).abs() < 1e-9);
        // −ḣ_r: a command step spins the rotor up and the frame the other way at once.
        let spin_up = -r.spin.momentum_sign() * jr * inv_tau / izz;
        assert!(
            (ss.b[(11, i)] - spin_up).abs() < 1e-9 * spin_up.abs(),
            "{} {}",
            ss.b[(11, i)],
            spin_up
        );
    }
    let lag = eigenvalues(&ss.a, "A").expect("eig");
    let at_lag = lag.iter().filter(|l| (l.re + inv_tau).abs() < 1e-6).count();
    assert_eq!(at_lag, 4, "{lag:?}");
    assert_eq!(controllability_rank(&ss.a, &ss.b), 16);
}

#[test]
fn rotor_drag_above_the_cg_makes_the_hover_oscillation_unstable() {
    // Forward speed → rotor drag at hubs 2 cm above the CG → nose-up moment → thrust tilts
    // back: speed stability that, through the attitude integrator, oscillates and grows
    // (the classic hover mode of helicopters).
    let mut a = airframe::quad_x();
    let p = AnalysisPlant::new(&a);
    let t = trim(&p, Vector3::zeros(), 0.0).expect("hover");
    let eig = eigenvalues(&linearize(&p, &t, false).a, "A").expect("eig");
    let unstable: Vec<_> = eig
        .iter()
        .filter(|l| l.re > 0.0 && l.im.abs() > 0.0)
        .collect();
    assert_eq!(unstable.len(), 4, "{eig:?}");
    assert!(
        unstable
            .iter()
            .all(|l| (l.re - 0.6184).abs() < 1e-3 && (l.im.abs() - 1.5454).abs() < 1e-3)
    );
    let vd_pole = -a.linear_drag_n_per_mps / a.mass_kg;
    assert!(
        eig.iter()
            .any(|l| (l.re - vd_pole).abs() < 1e-9 && l.im == 0.0)
    );
    // Without rotor drag nothing couples velocity back into attitude: no mode grows.
    a.effects.rotor_drag = false;
    let p = AnalysisPlant::new(&a);
    let t = trim(&p, Vector3::zeros(), 0.0).expect("hover");
    let eig = eigenvalues(&linearize(&p, &t, false).a, "A").expect("eig");
    assert!(eig.iter().all(|l| l.re < 1e-6), "{eig:?}");
}
