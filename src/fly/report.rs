//! What `fly` saw and its verdict: one recorder fed alike by the in-process flight and the
//! two-process one (the truth as each can see it, and what the vehicle said), and the JSON
//! report made from it.

use autopilot::navigator::distance_to_polyline;
use nalgebra::Vector3;
use serde::Serialize;

use super::path::PlannedPoint;

/// The report's format; a reader checks it before anything else.
pub const SCHEMA: &str = "quadsitl-fly/1";

/// A touchdown faster than this is a crash, m/s.
pub const CRASH_TOUCHDOWN_MPS: f64 = 3.0;
/// Resting tilted more than this on the ground is a crash, deg.
pub const CRASH_TILT_DEG: f64 = 60.0;
/// Height above the ground under which a truth sample is on the ground, m.
const ON_GROUND_M: f64 = 0.05;
/// Height the vehicle must have reached for a later ground contact to be a landing, m.
const AIRBORNE_M: f64 = 1.0;

/// A mission item reached, with its simulated time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reached {
    pub seq: u16,
    pub t_s: f64,
}

/// Something the vehicle did or said, with its simulated time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    pub t_s: f64,
    pub text: String,
}

/// How far the truth strayed from the planned path (from home on the ground through every
/// position item as flown) while the mission flew it: from the start to the truth's
/// closest approach to the last position item on its last visit there. Judged on the
/// truth alone, so message timing (the two-process flight hears of an item reached a
/// little late) cannot move it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathFigures {
    pub max_m: f64,
    pub rms_m: f64,
    pub samples: usize,
}

/// The landing, as the truth saw it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Touchdown {
    pub t_s: f64,
    /// Downward speed at contact, m/s.
    pub speed_mps: f64,
    /// Plant NED from home, m.
    pub north_m: f64,
    pub east_m: f64,
    pub from_home_m: f64,
    /// The thrust axis's tilt once at rest, deg.
    pub resting_tilt_deg: f64,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub schema: &'static str,
    pub file: String,
    /// `in-process` or `two-process`.
    pub path: &'static str,
    pub seed: u64,
    /// Whether the mission completed and the vehicle landed intact.
    pub completed: bool,
    /// Why not, when it did not.
    pub failure: Option<String>,
    /// The plan did not end in a landing or a return, so `fly` added a return.
    pub return_added: bool,
    pub items: usize,
    pub items_reached: Vec<Reached>,
    pub path_error: Option<PathFigures>,
    pub distance_flown_m: f64,
    pub energy_used_wh: f64,
    pub touchdown: Option<Touchdown>,
    pub failsafes: Vec<Event>,
    pub modes: Vec<Event>,
    pub messages: Vec<Event>,
    pub sim_time_s: f64,
    pub time_limit_s: f64,
    pub wall_time_s: f64,
}

/// One truth sample: plant NED from home (the first sample, at rest on the ground, says
/// where the ground is).
#[derive(Debug, Clone, Copy)]
pub struct TruthSample {
    pub t_s: f64,
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_mps: Vector3<f64>,
    pub tilt_deg: f64,
}

/// Gathers a flight as it goes.
#[derive(Debug, Clone)]
pub struct Recorder {
    /// The planned path's points, for the distance to it.
    polyline: Vec<Vector3<f64>>,
    reached: Vec<Reached>,
    modes: Vec<Event>,
    messages: Vec<Event>,
    last: Option<TruthSample>,
    /// Down of the vehicle at rest on the ground, where it started, m.
    ground_d_m: Option<f64>,
    distance_m: f64,
    energy_j: f64,
    last_power: Option<(f64, f64)>,
    /// The truth's positions, for the path's figures at the end.
    track: Vec<Vector3<f64>>,
    /// Within this of a planned point is at it, m (NAV_ACC_RAD).
    acceptance_m: f64,
    been_airborne: bool,
    /// A touchdown the plant recorded, placed at the next truth sample.
    plant_touchdown: Option<(f64, f64)>,
    touchdown: Option<Touchdown>,
    mission_done: bool,
    armed: bool,
    disarmed_after_flight_s: Option<f64>,
}

impl Recorder {
    /// A recorder of a flight along `planned`, whose points count as reached within
    /// `acceptance_m`.
    pub fn new(planned: Vec<PlannedPoint>, acceptance_m: f64) -> Recorder {
        Recorder {
            polyline: super::path::planned_path(&planned),
            reached: Vec::new(),
            modes: Vec::new(),
            messages: Vec::new(),
            last: None,
            ground_d_m: None,
            distance_m: 0.0,
            energy_j: 0.0,
            last_power: None,
            track: Vec::new(),
            acceptance_m,
            been_airborne: false,
            plant_touchdown: None,
            touchdown: None,
            mission_done: false,
            armed: false,
            disarmed_after_flight_s: None,
        }
    }

    /// The path's figures over the part of the track that flew it: from lift-off (the last
    /// sample on the ground before the first one above it) to the closest approach of the
    /// last visit to the last planned point. The wait on the ground before is no part of
    /// it: it lasts as long as the client takes to start the mission, which differs between
    /// an in-process flight and one over MAVLink.
    fn path_figures(&self) -> Option<PathFigures> {
        let last = self.polyline.last()?;
        if self.polyline.len() < 2 {
            return None;
        }
        let off_last = |p: &Vector3<f64>| (p - last).norm();
        let end_of_visit = self
            .track
            .iter()
            .rposition(|p| off_last(p) <= self.acceptance_m)?;
        let start_of_visit = self.track[..end_of_visit]
            .iter()
            .rposition(|p| off_last(p) > self.acceptance_m)
            .map_or(0, |i| i + 1);
        let arrived = (start_of_visit..=end_of_visit)
            .min_by(|&a, &b| off_last(&self.track[a]).total_cmp(&off_last(&self.track[b])))?;
        let lift_off = self
            .track
            .iter()
            .position(|p| -p.z > ON_GROUND_M)
            .map_or(0, |i| i.saturating_sub(1))
            .min(arrived);
        let d: Vec<f64> = self.track[lift_off..=arrived]
            .iter()
            .map(|p| distance_to_polyline(p, &self.polyline))
            .collect();
        Some(PathFigures {
            max_m: d.iter().cloned().fold(0.0, f64::max),
            rms_m: (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt(),
            samples: d.len(),
        })
    }

    pub fn truth(&mut self, mut s: TruthSample) {
        let ground = *self.ground_d_m.get_or_insert(s.pos_ned_m.z);
        s.pos_ned_m.z -= ground;
        if let Some(prev) = self.last {
            self.distance_m += (s.pos_ned_m - prev.pos_ned_m).norm();
        }
        self.track.push(s.pos_ned_m);
        let height = -s.pos_ned_m.z;
        self.been_airborne |= height > AIRBORNE_M;
        if let Some((t_s, speed)) = self.plant_touchdown.take() {
            self.set_touchdown(t_s, speed, &s);
        } else if self.been_airborne && height < ON_GROUND_M && self.touchdown.is_none() {
            // The speed the sample before contact had (or this one's, if it is the first).
            let v = self.last.map_or(s.vel_ned_mps, |p| p.vel_ned_mps);
            self.set_touchdown(s.t_s, v.z, &s);
        }
        if let Some(td) = &mut self.touchdown {
            td.resting_tilt_deg = s.tilt_deg;
        }
        self.last = Some(s);
    }

    /// The touchdown as the plant itself recorded it (in process), in place of the one the
    /// truth samples suggest; where it was is the next sample's.
    pub fn plant_touchdown(&mut self, t_s: f64, speed_down_mps: f64) {
        if self.been_airborne {
            self.plant_touchdown = Some((t_s, speed_down_mps));
        }
    }

    fn set_touchdown(&mut self, t_s: f64, speed_down_mps: f64, at: &TruthSample) {
        let p = at.pos_ned_m;
        self.touchdown = Some(Touchdown {
            t_s,
            speed_mps: speed_down_mps,
            north_m: p.x,
            east_m: p.y,
            from_home_m: p.xy().norm(),
            resting_tilt_deg: at.tilt_deg,
        });
    }

    /// The battery's terminal voltage and current at `t_s`.
    pub fn power(&mut self, t_s: f64, volts: f64, amps: f64) {
        if let Some((t0, w0)) = self.last_power {
            self.energy_j += 0.5 * (w0 + volts * amps) * (t_s - t0).max(0.0);
        }
        self.last_power = Some((t_s, volts * amps));
    }

    pub fn item_reached(&mut self, seq: u16, t_s: f64) {
        if self.reached.last().is_none_or(|r| r.seq != seq) {
            self.reached.push(Reached { seq, t_s });
        }
    }

    pub fn mission_done(&mut self) {
        self.mission_done = true;
    }

    pub fn mode(&mut self, t_s: f64, mode: &str) {
        if self.modes.last().is_none_or(|m| m.text != mode) {
            self.modes.push(Event {
                t_s,
                text: mode.to_string(),
            });
        }
    }

    pub fn message(&mut self, t_s: f64, text: &str) {
        self.messages.push(Event {
            t_s,
            text: text.to_string(),
        });
    }

    pub fn armed(&mut self, t_s: f64, armed: bool) {
        if self.armed && !armed && self.been_airborne {
            self.disarmed_after_flight_s.get_or_insert(t_s);
        }
        self.armed = armed;
    }

    /// Landed and disarmed after having flown.
    pub fn finished(&self) -> bool {
        self.disarmed_after_flight_s.is_some()
    }

    /// The report, with the verdict: completed when every item was reached in order (the
    /// mission said done), the vehicle landed and disarmed, no failsafe acted, and the
    /// touchdown was no crash. `stopped` is why the flight ended early, if it did.
    pub fn report(&self, head: ReportHead, stopped: Option<String>) -> Report {
        let failsafes: Vec<Event> = self
            .messages
            .iter()
            .filter(|m| m.text.starts_with("Failsafe:"))
            .cloned()
            .collect();
        let crash = self.touchdown.and_then(|td| {
            if td.speed_mps > CRASH_TOUCHDOWN_MPS {
                Some(format!(
                    "crashed: touchdown at {:.2} m/s (over {CRASH_TOUCHDOWN_MPS} m/s)",
                    td.speed_mps
                ))
            } else if td.resting_tilt_deg > CRASH_TILT_DEG {
                Some(format!(
                    "crashed: resting at {:.0}° on the ground (over {CRASH_TILT_DEG}°)",
                    td.resting_tilt_deg
                ))
            } else {
                None
            }
        });
        let failure = stopped
            .or(crash)
            .or_else(|| {
                failsafes
                    .first()
                    .map(|f| format!("a failsafe acted at {:.1} s: {}", f.t_s, f.text))
            })
            .or_else(|| (!self.mission_done).then(|| "the mission did not complete".into()))
            .or_else(|| (!self.finished()).then(|| "the vehicle did not land and disarm".into()));
        Report {
            schema: SCHEMA,
            file: head.file,
            path: head.path,
            seed: head.seed,
            completed: failure.is_none(),
            failure,
            return_added: head.return_added,
            items: head.items,
            items_reached: self.reached.clone(),
            path_error: self.path_figures(),
            distance_flown_m: self.distance_m,
            energy_used_wh: self.energy_j / 3600.0,
            touchdown: self.touchdown,
            failsafes,
            modes: self.modes.clone(),
            messages: self.messages.clone(),
            sim_time_s: self.last.map_or(0.0, |s| s.t_s),
            time_limit_s: head.time_limit_s,
            wall_time_s: head.wall_time_s,
        }
    }
}

/// What the report says about the run itself.
#[derive(Debug, Clone)]
pub struct ReportHead {
    pub file: String,
    pub path: &'static str,
    pub seed: u64,
    pub return_added: bool,
    pub items: usize,
    pub time_limit_s: f64,
    pub wall_time_s: f64,
}

impl Report {
    /// The human summary (for stderr).
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{}: {} ({} flight, seed {}): {} items reached ({} in the plan) in {:.1} simulated s",
            self.file,
            if self.completed {
                "completed"
            } else {
                "NOT completed"
            },
            self.path,
            self.seed,
            self.items_reached.len(),
            self.items,
            self.sim_time_s
        );
        if let Some(p) = self.path_error {
            s += &format!(
                "; off the planned path by {:.2} m at most, {:.2} m RMS",
                p.max_m, p.rms_m
            );
        }
        s += &format!(
            "; flew {:.0} m on {:.2} Wh",
            self.distance_flown_m, self.energy_used_wh
        );
        if let Some(td) = self.touchdown {
            s += &format!(
                "; touchdown at {:.2} m/s, {:.1} m from home",
                td.speed_mps, td.from_home_m
            );
        }
        if self.return_added {
            s += "; the plan did not end in a landing, so a return was added";
        }
        if let Some(f) = &self.failure {
            s += &format!("\n  why: {f}");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flight 1 m east of a straight 10 m climb, after `wait` samples on the ground at home.
    fn climb_beside_the_path(wait: usize) -> Option<PathFigures> {
        let planned = vec![PlannedPoint {
            seq: 1,
            ned_m: Vector3::new(0.0, 0.0, -10.0),
        }];
        let mut rec = Recorder::new(planned, 0.5);
        let sample = |k: usize, pos_ned_m| TruthSample {
            t_s: k as f64 * 0.02,
            pos_ned_m,
            vel_ned_mps: Vector3::zeros(),
            tilt_deg: 0.0,
        };
        for k in 0..wait {
            rec.truth(sample(k, Vector3::zeros()));
        }
        for k in 0..=100 {
            let up = k as f64 * 0.1;
            // Off the path sideways by 1 m once above the ground, then onto its end.
            let east = if k == 100 { 0.0 } else { 1.0 };
            rec.truth(sample(wait + k, Vector3::new(0.0, east, -up)));
        }
        rec.path_figures()
    }

    #[test]
    fn the_wait_on_the_ground_before_lift_off_is_not_judged() {
        let prompt = climb_beside_the_path(1).expect("judged");
        let late = climb_beside_the_path(500).expect("judged");
        assert_eq!(prompt.samples, late.samples);
        assert_eq!(prompt.rms_m, late.rms_m);
        assert!(prompt.rms_m > 0.95, "{prompt:?}");
    }
}
