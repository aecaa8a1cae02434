//! MAVLink's scaled integers, in MAVLink's terms: degrees × 1e7, millimetres, centimetres
//! (per second), centidegrees and the u16 fields whose `UINT16_MAX` means "unknown". Every
//! conversion between them and SI values happens through these, at the wire.
//!
//! Encoding never panics: Rust's float-to-integer `as` saturates at the type's limits and
//! takes NaN to 0, and each function says where it caps below a sentinel instead.

/// Degrees as degrees × 1e7 (lat/lon fields), saturating; NaN becomes 0.
pub fn deg_e7(deg: f64) -> i32 {
    (deg * 1e7).round() as i32
}

/// Degrees × 1e7 as degrees (the nearest f64 to the decimal value).
pub fn deg_from_e7(e7: i32) -> f64 {
    f64::from(e7) / 1e7
}

/// rad/s as revolutions per minute (ESC_STATUS), rounded and saturating; NaN becomes 0.
pub fn rpm(radps: f64) -> i32 {
    (radps * 60.0 / std::f64::consts::TAU).round() as i32
}

/// Revolutions per minute as rad/s.
pub fn radps_from_rpm(rpm: i32) -> f64 {
    f64::from(rpm) * std::f64::consts::TAU / 60.0
}

/// Metres as millimetres (alt fields), saturating; NaN becomes 0.
pub fn mm(m: f64) -> i32 {
    (m * 1e3).round() as i32
}

/// Metres as unsigned millimetres (accuracy fields), saturating at 0 and `u32::MAX`; NaN
/// becomes 0.
pub fn mm_u32(m: f64) -> u32 {
    (m * 1e3).round() as u32
}

/// Millimetres as metres.
pub fn m_from_mm(mm: i32) -> f64 {
    f64::from(mm) / 1e3
}

/// Metres (per second) as i16 centimetres (per second), saturating; NaN becomes 0. Also
/// amperes as centiamperes (SYS_STATUS and BATTERY_STATUS current).
pub fn cm_i16(m: f64) -> i16 {
    (m * 100.0).round() as i16
}

/// i16 centimetres (per second) as metres (per second): HIL_STATE_QUATERNION's velocities.
pub fn m_from_cm(cm: i16) -> f64 {
    f64::from(cm) * 0.01
}

/// Metres (per second) as u16 centimetres (per second), capped below `u16::MAX` (see
/// [`capped_u16`]).
pub fn cm_u16(m: f64) -> u16 {
    capped_u16(m * 100.0)
}

/// A non-negative value already in the field's unit as u16, rounded and capped below
/// `u16::MAX` (which means "unknown" in MAVLink's u16 fields); negative and NaN become 0.
pub fn capped_u16(x: f64) -> u16 {
    x.round().clamp(0.0, f64::from(u16::MAX - 1)) as u16
}

/// An angle as a compass heading in degrees, 0 ≤ h < 360; not finite: 0.
pub fn heading_deg(rad: f64) -> f64 {
    let d = rad.to_degrees().rem_euclid(360.0);
    if d.is_finite() { d } else { 0.0 }
}

/// An angle as a compass heading in centidegrees, 0..=35999 (hdg and cog fields).
pub fn heading_cdeg(rad: f64) -> u16 {
    ((heading_deg(rad) * 100.0).round() as u16) % 36000
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degrees_e7_round_trip_and_saturate() {
        assert_eq!(deg_e7(47.397_742), 473_977_420);
        assert_eq!(deg_e7(-35.363_261_5), -353_632_615);
        assert_eq!(deg_from_e7(473_977_420), 47.397_742);
        assert_eq!(deg_from_e7(deg_e7(-179.999_999_9)), -179.999_999_9);
        assert_eq!(deg_e7(1e9), i32::MAX);
        assert_eq!(deg_e7(-1e9), i32::MIN);
        assert_eq!(deg_e7(f64::NAN), 0);
    }

    #[test]
    fn millimetres_and_centimetres_saturate_and_take_nan_to_zero() {
        assert_eq!(mm(488.0006), 488_001);
        assert_eq!(mm(-0.0004), 0);
        assert_eq!(m_from_mm(-12_345), -12.345);
        assert_eq!(mm(f64::INFINITY), i32::MAX);
        assert_eq!(mm_u32(1.234), 1234);
        assert_eq!(mm_u32(-5.0), 0);
        assert_eq!(mm_u32(f64::NAN), 0);
        assert_eq!(cm_i16(-1.235), -124);
        assert_eq!(cm_i16(400.0), i16::MAX);
        assert_eq!(cm_i16(-400.0), i16::MIN);
        assert_eq!(cm_i16(f64::NAN), 0);
        assert_eq!(cm_u16(0.8), 80);
        assert_eq!(cm_u16(1e6), u16::MAX - 1);
        assert_eq!(cm_u16(-1.0), 0);
        assert_eq!(capped_u16(f64::NAN), 0);
    }

    #[test]
    fn headings_are_compass_angles() {
        assert_eq!(heading_cdeg(0.0), 0);
        assert_eq!(heading_cdeg(-std::f64::consts::FRAC_PI_2), 27_000);
        assert_eq!(heading_cdeg(30f64.to_radians()), 3_000);
        // Just below 360°: rounds to 36000, which is north again.
        assert_eq!(heading_cdeg(-1e-9), 0);
        assert_eq!(heading_cdeg(f64::NAN), 0);
        assert_eq!(heading_deg(f64::INFINITY), 0.0);
        assert!((heading_deg(7.0 * std::f64::consts::PI) - 180.0).abs() < 1e-9);
    }
}
