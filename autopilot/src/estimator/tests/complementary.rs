//! The complementary filter's convergence, and the cost of both filters per frame.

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

#[test]
#[cfg_attr(debug_assertions, ignore = "timing: run with --release")]
fn cost_per_frame() {
    // 100 s of frames timed as a whole, best of 7 runs from the same warm state: the
    // machine is shared, and the best run is the one least disturbed by others.
    let mut synth = Synth::new(Motion::YawRate(0.2), Noise::default(), 21);
    let inputs: Vec<SensorInput> = (0..250 * 120).map(|_| synth.step().0).collect();
    let (warm, timed) = inputs.split_at(250 * 20);
    let mut warm_ekf = Ekf::new(EkfParams::default());
    for input in warm {
        warm_ekf.update(input);
    }
    let best_of = |f: &mut dyn FnMut()| {
        let mut times: Vec<f64> = (0..7)
            .map(|_| {
                let start = std::time::Instant::now();
                f();
                start.elapsed().as_secs_f64() * 1e6 / timed.len() as f64
            })
            .collect();
        times.sort_by(f64::total_cmp);
        (times[0], times[3])
    };
    let (ekf_best, ekf_median) = best_of(&mut || {
        let mut ekf = warm_ekf.clone();
        for input in timed {
            ekf.update(std::hint::black_box(input));
            std::hint::black_box(ekf.estimate());
        }
    });
    let (cf_best, cf_median) = best_of(&mut || {
        let mut cf = ComplementaryFilter::new(ComplementaryParams::default());
        for input in timed {
            cf.update(std::hint::black_box(input));
        }
    });
    println!(
        "cost per 250 Hz frame, averaged over 100 s: EKF + estimate() {ekf_best:.3} µs best, \
         {ekf_median:.3} µs median of 7; complementary {cf_best:.3} / {cf_median:.3} µs"
    );
    assert!(ekf_best < 2.0);
}
