//! The ISA troposphere (ICAO Doc 7488, ISO 2533): temperature falls linearly with altitude,
//! pressure follows hydrostatic balance of an ideal gas.

use airframe::frames::GRAVITY_MPS2;

/// ISA sea-level temperature, K.
const T0_K: f64 = 288.15;
/// ISA sea-level pressure, Pa.
const P0_PA: f64 = 101_325.0;
/// Tropospheric lapse rate, K/m.
const LAPSE_KPM: f64 = 0.0065;
/// Specific gas constant of dry air, J/(kg·K) (ISA's value).
const R_AIR: f64 = 287.052_87;
/// Hydrostatic exponent g0/(L·R) ≈ 5.2559.
const EXPONENT: f64 = GRAVITY_MPS2 / (LAPSE_KPM * R_AIR);
/// Lowest altitude modelled, m AMSL (the Dead Sea shore is −430 m).
const MIN_ALT_M: f64 = -500.0;
/// Highest altitude modelled, m AMSL: the tropopause, where the lapse rate ends.
const MAX_ALT_M: f64 = 11_000.0;

/// ISA sea-level density, kg/m³ (P0 / (R·T0) = 1.2250).
pub const SEA_LEVEL_DENSITY_KGPM3: f64 = 1.225;

/// The state of the air at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Atmosphere {
    pub temperature_k: f64,
    pub pressure_pa: f64,
    pub density_kgpm3: f64,
}

/// The ISA atmosphere at `alt_amsl_m`, clamped to −500..11 000 m.
pub fn isa(alt_amsl_m: f64) -> Atmosphere {
    let h = alt_amsl_m.clamp(MIN_ALT_M, MAX_ALT_M);
    let temperature_k = T0_K - LAPSE_KPM * h;
    let pressure_pa = P0_PA * (temperature_k / T0_K).powf(EXPONENT);
    Atmosphere {
        temperature_k,
        pressure_pa,
        density_kgpm3: pressure_pa / (R_AIR * temperature_k),
    }
}

/// ρ/ρ₀: the ISA density at `alt_amsl_m` over the sea-level value (what thrust scales by).
pub fn density_ratio(alt_amsl_m: f64) -> f64 {
    isa(alt_amsl_m).density_kgpm3 / SEA_LEVEL_DENSITY_KGPM3
}

/// The ISA altitude (m AMSL) at which the pressure is `pressure_pa`: the inverse of [`isa`],
/// clamped to the same altitude range (so zero, negative or huge pressures stay finite).
pub fn pressure_altitude_m(pressure_pa: f64) -> f64 {
    let ratio = (pressure_pa / P0_PA).max(0.0);
    (T0_K / LAPSE_KPM * (1.0 - ratio.powf(1.0 / EXPONENT))).clamp(MIN_ALT_M, MAX_ALT_M)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn matches_isa_table() {
        // (altitude m, T K, P Pa, ρ kg/m³) from the ISA table (ICAO Doc 7488).
        let table = [
            (0.0, 288.15, 101_325.0, 1.2250),
            (1000.0, 281.65, 89_874.6, 1.11166),
            (5000.0, 255.65, 54_019.9, 0.736_116),
            (11_000.0, 216.65, 22_632.1, 0.363_918),
        ];
        for (h, t, p, rho) in table {
            let a = isa(h);
            assert!(
                (a.temperature_k - t).abs() < 1e-3,
                "T at {h}: {}",
                a.temperature_k
            );
            assert!(close(a.pressure_pa, p, 2e-5), "P at {h}: {}", a.pressure_pa);
            assert!(
                close(a.density_kgpm3, rho, 5e-5),
                "rho at {h}: {}",
                a.density_kgpm3
            );
        }
        assert!(close(isa(0.0).density_kgpm3, SEA_LEVEL_DENSITY_KGPM3, 1e-5));
    }

    #[test]
    fn pressure_altitude_inverts_isa_and_clamps() {
        for h in [-500.0, -100.0, 0.0, 488.0, 1234.5, 8000.0, 11_000.0] {
            assert!(
                (pressure_altitude_m(isa(h).pressure_pa) - h).abs() < 1e-6,
                "{h}"
            );
        }
        assert_eq!(isa(20_000.0), isa(11_000.0));
        assert_eq!(pressure_altitude_m(0.0), 11_000.0);
        assert_eq!(pressure_altitude_m(-5.0), 11_000.0);
        assert_eq!(pressure_altitude_m(1e9), -500.0);
    }
}
