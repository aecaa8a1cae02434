//! Accuracy on clean motions: alignment, convergence, biases, GPS tracking, baro.

use super::*;

/// Hover-like figures of a static run (the issue's §1 targets, on synthetic data).
struct HoverFigures {
    roll_pitch_deg: f64,
    yaw_deg: f64,
    vel_mps: f64,
    alt_m: f64,
    horiz_m: f64,
    raw_horiz_m: f64,
    smoothing: f64,
}

/// 60 s at rest after 10 s of settling, judged against the truth.
fn hover_figures(noise: Noise, seed: u64) -> HoverFigures {
    let mut ekf = Ekf::new(EkfParams::default());
    let mut synth = Synth::new(Motion::Static, noise, seed);
    run(&mut ekf, &mut synth, 10.0, |_, _, _| {});
    let [
        mut rp,
        mut yaw,
        mut vel,
        mut alt,
        mut hz,
        mut raw,
        mut d_est,
        mut d_raw,
    ] = std::array::from_fn(|_| Rms::default());
    let mut last: Option<(Vector3<f64>, Vector3<f64>)> = None;
    run(&mut ekf, &mut synth, 60.0, |est, tr, input| {
        let e = att_err_deg(&est.attitude, &tr.att);
        rp.add(e.x);
        rp.add(e.y);
        yaw.add(e.z);
        vel.add((est.vel_ned_mps - tr.vel).norm());
        alt.add(est.pos_ned_m.z - tr.pos.z);
        let est_ned = pos_from_home(est);
        hz.add((est_ned - tr.pos).xy().norm());
        if let Some(g) = input.gps {
            let fix_ned = DEFAULT_HOME.ned_to(&Geodetic {
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
                alt_amsl_m: g.alt_amsl_m,
            });
            raw.add((fix_ned - tr.pos).xy().norm());
            if let Some((pe, pr)) = last {
                d_est.add((est_ned - pe).xy().norm());
                d_raw.add((fix_ned - pr).xy().norm());
            }
            last = Some((est_ned, fix_ned));
        }
    });
    HoverFigures {
        roll_pitch_deg: rp.get(),
        yaw_deg: yaw.get(),
        vel_mps: vel.get(),
        alt_m: alt.get(),
        horiz_m: hz.get(),
        raw_horiz_m: raw.get(),
        smoothing: d_raw.get() / d_est.get(),
    }
}

#[test]
fn hover_figures_meet_the_issue_targets() {
    for seed in [1, 2, 3] {
        let f = hover_figures(Noise::default(), seed);
        println!(
            "seed {seed}: roll/pitch {:.3}° yaw {:.3}° vel {:.3} m/s alt {:.3} m horiz {:.3} m \
             (raw fixes {:.3} m) smoothing {:.1}×",
            f.roll_pitch_deg, f.yaw_deg, f.vel_mps, f.alt_m, f.horiz_m, f.raw_horiz_m, f.smoothing
        );
        assert!(f.roll_pitch_deg < 0.5 && f.yaw_deg < 2.0);
        assert!(f.vel_mps < 0.2 && f.alt_m < 0.3);
        assert!(f.horiz_m <= f.raw_horiz_m && f.smoothing >= 3.0);
        let w = hover_figures(Noise::white_gps(), seed);
        println!(
            "seed {seed}, white GPS error: horiz {:.3} m (raw {:.3} m)",
            w.horiz_m, w.raw_horiz_m
        );
        assert!(w.horiz_m < 0.5);
    }
}

#[test]
fn aligns_within_half_a_second_and_flags_honestly() {
    let mut ekf = Ekf::new(EkfParams::default());
    let mut synth = Synth::new(Motion::Static, Noise::default(), 7);
    // Synthetic time starts at 1 s: no GPS for the first 3 s of the run.
    synth.gps_outage_s = Some((0.0, 4.0));
    let (mut att_valid_s, mut first) = (None, None::<Estimate>);
    run(&mut ekf, &mut synth, 2.9, |est, tr, _| {
        if est.flags.attitude_valid && att_valid_s.is_none() {
            att_valid_s = Some(est.time_us as f64 * 1e-6 - 1.0);
            let e = att_err_deg(&est.attitude, &tr.att);
            println!(
                "attitude valid after {:.3} s, error {e:.3?}°",
                att_valid_s.unwrap()
            );
            first = Some(*est);
        }
    });
    assert!(att_valid_s.is_some_and(|t| t < 0.5));
    let est = ekf.estimate();
    // No GPS yet: level and heading, baro height, but no horizontal position.
    assert!(est.flags.attitude_valid && est.flags.alt_valid && !est.flags.horiz_pos_valid);
    assert!(est.origin.is_none());
    run(&mut ekf, &mut synth, 1.0, |_, _, _| {});
    let est = ekf.estimate();
    assert!(est.flags.horiz_pos_valid && est.flags.velocity_valid && est.origin.is_some());
    let e = att_err_deg(&first.unwrap().attitude, &UnitQuaternion::identity());
    assert!(e.xy().amax() < 1.0 && e.z.abs() < 3.0, "{e:?}");
}

#[test]
fn converges_from_a_30_degree_attitude_error() {
    let axes = [
        ("roll", Vector3::x()),
        ("pitch", Vector3::y()),
        ("yaw", Vector3::z()),
        ("all three", Vector3::new(1.0, 1.0, 1.0)),
        ("-roll-yaw", Vector3::new(-1.0, 0.0, -1.0)),
    ];
    for (name, axis) in axes {
        let mut synth = Synth::new(Motion::Static, Noise::default(), 11);
        let mut ekf = settled(EkfParams::default(), &mut synth, 10.0);
        let err = UnitQuaternion::from_scaled_axis(axis.normalize() * 30f64.to_radians());
        ekf.reset_attitude(err * ekf.estimate().attitude, 0.6);
        let start = ekf.estimate().time_us;
        let mut converged_us = None;
        run(&mut ekf, &mut synth, 10.0, |est, tr, _| {
            let e = att_err_deg(&est.attitude, &tr.att);
            let ok = e.x.abs() < 2.0 && e.y.abs() < 2.0 && e.z.abs() < 5.0;
            match (ok, converged_us) {
                (true, None) => converged_us = Some(est.time_us - start),
                (false, Some(_)) => converged_us = None,
                _ => {}
            }
        });
        let t = converged_us.map(|us| us as f64 * 1e-6);
        let e = att_err_deg(&ekf.estimate().attitude, &synth.truth(0.0).att);
        println!(
            "30° about {name}: converged (roll/pitch < 2°, yaw < 5°, for good) after {t:.2?} s; after 10 s {e:.3?}°"
        );
        assert!(t.is_some_and(|t| t < 5.0));
    }
}

#[test]
fn estimates_an_injected_gyro_bias() {
    let deg = std::f64::consts::PI / 180.0;
    let bias = Vector3::new(0.5, -0.3, 0.4) * deg;
    let noise = Noise {
        gyro_bias: bias,
        ..Noise::default()
    };
    let mut synth = Synth::new(Motion::YawRate(10.0 * deg), noise, 5);
    let ekf = settled(EkfParams::default(), &mut synth, 60.0);
    let est = ekf.estimate();
    let err = (est.gyro_bias - bias) / deg;
    let att = att_err_deg(&est.attitude, &synth.truth(est.time_us as f64 * 1e-6).att);
    println!(
        "gyro bias {:.4?} °/s, error {err:.4?} °/s, attitude error {att:.3?}°",
        est.gyro_bias / deg
    );
    assert!(err.amax() < 0.03, "{err:?}");
    let mut cf = ComplementaryFilter::new(ComplementaryParams::default());
    let mut synth = Synth::new(Motion::Static, noise, 5);
    for _ in 0..250 * 120 {
        cf.update(&synth.step().0);
    }
    let cf_err = (cf.gyro_bias() - bias) / deg;
    println!("complementary filter: bias error {cf_err:.4?} °/s after 120 s");
    assert!(cf_err.amax() < 0.05);
}

#[test]
fn tracks_gps_at_constant_velocity_at_the_delayed_horizon() {
    let v = Vector3::new(5.0, 3.0, -0.5);
    let mut figures = Vec::new();
    for delay_ms in [100.0, 0.0] {
        let params = EkfParams {
            gps_delay_ms: delay_ms,
            ..EkfParams::default()
        };
        let mut synth = Synth::new(Motion::Velocity(v), Noise::white_gps(), 3);
        let mut ekf = settled(params, &mut synth, 10.0);
        let (mut vel, mut pos) = (Rms::default(), Rms::default());
        run(&mut ekf, &mut synth, 60.0, |est, tr, _| {
            vel.add((est.vel_ned_mps - tr.vel).norm());
            pos.add((pos_from_home(est) - tr.pos).xy().norm());
        });
        println!(
            "5.8 m/s, data 100 ms late, EKF2_GPS_DELAY {delay_ms} ms: velocity {:.3} m/s, horizontal {:.3} m",
            vel.get(),
            pos.get()
        );
        figures.push((vel.get(), pos.get()));
    }
    assert!(figures[0].0 < 0.1 && figures[0].1 < 0.5);
    // Ignoring the delay puts the estimate about v·delay = 0.58 m behind.
    assert!(figures[1].1 > 2.0 * figures[0].1);
}

#[test]
fn tracks_a_constant_yaw_rate_at_every_hil_rate() {
    for rate_hz in [250, 500, 1000] {
        let mut synth = Synth::new(Motion::YawRate(30f64.to_radians()), Noise::default(), 9);
        synth.rate_hz = rate_hz;
        let mut ekf = settled(EkfParams::default(), &mut synth, 10.0);
        let mut cf = ComplementaryFilter::new(ComplementaryParams::default());
        let (mut rp, mut yaw, mut cf_dev) = (Rms::default(), Rms::default(), Rms::default());
        let frames = 60 * rate_hz as usize;
        for _ in 0..frames {
            let (input, tr) = synth.step();
            ekf.update(&input);
            cf.update(&input);
            let est = ekf.estimate();
            let e = att_err_deg(&est.attitude, &tr.att);
            rp.add(e.x.hypot(e.y));
            yaw.add(e.z);
            if let Some(q) = cf.attitude() {
                cf_dev.add(q.angle_to(&est.attitude).to_degrees());
            }
        }
        println!(
            "30 °/s yaw at {rate_hz} Hz: roll/pitch {:.3}° yaw {:.3}° RMS; complementary vs EKF {:.3}° RMS",
            rp.get(),
            yaw.get(),
            cf_dev.get()
        );
        assert!(rp.get() < 0.5 && yaw.get() < 2.0 && cf_dev.get() < 2.0);
    }
}

#[test]
fn learns_a_baro_offset_while_climbing() {
    let noise = Noise {
        baro_offset_m: 20.0,
        ..Noise::default()
    };
    let mut synth = Synth::new(Motion::Velocity(Vector3::new(0.0, 0.0, -1.0)), noise, 4);
    let mut ekf = settled(EkfParams::default(), &mut synth, 10.0);
    // Heights are compared as climbs since the start of the window: the local datum is the
    // first fix, reached while already climbing, the truth's is home.
    let (mut alt, mut datum) = (Rms::default(), None);
    run(&mut ekf, &mut synth, 50.0, |est, tr, _| {
        let d = est.pos_ned_m.z - tr.pos.z;
        alt.add(d - *datum.get_or_insert(d));
    });
    let est = ekf.estimate();
    let amsl = est.origin.unwrap().alt_amsl_m - est.pos_ned_m.z;
    let truth_amsl = DEFAULT_HOME.alt_amsl_m - synth.truth(est.time_us as f64 * 1e-6).pos.z;
    println!(
        "baro +20 m, climbing 1 m/s to 60 m: offset {:.2} m, climb error {:.3} m RMS, AMSL error {:.2} m \
         (the first fix's)",
        est.baro_offset_m,
        alt.get(),
        amsl - truth_amsl
    );
    // The offset is known to the GPS's vertical accuracy (epv 2.2 m) from the origin on.
    assert!((est.baro_offset_m - 20.0).abs() < 3.0);
    assert!(alt.get() < 0.3 && est.flags.alt_valid);
}

#[test]
fn aligns_tilted_and_facing_south_east() {
    let mut synth = Synth::new(Motion::Static, Noise::default(), 17);
    synth.att0 = Euler {
        roll_rad: 8f64.to_radians(),
        pitch_rad: -5f64.to_radians(),
        yaw_rad: 135f64.to_radians(),
    }
    .to_quaternion();
    let mut ekf = Ekf::new(EkfParams::default());
    let mut at_valid = None;
    run(&mut ekf, &mut synth, 10.0, |est, tr, _| {
        if est.flags.attitude_valid && at_valid.is_none() {
            at_valid = Some(att_err_deg(&est.attitude, &tr.att));
        }
    });
    let est = ekf.estimate();
    let after = att_err_deg(&est.attitude, &synth.att0);
    println!(
        "on an 8°/5° slope facing 135°: error when valid {at_valid:.3?}°, after 10 s {after:.3?}°"
    );
    let first = at_valid.unwrap();
    assert!(first.xy().amax() < 1.0 && first.z.abs() < 3.0);
    assert!(after.xy().amax() < 0.5 && after.z.abs() < 2.0);
}
