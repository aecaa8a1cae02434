//! The motor command map of SPEC §3, written once for both sides of the HIL link.
//!
//! While armed a normalized command u ∈ [0, 1] asks for rotor speed
//! ω = ω_min + u·(ω_max′ − ω_min): linear in speed, where ω_min is the armed idle and ω_max′
//! the top speed the battery allows now. Disarmed, the command is zero speed.

/// Rotor speed (rad/s) asked for by a normalized command. Non-finite commands count as 0.
#[inline]
pub fn omega_from_command(u: f64, armed: bool, omega_min_radps: f64, omega_max_radps: f64) -> f64 {
    if !armed {
        return 0.0;
    }
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    omega_min_radps + u * (omega_max_radps - omega_min_radps)
}

/// The normalized command that asks for `omega_radps` (the inverse map, clamped to 0..1).
pub fn command_from_omega(omega_radps: f64, omega_min_radps: f64, omega_max_radps: f64) -> f64 {
    let span = omega_max_radps - omega_min_radps;
    if span.is_nan() || span <= 0.0 || !omega_radps.is_finite() {
        return 0.0;
    }
    ((omega_radps - omega_min_radps) / span).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_is_linear_in_speed_and_inverts() {
        assert_eq!(omega_from_command(0.0, true, 100.0, 2200.0), 100.0);
        assert_eq!(omega_from_command(1.0, true, 100.0, 2200.0), 2200.0);
        assert_eq!(omega_from_command(0.5, true, 100.0, 2200.0), 1150.0);
        assert_eq!(omega_from_command(0.7, false, 100.0, 2200.0), 0.0);
        assert_eq!(omega_from_command(f64::NAN, true, 100.0, 2200.0), 100.0);
        assert_eq!(omega_from_command(7.0, true, 100.0, 2200.0), 2200.0);
        let u = command_from_omega(1020.8, 100.0, 2200.0);
        assert!((omega_from_command(u, true, 100.0, 2200.0) - 1020.8).abs() < 1e-9);
    }
}
