//! The complementary filter's convergence (the cost of both filters per frame is a bench:
//! `cargo bench --bench closed_loop -- update_250hz`).

use super::*;

#[test]
fn complementary_filter_converges_from_30_degrees() {
    for (name, axis) in [
        ("roll", Vector3::x()),
        ("yaw", Vector3::z()),
        ("all three", Vector3::new(1.0, 1.0, 1.0)),
    ] {
        let mut synth = Synth::new(Motion::Static, Noise::default(), 13);
        let mut cf = ComplementaryFilter::new(ComplementaryParams::default());
        for _ in 0..250 * 10 {
            cf.update(&synth.step().0);
        }
        let err = UnitQuaternion::from_scaled_axis(axis.normalize() * 30f64.to_radians());
        cf.reset_attitude(err * cf.attitude().unwrap());
        let mut converged_s = None;
        for k in 0..250 * 10 {
            let (input, tr) = synth.step();
            cf.update(&input);
            let e = att_err_deg(&cf.attitude().unwrap(), &tr.att);
            let ok = e.x.abs() < 2.0 && e.y.abs() < 2.0 && e.z.abs() < 5.0;
            match (ok, converged_s) {
                (true, None) => converged_s = Some(k as f64 / 250.0),
                (false, Some(_)) => converged_s = None,
                _ => {}
            }
        }
        let e = att_err_deg(&cf.attitude().unwrap(), &synth.truth(0.0).att);
        println!(
            "complementary, 30° about {name}: converged after {converged_s:.2?} s; after 10 s {e:.3?}°"
        );
        assert!(converged_s.is_some_and(|t| t < 5.0));
    }
}
