//! The land detector: decides from the estimate and the commanded thrust whether the vehicle
//! is on the ground. Like PX4's multicopter detector it needs every sign of ground contact
//! — low thrust, no vertical or horizontal motion — to hold for a while before it says
//! landed, and a clear climb (or height) to say airborne. Before that, a third of the way
//! in, it says the vehicle has ground contact: an automatic landing then idles its motors
//! rather than push on against the ground for the rest of the second (on three rotors, a
//! vehicle spinning on its feet with most of its thrust on tipped itself over).

use crate::hysteresis::Sustained;

/// While landing, moving down slower than this fraction of the commanded descent counts as
/// blocked by the ground.
const BLOCKED_DESCENT_RATIO: f64 = 0.25;

/// Thresholds of the land detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandDetectorParams {
    /// Vertical speed below which the vehicle may be landed, m/s (PX4's LNDMC_Z_VEL_MAX).
    pub z_vel_max_mps: f64,
    /// Horizontal speed below which the vehicle may be landed, m/s (LNDMC_XY_VEL_MAX).
    pub xy_vel_max_mps: f64,
    /// Commanded collective below this fraction of hover thrust counts as "not lifting".
    pub low_thrust_ratio: f64,
    /// Every landed sign must hold this long, s.
    pub landed_time_s: f64,
    /// Height above the point of arming that counts as airborne, m.
    pub takeoff_height_m: f64,
}

impl Default for LandDetectorParams {
    fn default() -> Self {
        Self {
            z_vel_max_mps: 0.5,
            xy_vel_max_mps: 1.5,
            low_thrust_ratio: 0.6,
            landed_time_s: 1.0,
            takeoff_height_m: 0.5,
        }
    }
}

/// What the detector looks at each frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandInput {
    pub time_us: u64,
    pub armed: bool,
    /// Estimated NED velocity, m/s.
    pub vel_ned_mps: [f64; 3],
    /// Whether the horizontal velocity is valid: an invalid one (dead reckoning without
    /// GPS) says nothing about motion and is not checked, as in PX4.
    pub horiz_vel_valid: bool,
    /// Estimated down position, m (local frame).
    pub pos_d_m: f64,
    /// Commanded collective thrust, fraction of maximum.
    pub thrust_norm: f64,
    /// MPC_THR_HOVER.
    pub hover_thrust: f64,
    /// The descent speed commanded while landing, m/s down (`None` when not landing). A
    /// vehicle told to descend that does not move down is standing on something, however
    /// much thrust the velocity loop still gives while its integrator unwinds.
    pub landing_descent_mps: Option<f64>,
}

/// The detector's state.
#[derive(Debug, Clone, PartialEq)]
pub struct LandDetector {
    params: LandDetectorParams,
    landed: bool,
    /// How long the landed signs have held.
    still: Sustained,
    /// Whether the landed signs have held a third of `landed_time_s` (PX4's ground
    /// contact stage).
    ground_contact: bool,
    /// Down position where the vehicle was last on the ground.
    ground_d_m: Option<f64>,
}

impl LandDetector {
    /// On the ground (the vehicle starts there).
    pub fn new(params: LandDetectorParams) -> Self {
        Self {
            params,
            landed: true,
            still: Sustained::default(),
            ground_contact: false,
            ground_d_m: None,
        }
    }

    /// Airborne now, the ground `height_above_ground_m` below the local origin (a vehicle
    /// that starts in the air, whose origin is where it first fixes its position).
    pub fn set_airborne(&mut self, height_above_ground_m: f64) {
        self.landed = false;
        self.still.reset();
        self.ground_contact = false;
        self.ground_d_m = Some(height_above_ground_m);
    }

    /// Whether the vehicle is on the ground.
    pub fn landed(&self) -> bool {
        self.landed
    }

    /// Whether the vehicle, still flying, has touched the ground: every landed sign has
    /// held a third of the time landing needs.
    pub fn ground_contact(&self) -> bool {
        self.ground_contact
    }

    /// Height above where the vehicle last stood, m (0 before it has stood anywhere).
    pub fn height_above_ground_m(&self, pos_d_m: f64) -> f64 {
        self.ground_d_m.map_or(0.0, |g| g - pos_d_m)
    }

    /// One frame; returns whether the vehicle is landed now.
    pub fn update(&mut self, x: &LandInput) -> bool {
        let p = &self.params;
        self.ground_contact = false;
        if !x.armed {
            // Disarmed: on the ground by definition (a disarmed vehicle in the air falls).
            self.landed = true;
            self.still.reset();
            if x.pos_d_m.is_finite() {
                self.ground_d_m = Some(x.pos_d_m);
            }
            return true;
        }
        let [vn, ve, vd] = x.vel_ned_mps;
        let finite = vd.is_finite() && x.pos_d_m.is_finite();
        let horizontally_still = !x.horiz_vel_valid || vn.hypot(ve) < p.xy_vel_max_mps;
        if self.landed {
            let height = self.height_above_ground_m(x.pos_d_m);
            let lifting = x.thrust_norm > p.low_thrust_ratio * x.hover_thrust;
            let climbing = lifting && vd < -p.z_vel_max_mps;
            if finite && (height > p.takeoff_height_m || climbing) {
                self.landed = false;
                self.still.reset();
            }
            return self.landed;
        }
        let low_thrust = x.thrust_norm < p.low_thrust_ratio * x.hover_thrust;
        let blocked = x
            .landing_descent_mps
            .is_some_and(|sp| sp > 0.1 && vd.abs() < BLOCKED_DESCENT_RATIO * sp);
        let still =
            finite && vd.abs() < p.z_vel_max_mps && horizontally_still && (low_thrust || blocked);
        let held_s = self
            .still
            .track(still, x.time_us)
            .map(|us| us as f64 * 1e-6);
        if held_s.is_some_and(|s| s >= p.landed_time_s) {
            self.landed = true;
            self.still.reset();
            self.ground_d_m = Some(x.pos_d_m);
        } else {
            self.ground_contact = held_s.is_some_and(|s| s >= p.landed_time_s / 3.0);
        }
        self.landed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(t_s: f64, armed: bool, vd: f64, pd: f64, thrust: f64) -> LandInput {
        LandInput {
            time_us: (t_s * 1e6) as u64,
            armed,
            vel_ned_mps: [0.0, 0.0, vd],
            horiz_vel_valid: true,
            pos_d_m: pd,
            thrust_norm: thrust,
            hover_thrust: 0.22,
            landing_descent_mps: None,
        }
    }

    #[test]
    fn takes_off_on_height_and_lands_after_a_second_of_stillness() {
        let mut d = LandDetector::new(LandDetectorParams::default());
        assert!(d.update(&input(0.0, false, 0.0, 0.0, 0.0)));
        // Armed at idle on the ground: still landed.
        assert!(d.update(&input(0.1, true, 0.0, 0.0, 0.05)));
        // Climbing under thrust: airborne.
        assert!(!d.update(&input(0.2, true, -1.0, -0.2, 0.3)));
        // Hovering (thrust at hover, no motion): not landed.
        for i in 0..200 {
            assert!(!d.update(&input(0.3 + i as f64 * 0.01, true, 0.0, -5.0, 0.22)));
        }
        // Touchdown: thrust drops, no motion; landed only after 1 s.
        assert!(!d.update(&input(3.0, true, 0.0, 0.0, 0.05)));
        assert!(!d.update(&input(3.9, true, 0.0, 0.0, 0.05)));
        assert!(d.update(&input(4.0, true, 0.0, 0.0, 0.05)));
    }

    #[test]
    fn set_airborne_is_in_the_air_with_the_ground_below_and_lands_as_ever() {
        let mut d = LandDetector::new(LandDetectorParams::default());
        d.set_airborne(10.0);
        assert!(!d.landed());
        assert_eq!(d.height_above_ground_m(0.0), 10.0);
        // Hovering at the origin: still flying; touching down: landed after a second.
        assert!(!d.update(&input(0.0, true, 0.0, 0.0, 0.22)));
        assert!(!d.update(&input(1.5, true, 0.0, 0.0, 0.22)));
        assert!(!d.update(&input(2.0, true, 0.0, 10.0, 0.05)));
        assert!(d.update(&input(3.0, true, 0.0, 10.0, 0.05)));
    }

    #[test]
    fn a_landing_that_stops_descending_is_landed_despite_hover_thrust() {
        let mut d = LandDetector::new(LandDetectorParams::default());
        d.update(&input(0.0, true, -1.0, -3.0, 0.3));
        assert!(!d.landed());
        let landing = |t, vd| LandInput {
            landing_descent_mps: Some(0.7),
            ..input(t, true, vd, 0.0, 0.22)
        };
        // Descending at the commanded speed: flying.
        assert!(!d.update(&landing(1.0, 0.7)));
        assert!(!d.update(&landing(2.0, 0.7)));
        // Stopped with hover thrust still on: ground contact a third of a second later,
        // landed a second later.
        assert!(!d.update(&landing(2.1, 0.02)));
        assert!(!d.ground_contact());
        assert!(!d.update(&landing(2.45, 0.02)));
        assert!(d.ground_contact());
        assert!(d.update(&landing(3.1, 0.02)));
        assert!(!d.ground_contact(), "landed is past contact");
    }

    #[test]
    fn an_invalid_horizontal_velocity_does_not_hold_off_the_landing() {
        // Dead reckoning without GPS: the horizontal estimate may read 10 m/s on the ground.
        let drifting = |t, valid| LandInput {
            vel_ned_mps: [10.0, 0.0, 0.0],
            horiz_vel_valid: valid,
            ..input(t, true, 0.0, 0.0, 0.05)
        };
        let mut valid = LandDetector::new(LandDetectorParams::default());
        let mut invalid = valid.clone();
        valid.update(&input(0.0, true, -1.0, -3.0, 0.3));
        invalid.update(&input(0.0, true, -1.0, -3.0, 0.3));
        let (mut v, mut i) = (false, false);
        for k in 1..=20 {
            v = valid.update(&drifting(k as f64 * 0.1, true));
            i = invalid.update(&drifting(k as f64 * 0.1, false));
        }
        assert!(!v, "a valid 10 m/s is motion");
        assert!(i, "an invalid one is not checked");
    }

    #[test]
    fn a_nan_estimate_never_reports_airborne_or_landed_changes() {
        let mut d = LandDetector::new(LandDetectorParams::default());
        d.update(&input(0.0, true, 0.0, 0.0, 0.05));
        assert!(d.update(&input(0.1, true, f64::NAN, f64::NAN, 0.3)));
    }
}
