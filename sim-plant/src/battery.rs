//! Battery: open-circuit voltage from state of charge, sag through the internal resistance,
//! state of charge integrating current. The sag lowers the top rotor speed the ESCs can
//! reach: ω_max′ = ω_max·V/V_full (speed ∝ voltage for a brushless motor at fixed duty).

use airframe::Battery;

/// LiPo open-circuit voltage per cell against state of charge (a typical discharge curve at
/// low rate: flat plateau near 3.8 V, knee below 10 %).
const OCV_PER_CELL: [(f64, f64); 12] = [
    (0.00, 3.27),
    (0.05, 3.61),
    (0.10, 3.69),
    (0.20, 3.73),
    (0.30, 3.77),
    (0.40, 3.79),
    (0.50, 3.82),
    (0.60, 3.87),
    (0.70, 3.92),
    (0.80, 3.97),
    (0.90, 4.10),
    (1.00, 4.20),
];

/// Open-circuit cell voltage at `soc` (0..1), linear between table points.
pub fn ocv_per_cell_v(soc: f64) -> f64 {
    let soc = soc.clamp(0.0, 1.0);
    for w in OCV_PER_CELL.windows(2) {
        let ((s0, v0), (s1, v1)) = (w[0], w[1]);
        if soc <= s1 {
            return v0 + (v1 - v0) * (soc - s0) / (s1 - s0);
        }
    }
    OCV_PER_CELL[OCV_PER_CELL.len() - 1].1
}

/// The pack's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryState {
    /// State of charge, 0..1.
    pub soc: f64,
    /// Terminal voltage under the present load.
    pub voltage_v: f64,
    pub current_a: f64,
    pub consumed_mah: f64,
}

impl BatteryState {
    /// A full pack at rest.
    pub fn full(b: &Battery) -> BatteryState {
        BatteryState {
            soc: 1.0,
            voltage_v: ocv_per_cell_v(1.0) * b.cells as f64,
            current_a: 0.0,
            consumed_mah: 0.0,
        }
    }

    /// Draw `shaft_power_w` of rotor power (plus avionics) for `dt_s`.
    pub fn step(&mut self, b: &Battery, shaft_power_w: f64, dt_s: f64) {
        let ocv = ocv_per_cell_v(self.soc) * b.cells as f64;
        let power_w = shaft_power_w.max(0.0) / b.drive_efficiency + b.avionics_current_a * ocv;
        // V = Voc − R·P/V  ⇒  V² − Voc·V + R·P = 0; past the maximum-power point the pack
        // delivers what it can at Voc/2.
        let r = b.internal_resistance_ohm;
        let disc = ocv * ocv - 4.0 * r * power_w;
        self.voltage_v = if disc > 0.0 {
            0.5 * (ocv + disc.sqrt())
        } else {
            0.5 * ocv
        };
        self.current_a = power_w / self.voltage_v.max(1e-3);
        let used_mah = self.current_a * dt_s / 3.6;
        self.consumed_mah += used_mah;
        self.soc = (self.soc - used_mah / b.capacity_mah).max(0.0);
    }

    /// The top rotor speed the pack allows now.
    pub fn omega_max_radps(&self, b: &Battery, omega_max_full_radps: f64) -> f64 {
        omega_max_full_radps * self.voltage_v / (4.2 * b.cells as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_draw_sags_and_discharges() {
        let a = airframe::quad_x();
        let b = a.battery;
        let mut s = BatteryState::full(&b);
        let w = a.hover_omega_radps();
        let shaft = 4.0 * a.rotor.kq * w.powi(3);
        for _ in 0..60_000 {
            s.step(&b, shaft, 1e-3);
        }
        // One minute of hover: about 9 A, 150 mAh, a tenth of the pack.
        assert!((7.0..11.0).contains(&s.current_a), "{}", s.current_a);
        assert!((0.88..0.92).contains(&s.soc), "{}", s.soc);
        assert!(s.voltage_v < 16.8 && s.voltage_v > 15.0, "{}", s.voltage_v);
        assert!(s.omega_max_radps(&b, 2200.0) < 2200.0);
    }
}
