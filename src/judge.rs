//! Judging a default-sensor flight against the truth. A vehicle that holds exactly where its
//! GPS says is off the truth by the GPS's own error, which no controller can see; the tests
//! judge such flights against the truth moved by that error (its slow part), and print the
//! raw truth beside it. Tests and Monte Carlo trials both judge with it.

use std::collections::VecDeque;

use crate::sim::Sim;
use airframe::frames::Geodetic;
use nalgebra::{Vector2, Vector3};

/// The low-pass that keeps the GPS's wander (a Gauss–Markov of τ 100 s) and drops its white
/// noise, which the estimator filters out too, s.
const WANDER_TAU_S: f64 = 5.0;
/// Truths kept to match a fix with the instant it describes: 2 s of 250 Hz frames.
const HISTORY: usize = 500;

/// Each GPS fix the autopilot received, against the truth at the instant it describes.
pub struct GpsError {
    latency_s: f64,
    history: VecDeque<(f64, Vector3<f64>)>,
    /// The latest fix, plant NED, m, and its horizontal error.
    last_fix_m: Option<Vector3<f64>>,
    last_m: Option<Vector2<f64>>,
    /// Its low-pass, and when it was last moved, s.
    wander_m: Option<Vector2<f64>>,
    wander_at_s: f64,
}

impl GpsError {
    /// For fixes `latency_s` old when they arrive (the sensor configuration's latency).
    pub fn new(latency_s: f64) -> GpsError {
        GpsError {
            latency_s,
            history: VecDeque::with_capacity(HISTORY + 1),
            last_fix_m: None,
            last_m: None,
            wander_m: None,
            wander_at_s: 0.0,
        }
    }

    /// For the default sensors' latency.
    pub fn default_sensors() -> GpsError {
        let config = sim_plant::sensors::SensorConfig::preset(Default::default());
        GpsError::new(config.gps.latency_us as f64 * 1e-6)
    }

    /// Step `sim` one frame, then take in the fix it carried, if any.
    pub fn step(&mut self, sim: &mut Sim) {
        sim.step();
        self.observe(sim);
    }

    /// Take in the present frame: its truth, and the fix it carried, if any.
    pub fn observe(&mut self, sim: &mut Sim) {
        let now_s = sim.time_s();
        self.history.push_back((now_s, sim.true_state().pos_ned_m));
        if self.history.len() > HISTORY {
            self.history.pop_front();
        }
        let Some(fix) = sim.last_gps_fix() else {
            return;
        };
        let fix_ned = sim.plant_mut().home().ned_to(&Geodetic {
            lat_deg: fix.lat_deg,
            lon_deg: fix.lon_deg,
            alt_amsl_m: fix.alt_amsl_m,
        });
        let described_s = now_s - self.latency_s;
        let described = self
            .history
            .iter()
            .min_by(|a, b| {
                (a.0 - described_s)
                    .abs()
                    .total_cmp(&(b.0 - described_s).abs())
            })
            .map(|s| s.1)
            .expect("the present frame is in the history");
        let err = (fix_ned - described).xy();
        self.last_fix_m = Some(fix_ned);
        self.last_m = Some(err);
        let k = ((now_s - self.wander_at_s) / WANDER_TAU_S).min(1.0);
        self.wander_at_s = now_s;
        let w = self.wander_m.get_or_insert(err);
        *w += (err - *w) * k;
    }

    /// The latest fix in the plant's NED frame, m (none before the first fix).
    pub fn last_fix_m(&self) -> Option<Vector3<f64>> {
        self.last_fix_m
    }

    /// The latest fix's horizontal error, m (none before the first fix).
    pub fn last_m(&self) -> Option<Vector2<f64>> {
        self.last_m
    }

    /// The GPS's slow horizontal error, m (zero before the first fix).
    pub fn wander_m(&self) -> Vector2<f64> {
        self.wander_m.unwrap_or_default()
    }

    /// Where a vehicle that flew its GPS exactly would be judged: the truth moved
    /// horizontally by the GPS's slow error (vertically the baro is the height reference).
    pub fn judged_pos_ned_m(&self, sim: &Sim) -> Vector3<f64> {
        let w = self.wander_m();
        sim.true_state().pos_ned_m + Vector3::new(w.x, w.y, 0.0)
    }
}
