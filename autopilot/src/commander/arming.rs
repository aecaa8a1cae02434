//! Pre-arm checks: one pure function of what the vehicle knows about itself, answering the
//! first reason it may not arm, in the words a pilot reads (PX4 says "Preflight Fail: …").

use super::geofence::Breach;
use super::mode::Mode;
use super::params::CommanderParams;

/// What the pre-arm checks look at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrearmFacts {
    pub attitude_valid: bool,
    /// The tilt alone (without a compass the heading is found in flight).
    pub tilt_valid: bool,
    /// The heading is known.
    pub heading_aligned: bool,
    /// SYS_HAS_MAG.
    pub has_mag: bool,
    pub velocity_valid: bool,
    pub horiz_pos_valid: bool,
    pub alt_valid: bool,
    /// The latest GPS fix is 3-D (and recent).
    pub gps_3d_fix: bool,
    pub home_set: bool,
    /// Every sensor delivered recently and plausibly.
    pub gyro_ok: bool,
    pub accel_ok: bool,
    pub baro_ok: bool,
    pub mag_ok: bool,
    /// Remaining battery 0..1, if a battery is measured.
    pub battery_remaining: Option<f64>,
    pub failsafe_active: bool,
    /// What the geofence watch finds breached (it watches only with GF_ACTION set).
    pub geofence_breach: Option<Breach>,
    /// The mode the vehicle would arm into.
    pub mode: Mode,
}

/// Why the vehicle may not arm, and whether waiting will fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct PrearmFailure {
    /// Worth retrying soon (the estimator or GPS is still converging): TEMPORARILY_REJECTED;
    /// otherwise DENIED.
    pub temporary: bool,
    pub reason: String,
}

fn temporary(reason: &str) -> Result<(), PrearmFailure> {
    Err(PrearmFailure {
        temporary: true,
        reason: reason.to_string(),
    })
}

fn denied(reason: String) -> Result<(), PrearmFailure> {
    Err(PrearmFailure {
        temporary: false,
        reason,
    })
}

/// `Ok` when the vehicle may arm, else the first check that fails.
pub fn prearm_check(f: &PrearmFacts, p: &CommanderParams) -> Result<(), PrearmFailure> {
    if !(f.gyro_ok && f.accel_ok) {
        return denied("Preflight Fail: IMU not healthy".into());
    }
    if !f.baro_ok {
        return denied("Preflight Fail: barometer not healthy".into());
    }
    if f.has_mag && !f.mag_ok {
        return denied("Preflight Fail: compass not healthy".into());
    }
    let attitude = if f.has_mag {
        f.attitude_valid
    } else {
        f.tilt_valid
    };
    if !attitude || !f.alt_valid {
        return temporary("Preflight Fail: attitude estimate not ready");
    }
    if f.mode.requires_position() && !f.heading_aligned {
        return denied(
            "Preflight Fail: heading unknown without a compass: arm in Altitude mode and fly \
             until it is found"
                .into(),
        );
    }
    let needs_gps = p.com_arm_wo_gps == 0 || f.mode.requires_position();
    if needs_gps {
        if !f.gps_3d_fix {
            return temporary("Preflight Fail: no 3D GPS fix");
        }
        if !(f.horiz_pos_valid && f.velocity_valid) {
            return temporary("Preflight Fail: position estimate not ready");
        }
        if !f.home_set {
            return temporary("Preflight Fail: home position not set");
        }
    }
    if let Some(r) = f.battery_remaining
        && r.is_finite()
        && r <= p.bat_low_thr
    {
        return denied(format!(
            "Preflight Fail: battery low ({:.0}%)",
            (r * 100.0).round()
        ));
    }
    if f.failsafe_active {
        return denied("Preflight Fail: a failsafe is active".into());
    }
    // PX4's geofence arming check: no arming outside until back inside.
    if let Some(b) = f.geofence_breach {
        return denied(format!("Preflight Fail: geofence breached: {b}"));
    }
    if !f.mode.allows_arming() {
        return denied(format!("Arming denied: not in {}", f.mode.name()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ready() -> PrearmFacts {
        PrearmFacts {
            attitude_valid: true,
            tilt_valid: true,
            heading_aligned: true,
            has_mag: true,
            velocity_valid: true,
            horiz_pos_valid: true,
            alt_valid: true,
            gps_3d_fix: true,
            home_set: true,
            gyro_ok: true,
            accel_ok: true,
            baro_ok: true,
            mag_ok: true,
            battery_remaining: Some(0.9),
            failsafe_active: false,
            geofence_breach: None,
            mode: Mode::Loiter,
        }
    }

    #[test]
    fn table_of_cases() {
        let p = CommanderParams::default();
        let cases: Vec<(PrearmFacts, Option<(bool, &str)>)> = vec![
            (ready(), None),
            (
                PrearmFacts {
                    gps_3d_fix: false,
                    ..ready()
                },
                Some((true, "no 3D GPS fix")),
            ),
            (
                PrearmFacts {
                    home_set: false,
                    ..ready()
                },
                Some((true, "home position not set")),
            ),
            (
                PrearmFacts {
                    attitude_valid: false,
                    ..ready()
                },
                Some((true, "attitude estimate")),
            ),
            (
                PrearmFacts {
                    baro_ok: false,
                    ..ready()
                },
                Some((false, "barometer")),
            ),
            (
                PrearmFacts {
                    battery_remaining: Some(0.1),
                    ..ready()
                },
                Some((false, "battery low (10%)")),
            ),
            (
                PrearmFacts {
                    failsafe_active: true,
                    ..ready()
                },
                Some((false, "failsafe")),
            ),
            (
                PrearmFacts {
                    geofence_breach: Some(Breach::Fence),
                    ..ready()
                },
                Some((false, "geofence breached: outside the geofence")),
            ),
            (
                PrearmFacts {
                    mode: Mode::Rtl,
                    ..ready()
                },
                Some((false, "not in AUTO.RTL")),
            ),
        ];
        for (i, (facts, want)) in cases.iter().enumerate() {
            let got = prearm_check(facts, &p);
            match (want, got) {
                (None, Ok(())) => {}
                (Some((temp, text)), Err(e)) => {
                    assert_eq!(e.temporary, *temp, "case {i}: {e:?}");
                    assert!(e.reason.contains(text), "case {i}: {e:?}");
                }
                (w, g) => panic!("case {i}: wanted {w:?}, got {g:?}"),
            }
        }
    }

    #[test]
    fn without_gps_allowed_altitude_mode_arms_without_a_fix() {
        let p = CommanderParams {
            com_arm_wo_gps: 1,
            ..CommanderParams::default()
        };
        let f = PrearmFacts {
            gps_3d_fix: false,
            horiz_pos_valid: false,
            home_set: false,
            mode: Mode::AltCtl,
            ..ready()
        };
        assert_eq!(prearm_check(&f, &p), Ok(()));
        let f = PrearmFacts {
            mode: Mode::PosCtl,
            ..f
        };
        assert!(prearm_check(&f, &p).is_err());
    }
}
