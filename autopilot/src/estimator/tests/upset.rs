//! Attitude faults: a gross attitude error the gyro never saw, found by the field's
//! direction (or by GPS velocity where the field is blind to it) and recovered from; and
//! never found where there is none.

use super::*;

/// The upset happens this long after the start, s (synthetic time starts at 1 s).
const UPSET_S: f64 = 10.0;

/// What one upset did: detected and converged (attitude error < 3° for good) after the
/// upset, s; faults counted; the attitude error 0.5 s after the upset, degrees.
struct UpsetFigures {
    detected_s: Option<f64>,
    converged_s: Option<f64>,
    faults: u32,
    err_at_0_5_s: f64,
}

/// A hover upset by `rot` (NED) at [`UPSET_S`], run for 5 s after it.
fn upset(rot: UnitQuaternion<f64>, noise: Noise, seed: u64) -> UpsetFigures {
    let at_s = 1.0 + UPSET_S;
    let mut synth = Synth::new(Motion::Upset { at_s, rot }, noise, seed);
    let mut ekf = settled(EkfParams::default(), &mut synth, UPSET_S);
    assert_eq!(ekf.estimate().attitude_faults, 0);
    let (mut detected_s, mut converged_s, mut err_at_0_5_s) = (None, None, f64::NAN);
    run(&mut ekf, &mut synth, 5.0, |est, tr, _| {
        let since = est.time_us as f64 * 1e-6 - at_s;
        let err = est.attitude.angle_to(&tr.att).to_degrees();
        if since < 0.0 {
            return;
        }
        if est.attitude_fault && detected_s.is_none() {
            detected_s = Some(since);
        }
        if err_at_0_5_s.is_nan() && since >= 0.5 {
            err_at_0_5_s = err;
        }
        match (err < 3.0, converged_s) {
            (true, None) => converged_s = Some(since),
            (false, Some(_)) => converged_s = None,
            _ => {}
        }
    });
    UpsetFigures {
        detected_s,
        converged_s,
        faults: ekf.estimate().attitude_faults,
        err_at_0_5_s,
    }
}

#[test]
fn finds_and_recovers_from_a_60_degree_upset_the_gyro_never_saw() {
    let axes = [
        ("roll", Vector3::x()),
        ("pitch", Vector3::y()),
        ("diagonal", Vector3::new(1.0, 1.0, 0.0)),
        ("-roll+yaw", Vector3::new(-1.0, 0.0, 0.5)),
    ];
    for (name, axis) in axes {
        // The rotation about the field is found by GPS velocity alone, to its noise: the
        // noisy preset's 0.3 m/s fixes take longer to pin it down.
        for (preset, noise, limit_s) in [
            ("default", Noise::default(), 1.5),
            ("noisy", Noise::noisy(), 2.5),
        ] {
            let rot = UnitQuaternion::from_scaled_axis(axis.normalize() * 60f64.to_radians());
            let f = upset(rot, noise, 31);
            println!(
                "60° about {name}, {preset} sensors: fault after {:.3?} s, error {:.1}° 0.5 s \
                 after, converged (< 3° for good) after {:.2?} s, {} fault(s)",
                f.detected_s, f.err_at_0_5_s, f.converged_s, f.faults
            );
            // The field's 50 Hz samples over fault_time_s (0.1 s), and a GPS velocity off by
            // 3σ (a fix or two, each 100 ms late) confirm it.
            assert!(f.detected_s.is_some_and(|t| t < 0.35));
            assert!(f.converged_s.is_some_and(|t| t < limit_s));
            assert_eq!(f.faults, 1);
        }
    }
}

#[test]
fn finds_an_upset_about_the_field_by_gps_velocity() {
    // Turning about the field's own direction leaves the field where it was: only the
    // sideways acceleration of the tilted thrust, seen by GPS velocity, shows it.
    let rot = UnitQuaternion::from_scaled_axis(synth::field_ned().normalize() * 50f64.to_radians());
    let f = upset(rot, Noise::default(), 32);
    println!(
        "50° about the field: fault after {:.3?} s, converged (< 3° for good) after {:.2?} s, {} fault(s)",
        f.detected_s, f.converged_s, f.faults
    );
    // Three rejected fixes in a row, once the error has outgrown the gate.
    assert!(f.detected_s.is_some_and(|t| t < 1.2));
    assert!(f.converged_s.is_some_and(|t| t < 2.5));
    assert_eq!(f.faults, 1);
}

#[test]
fn never_finds_a_fault_in_ordinary_motion() {
    let motions = [
        Motion::Static,
        Motion::Velocity(Vector3::new(5.0, 3.0, -0.5)),
        Motion::YawRate(30f64.to_radians()),
    ];
    for motion in motions {
        for (seed, noise) in [(41, Noise::default()), (42, Noise::noisy())] {
            let mut synth = Synth::new(motion, noise, seed);
            let ekf = settled(EkfParams::default(), &mut synth, 120.0);
            let est = ekf.estimate();
            assert_eq!(est.attitude_faults, 0, "{motion:?} {seed}");
        }
    }
}

#[test]
fn a_field_turned_at_its_own_strength_costs_at_most_one_fault() {
    // 30° of field turn with the field's strength looks like an upset to the magnetometer;
    // only GPS velocity can say it is not. With the default fixes (0.1 m/s) it never
    // agrees; with the noisy preset's (0.3 m/s) a 3σ fix now and then does, the field then
    // pulls the attitude until GPS velocity contradicts it, and is learned again.
    let turn = UnitQuaternion::from_scaled_axis(Vector3::y() * 30f64.to_radians());
    for (preset, noise, most) in [
        ("default", Noise::default(), 0),
        ("noisy", Noise::noisy(), 1),
    ] {
        for seed in [51, 52, 53] {
            let mut synth = Synth::new(Motion::Static, noise, seed);
            synth.field_turn = Some((11.0, turn));
            let mut ekf = settled(EkfParams::default(), &mut synth, 10.0);
            let (mut worst, mut last_10_s): (f64, f64) = (0.0, 0.0);
            run(&mut ekf, &mut synth, 60.0, |est, tr, _| {
                let err = est.attitude.angle_to(&tr.att).to_degrees();
                worst = worst.max(err);
                if est.time_us > 61_000_000 {
                    last_10_s = last_10_s.max(err);
                }
            });
            let faults = ekf.estimate().attitude_faults;
            println!(
                "field turned 30°, {preset} sensors, seed {seed}: {faults} fault(s), worst \
                 error {worst:.1}°, over the last 10 s {last_10_s:.2}°"
            );
            assert!(faults <= most && last_10_s < 3.0);
            // A false fault costs about the turn itself, never more than 1.5 times it.
            assert!(worst < if faults == 0 { 3.0 } else { 45.0 });
        }
    }
}
