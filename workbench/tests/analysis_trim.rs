//! Trim of the full plant model: residuals, hover against the closed form, forward flight.

use nalgebra::Vector3;
use workbench::analysis::AnalysisError;
use workbench::analysis::plant_point::AnalysisPlant;
use workbench::analysis::trim::{TRIM_RESIDUAL_LIMIT, trim};

fn plant(name: &str) -> AnalysisPlant {
    AnalysisPlant::new(&airframe::resolve(name).expect("built in").airframe)
}

#[test]
fn hover_is_level_with_every_rotor_at_the_closed_form_speed() {
    for name in ["quad-x", "hexa-x"] {
        let p = plant(name);
        let t = trim(&p, Vector3::zeros(), 0.0).expect("hover trims");
        assert!(
            t.residual < TRIM_RESIDUAL_LIMIT,
            "{name}: residual {:.2e}",
            t.residual
        );
        assert!(
            t.roll_rad.abs() < 1e-12 && t.pitch_rad.abs() < 1e-12,
            "{name}: tilted"
        );
        // Still air and no motion: thrust alone carries the weight, ω_h = √(m·g/(n·kT)).
        let wh = p.airframe.hover_omega_radps();
        for w in &t.rotor_radps {
            assert!((w - wh).abs() < 1e-9 * wh, "{name}: {w} against {wh}");
        }
        let weight = p.airframe.mass_kg * airframe::frames::GRAVITY_MPS2;
        let total: f64 = t.thrust_n.iter().sum();
        assert!((total - weight).abs() < 1e-9 * weight);
    }
}

#[test]
fn five_mps_forward_trims_nose_down_against_the_drag() {
    let p = plant("quad-x");
    let t = trim(&p, Vector3::new(5.0, 0.0, 0.0), 0.0).expect("5 m/s trims");
    assert!(
        t.residual < TRIM_RESIDUAL_LIMIT,
        "residual {:.2e}",
        t.residual
    );
    // Near level the drag is (kd + c·Σω)·v; the thrust tilts forward to hold it:
    // tan θ ≈ −(0.10 + 5e-5·4·1020.8)·5 / (0.68·9.80665) = −0.2280 → −12.84°.
    let pitch_deg = t.pitch_rad.to_degrees();
    assert!((-13.3..-12.3).contains(&pitch_deg), "pitch {pitch_deg}°");
    assert!(t.roll_rad.abs() < 1e-9, "roll {}", t.roll_rad);
    // The same velocity east rolls right by the same angle (the frame is symmetric).
    let e = trim(&p, Vector3::new(0.0, 5.0, 0.0), 0.0).expect("5 m/s east trims");
    assert!(e.residual < TRIM_RESIDUAL_LIMIT);
    assert!(
        (e.roll_rad.to_degrees() + pitch_deg).abs() < 0.05,
        "roll {}°",
        e.roll_rad.to_degrees()
    );
}

#[test]
fn a_trim_out_of_reach_is_refused_naming_why() {
    let p = plant("quad-x");
    for (v, why) in [
        (Vector3::new(150.0, 0.0, 0.0), "tilt"),
        (Vector3::new(0.0, 0.0, 70.0), "push down"),
        (Vector3::new(f64::NAN, 0.0, 0.0), "finite"),
    ] {
        match trim(&p, v, 0.0) {
            Err(e @ AnalysisError::NoTrim { .. }) => {
                let s = e.to_string();
                assert!(s.contains(why) && !s.contains('\n'), "{s}");
            }
            other => panic!("{v:?}: {other:?}"),
        }
    }
}
