//! A flight with known signals, held in memory: a 20 s climb at 1 m/s while flying north at
//! 2 m/s and yawing 90° in the first 10 s, with truth sampled at other instants than the
//! estimate and a constant estimator error, whose reported accuracy starts unconverged.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use crate::plot::flight::{Column, Topics};

/// Topics as columns keyed by (topic, field).
#[derive(Debug, Default, Clone)]
pub struct Synthetic {
    pub columns: BTreeMap<(String, String), Column>,
}

impl Topics for Synthetic {
    fn column(&self, topic: &str, field: &str) -> Option<Column> {
        self.columns
            .get(&(topic.to_string(), field.to_string()))
            .cloned()
    }
}

/// The estimator's north error, m.
pub const NORTH_ERROR_M: f64 = 0.5;
/// The logged 1σ horizontal position accuracy, m.
pub const EPH_M: f64 = 0.3;
/// Samples per second of the estimate; truth is logged at 37 Hz from 0.013 s.
const ESTIMATE_HZ: f64 = 50.0;
const DURATION_S: f64 = 20.0;
/// Mission items: the local frame's origin and 3 waypoints about 111 m apart.
const ORIGIN: [f64; 3] = [47.397742, 8.545594, 488.0];

/// Yaw: 0 to 90° over the first 10 s, then held.
pub fn yaw_rad(t: f64) -> f64 {
    0.5 * PI * (t / 10.0).min(1.0)
}

fn times(hz: f64, offset_s: f64) -> Vec<f64> {
    let n = ((DURATION_S - offset_s) * hz) as usize;
    (0..n).map(|i| offset_s + i as f64 / hz).collect()
}

impl Synthetic {
    /// Sets `topic.field` to `f` sampled at `t_s`.
    pub fn set(&mut self, topic: &str, field: &str, t_s: &[f64], f: impl Fn(f64) -> f64) {
        let column = Column {
            t_s: t_s.to_vec(),
            values: t_s.iter().map(|&t| f(t)).collect(),
        };
        self.columns.insert((topic.into(), field.into()), column);
    }

    /// Removes every field of `topic`.
    pub fn drop_topic(&mut self, topic: &str) {
        self.columns.retain(|(t, _), _| t != topic);
    }

    /// Every topic the plots read.
    pub fn full() -> Self {
        let mut s = Self::default();
        let est = times(ESTIMATE_HZ, 0.0);
        let truth = times(37.0, 0.013);
        let lpos = "vehicle_local_position";
        let gt = "vehicle_local_position_groundtruth";
        s.set(lpos, "x", &est, |t| 2.0 * t + NORTH_ERROR_M);
        s.set(lpos, "y", &est, |_| 0.0);
        s.set(lpos, "z", &est, |t| -t);
        s.set(lpos, "vx", &est, |_| 2.0);
        s.set(lpos, "vy", &est, |_| 0.0);
        s.set(lpos, "vz", &est, |_| -1.0);
        // Unconverged for the first second, as after a real estimator's start.
        s.set(lpos, "eph", &est, |t| if t < 1.0 { 50.0 } else { EPH_M });
        s.set(lpos, "epv", &est, |_| 0.5);
        s.set(lpos, "evh", &est, |_| 0.1);
        s.set(lpos, "evv", &est, |_| 0.2);
        s.set(lpos, "ref_lat", &est, |_| ORIGIN[0]);
        s.set(lpos, "ref_lon", &est, |_| ORIGIN[1]);
        s.set(lpos, "ref_alt", &est, |_| ORIGIN[2]);
        s.set(gt, "x", &truth, |t| 2.0 * t);
        s.set(gt, "y", &truth, |_| 0.0);
        s.set(gt, "z", &truth, |t| -t);
        s.set(gt, "vx", &truth, |_| 2.0);
        s.set(gt, "vy", &truth, |_| 0.0);
        s.set(gt, "vz", &truth, |_| -1.0);
        for (topic, t_s, q) in [
            ("vehicle_attitude", &est, "q"),
            ("vehicle_attitude_groundtruth", &truth, "q"),
            ("vehicle_attitude_setpoint", &est, "q_d"),
        ] {
            s.set(topic, &format!("{q}[0]"), t_s, |t| (0.5 * yaw_rad(t)).cos());
            s.set(topic, &format!("{q}[1]"), t_s, |_| 0.0);
            s.set(topic, &format!("{q}[2]"), t_s, |_| 0.0);
            s.set(topic, &format!("{q}[3]"), t_s, |t| (0.5 * yaw_rad(t)).sin());
        }
        let yaw_rate = |t: f64| if t < 10.0 { 0.05 * PI } else { 0.0 };
        s.set("vehicle_angular_velocity", "xyz[0]", &est, |_| 0.0);
        s.set("vehicle_angular_velocity", "xyz[1]", &est, |_| 0.0);
        s.set("vehicle_angular_velocity", "xyz[2]", &est, yaw_rate);
        s.set("vehicle_rates_setpoint", "roll", &est, |_| 0.0);
        s.set("vehicle_rates_setpoint", "pitch", &est, |_| 0.0);
        s.set("vehicle_rates_setpoint", "yaw", &est, yaw_rate);
        // Position control in the horizontal, velocity control vertically: the unused
        // half of each is NaN, as PX4 logs it.
        let sp = "trajectory_setpoint";
        s.set(sp, "position[0]", &est, |t| 2.0 * t);
        s.set(sp, "position[1]", &est, |_| 0.0);
        s.set(sp, "position[2]", &est, |_| f64::NAN);
        s.set(sp, "velocity[0]", &est, |_| f64::NAN);
        s.set(sp, "velocity[1]", &est, |_| f64::NAN);
        s.set(sp, "velocity[2]", &est, |t| {
            if t < 5.0 { f64::NAN } else { -1.0 }
        });
        for i in 0..12 {
            let control = move |t: f64| {
                if i < 4 {
                    0.5 + 0.01 * (t + i as f64).sin()
                } else {
                    f64::NAN
                }
            };
            s.set("actuator_motors", &format!("control[{i}]"), &est, control);
        }
        let esc = times(10.0, 0.0);
        s.set("esc_status", "esc_count", &esc, |_| 4.0);
        for i in 0..8 {
            let rpm = move |_| {
                if i < 4 {
                    6000.0 + 100.0 * i as f64
                } else {
                    0.0
                }
            };
            s.set("esc_status", &format!("esc[{i}].esc_rpm"), &esc, rpm);
        }
        let once = [0.5];
        s.set("home_position", "x", &once, |_| 0.0);
        s.set("home_position", "y", &once, |_| 0.0);
        s.set("home_position", "z", &once, |_| 0.0);
        let items = [1.0, 2.0, 3.0];
        let item = "navigator_mission_item";
        s.set(item, "latitude", &items, |k| ORIGIN[0] + 0.001 * (k - 1.0));
        s.set(item, "longitude", &items, |_| ORIGIN[1]);
        s.set(item, "altitude", &items, |k| ORIGIN[2] + 10.0 * k);
        s
    }
}
