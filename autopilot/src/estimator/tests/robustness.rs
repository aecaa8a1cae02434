//! Robustness: outliers, GPS loss, determinism and an hour of covariance health.

use super::*;

#[test]
fn rejects_and_counts_a_50_m_gps_jump() {
    let mut synth = Synth::new(Motion::Static, Noise::default(), 8);
    synth.gps_jump = Some((30.0, 32.0, Vector3::new(50.0, 0.0, 0.0)));
    let mut ekf = settled(EkfParams::default(), &mut synth, 29.0);
    let before = ekf.estimate().pos_ned_m;
    let mut moved: f64 = 0.0;
    run(&mut ekf, &mut synth, 10.0, |est, _, _| {
        moved = moved.max((est.pos_ned_m - before).xy().norm())
    });
    let est = ekf.estimate();
    println!(
        "50 m jump for 2 s: rejected {:?}, largest horizontal move {moved:.3} m, still valid: {}",
        est.rejected, est.flags.horiz_pos_valid
    );
    assert_eq!(est.rejected.gps_pos, 20);
    assert_eq!(est.rejected.gps_vel, 0);
    assert!(moved < 0.5 && est.flags.horiz_pos_valid);
}

#[test]
fn dead_reckons_through_gps_loss_and_recovers() {
    let mut synth = Synth::new(
        Motion::Velocity(Vector3::new(2.0, 1.0, 0.0)),
        Noise::default(),
        6,
    );
    synth.gps_outage_s = Some((31.0, 121.0));
    let mut ekf = settled(EkfParams::default(), &mut synth, 30.0);
    let (mut invalid_at, mut last_sigma, mut monotonic) = (None, 0.0, true);
    let mut worst: f64 = 0.0;
    run(&mut ekf, &mut synth, 90.0, |est, tr, _| {
        // Sampled once a second: between fixes of other sensors σ may dip by correlation.
        let sigma = est.pos_sigma_m.x.max(est.pos_sigma_m.y);
        if est.time_us.is_multiple_of(1_000_000) {
            monotonic &= sigma >= last_sigma;
            last_sigma = sigma;
        }
        worst = worst.max((pos_from_home(est) - tr.pos).xy().norm());
        if !est.flags.horiz_pos_valid && invalid_at.is_none() {
            invalid_at = Some(est.time_us as f64 * 1e-6 - 31.0);
        }
    });
    let lost = ekf.estimate();
    // After 90 s of dead reckoning P spans ~10 decades and must still be SPD.
    let (min_eig, asym, chol) = spd_figures(ekf.covariance());
    assert!(min_eig > 0.0 && asym == 0.0 && chol, "{min_eig} {asym}");
    let mut valid_again = None;
    let mut err_after = Rms::default();
    run(&mut ekf, &mut synth, 10.0, |est, tr, _| {
        if est.flags.horiz_pos_valid && valid_again.is_none() {
            valid_again = Some(est.time_us as f64 * 1e-6 - 121.0);
        }
        if est.time_us > 126_000_000 {
            err_after.add((pos_from_home(est) - tr.pos).xy().norm());
        }
    });
    println!(
        "GPS lost 90 s at 2.2 m/s: position invalid after {invalid_at:.2?} s (σ bound {} m), \
         σ after 90 s {:.1} m, worst error {worst:.2} m; valid again {valid_again:.2?} s after \
         the first fix, then {:.2} m RMS",
        EkfParams::default().hpos_valid_sigma,
        last_sigma,
        err_after.get()
    );
    assert!(monotonic && invalid_at.is_some_and(|t| t > 3.0 && t < 60.0));
    assert!(!lost.flags.horiz_pos_valid && lost.flags.attitude_valid);
    assert!(worst < 3.0 * last_sigma);
    assert!(valid_again.is_some_and(|t| t < 1.0) && err_after.get() < 2.0);
}

#[test]
fn is_deterministic() {
    let go = || {
        let mut synth = Synth::new(Motion::YawRate(0.3), Noise::default(), 42);
        let ekf = settled(EkfParams::default(), &mut synth, 20.0);
        (ekf.estimate(), *ekf.covariance())
    };
    assert!(go() == go());
}

/// The symmetric part's smallest eigenvalue and the largest asymmetry of P.
fn spd_figures(p: &crate::estimator::Cov) -> (f64, f64, bool) {
    let asym = (p - p.transpose()).amax();
    let eig = p.symmetric_eigenvalues();
    (eig.min(), asym, p.cholesky().is_some())
}

#[test]
#[cfg_attr(debug_assertions, ignore = "900k frames: run with --release")]
fn covariance_stays_spd_over_one_hour() {
    let mut synth = Synth::new(Motion::Static, Noise::default(), 12);
    let mut ekf = Ekf::new(EkfParams::default());
    let mut worst = (f64::INFINITY, 0.0_f64, true);
    for minute in 0..60 {
        run(&mut ekf, &mut synth, 60.0, |_, _, _| {});
        let (min_eig, asym, chol) = spd_figures(ekf.covariance());
        worst = (worst.0.min(min_eig), worst.1.max(asym), worst.2 && chol);
        if minute % 20 == 19 {
            let est = ekf.estimate();
            let e = att_err_deg(&est.attitude, &synth.truth(0.0).att);
            println!(
                "{} min: smallest eigenvalue {min_eig:.3e}, asymmetry {asym:.1e}, attitude error {e:.3?}°, σ pos {:.3?} m",
                minute + 1,
                est.pos_sigma_m
            );
        }
    }
    let est = ekf.estimate();
    println!(
        "1 h: worst smallest eigenvalue {:.3e}, worst asymmetry {:.1e}, Cholesky always: {}",
        worst.0, worst.1, worst.2
    );
    assert!(worst.0 > 0.0 && worst.1 == 0.0 && worst.2);
    assert!(est.flags.attitude_valid && est.flags.horiz_pos_valid && est.flags.alt_valid);
}
