//! The landing descent (AUTO.LAND, the end of RTL, a mission's land item): the horizontal
//! position held, the vertical speed commanded — MPC_Z_V_AUTO_DN high up, blending to
//! MPC_LAND_SPEED between MPC_LAND_ALT1 and MPC_LAND_ALT2 — until the commander's land
//! detector ends it. The speed changes within the vertical acceleration and jerk limits.

use super::NavigatorParams;
use super::smooth::Follower;

/// A vertical speed follower for the descent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Descent {
    vz: Follower,
}

impl Descent {
    /// From vertical velocity `vz_mps` (down +) and acceleration `az_mps2`.
    pub fn new(vz_mps: f64, az_mps2: f64) -> Self {
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        Self {
            vz: Follower::new(finite(vz_mps), finite(az_mps2)),
        }
    }

    /// The descent speed wanted `height_m` above home, m/s (down +).
    pub fn speed(p: &NavigatorParams, height_m: f64) -> f64 {
        let (high, low) = (
            p.mpc_land_alt1.max(p.mpc_land_alt2),
            p.mpc_land_alt1.min(p.mpc_land_alt2),
        );
        let (fast, slow) = (p.mpc_z_v_auto_dn, p.mpc_land_speed.min(p.mpc_z_v_auto_dn));
        if !height_m.is_finite() || height_m <= low {
            slow
        } else if height_m >= high {
            fast
        } else {
            slow + (fast - slow) * (height_m - low) / (high - low)
        }
    }

    /// Advance by `dt_s` at `height_m` above home: (vertical velocity, vertical
    /// acceleration), NED down +.
    pub fn update(&mut self, p: &NavigatorParams, height_m: f64, dt_s: f64) -> (f64, f64) {
        let acc = p.mpc_acc_up_max.min(p.mpc_acc_down_max);
        self.vz
            .update(Self::speed(p, height_m), dt_s, acc, p.mpc_jerk_auto);
        (self.vz.value, self.vz.rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_blends_between_the_two_heights() {
        let p = NavigatorParams::default();
        assert_eq!(Descent::speed(&p, 30.0), 1.5);
        assert_eq!(Descent::speed(&p, 2.0), 0.7);
        assert!((Descent::speed(&p, 7.5) - 1.1).abs() < 1e-12);
        assert_eq!(Descent::speed(&p, f64::NAN), 0.7);
    }

    #[test]
    fn the_descent_starts_smoothly_from_a_hover() {
        let p = NavigatorParams::default();
        let mut d = Descent::new(0.0, 0.0);
        let (mut v_prev, mut a_prev) = (0.0, 0.0);
        for _ in 0..250 {
            let (v, a) = d.update(&p, 20.0, 0.02);
            assert!(a.abs() <= 3.0 + 1e-9 && (a - a_prev).abs() <= 4.0 * 0.02 + 1e-9);
            assert!((v - v_prev).abs() <= 3.0 * 0.02 + 1e-9);
            (v_prev, a_prev) = (v, a);
        }
        assert!(
            (v_prev - 1.5).abs() < 1e-6 && a_prev.abs() < 1e-6,
            "{v_prev} {a_prev}"
        );
    }
}
