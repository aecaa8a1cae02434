//! Where the mission stands — the current item, its state, how often each DO_JUMP has
//! jumped — and what each item asks the vehicle to do, in the local frame. DO items take
//! effect as they are passed; the same code looks ahead (on copies) to round corners, so
//! the look-ahead and the flight agree.

use missions::{Mission, MissionItem};
use nalgebra::Vector3;

use super::NavigatorParams;
use super::frame::Frame;
use crate::status::{MissionState, MissionStatus};

/// The mission and how far it has got.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Progress {
    pub mission: Mission,
    pub current: u16,
    pub state: MissionState,
    /// Jumps made by each DO_JUMP item so far.
    jumps: Vec<u32>,
}

/// What one NAV item asks for, in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Target {
    /// Fly to `pos`; reached within `radius_m` horizontally (and NAV_MC_ALT_RAD
    /// vertically); then hold `hold_s`. `through`: a waypoint flown through, its corner
    /// rounded.
    Point {
        pos: Vector3<f64>,
        radius_m: f64,
        hold_s: f64,
        yaw: Option<f64>,
        through: bool,
    },
    /// Climb (or descend) straight to local down-coordinate `z`.
    Climb { z: f64 },
    /// Land, at this horizontal position first if given.
    Land { north_east: Option<(f64, f64)> },
    /// Hand over to RTL.
    Return,
    /// Hold where the trajectory ends (where the item before left the vehicle) for
    /// `time_s`, counted from the item's start.
    Delay { time_s: f64 },
}

/// A NAV item ahead and the cruise speed that will be in effect flying to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ahead {
    pub seq: usize,
    pub target: Option<Target>,
    pub speed: Option<f64>,
}

impl Progress {
    /// An empty mission.
    pub fn new() -> Self {
        Self::with(Mission::default())
    }

    /// `mission`, not started.
    pub fn with(mission: Mission) -> Self {
        let state = if mission.items.is_empty() {
            MissionState::NoMission
        } else {
            MissionState::NotStarted
        };
        Self {
            jumps: vec![0; mission.items.len()],
            mission,
            current: 0,
            state,
        }
    }

    /// Back to the first item with every jump counter cleared.
    pub fn rewind(&mut self) {
        self.current = 0;
        self.jumps.iter_mut().for_each(|j| *j = 0);
    }

    /// As telemetry reports it.
    pub fn status(&self) -> MissionStatus {
        MissionStatus {
            count: self.mission.items.len().min(u16::MAX as usize) as u16,
            current: self.current,
            state: self.state,
        }
    }

    /// From `seq` on, apply the DO items passed (their indices pushed to `applied`) until a
    /// NAV item: its index, or None past the end (or in a loop of jumps with no NAV item).
    pub fn resolve(
        &mut self,
        seq: usize,
        speed: &mut Option<f64>,
        applied: &mut Vec<u16>,
    ) -> Option<usize> {
        resolve(&self.mission.items, seq, &mut self.jumps, speed, applied)
    }

    /// The next two NAV items after `seq` as they will come, without changing anything.
    pub fn ahead(
        &self,
        seq: usize,
        speed: Option<f64>,
        frame: &Frame,
        p: &NavigatorParams,
    ) -> [Option<Ahead>; 2] {
        let mut jumps = self.jumps.clone();
        let mut speed = speed;
        let mut out = [None, None];
        let mut from = seq + 1;
        for slot in &mut out {
            let Some(n) = resolve(
                &self.mission.items,
                from,
                &mut jumps,
                &mut speed,
                &mut Vec::new(),
            ) else {
                break;
            };
            *slot = Some(Ahead {
                seq: n,
                target: self.target(n, frame, p),
                speed,
            });
            from = n + 1;
        }
        out
    }

    /// What item `seq` asks for (None: not a NAV item, or its position is unusable).
    pub fn target(&self, seq: usize, frame: &Frame, p: &NavigatorParams) -> Option<Target> {
        let positive = |v: Option<f64>| v.filter(|r| r.is_finite() && *r > 0.0);
        let yaw = |d: Option<f64>| d.filter(|y| y.is_finite()).map(f64::to_radians);
        match self.mission.items.get(seq)? {
            MissionItem::Waypoint(w) => {
                let hold_s = positive(Some(w.hold_s)).unwrap_or(0.0);
                Some(Target::Point {
                    pos: frame.position(&w.position)?,
                    radius_m: positive(w.acceptance_radius_m).unwrap_or(p.nav_acc_rad),
                    hold_s,
                    yaw: yaw(w.yaw_deg),
                    through: hold_s == 0.0,
                })
            }
            MissionItem::LoiterTime {
                position,
                time_s,
                yaw_deg,
            } => Some(Target::Point {
                pos: frame.position(position)?,
                radius_m: p.nav_acc_rad,
                hold_s: positive(Some(*time_s)).unwrap_or(0.0),
                yaw: yaw(*yaw_deg),
                through: false,
            }),
            MissionItem::Takeoff { alt, .. } => Some(Target::Climb {
                z: frame.z_of(alt)?,
            }),
            MissionItem::Land { lat_lon_deg, .. } => Some(Target::Land {
                north_east: match lat_lon_deg {
                    Some((lat, lon)) => {
                        let p = frame.at(*lat, *lon, 0.0)?;
                        Some((p.x, p.y))
                    }
                    None => None,
                },
            }),
            MissionItem::ReturnToLaunch => Some(Target::Return),
            MissionItem::Delay { time_s } => Some(Target::Delay {
                time_s: positive(Some(*time_s)).unwrap_or(0.0),
            }),
            MissionItem::ChangeSpeed { .. }
            | MissionItem::Jump { .. }
            | MissionItem::Payload { .. } => None,
        }
    }
}

fn resolve(
    items: &[MissionItem],
    seq: usize,
    jumps: &mut [u32],
    speed: &mut Option<f64>,
    applied: &mut Vec<u16>,
) -> Option<usize> {
    let mut i = seq;
    // Every pass either moves on or spends a jump; a jump loop with no NAV item in it
    // would spin, so the passes are bounded.
    for _ in 0..(4 * items.len() + 16) {
        match items.get(i)? {
            MissionItem::ChangeSpeed { speed_mps } => {
                match speed_mps {
                    Some(s) if s.is_finite() && *s > 0.0 => *speed = Some(*s),
                    Some(_) => {}
                    None => *speed = None,
                }
                applied.push(i as u16);
                i += 1;
            }
            // Nothing to drive: passed at once, reported like any DO item.
            MissionItem::Payload { .. } => {
                applied.push(i as u16);
                i += 1;
            }
            MissionItem::Jump { target, repeat } => {
                let done = jumps.get(i).copied().unwrap_or(0);
                if *repeat < 0 || done < *repeat as u32 {
                    if let Some(j) = jumps.get_mut(i) {
                        *j = j.saturating_add(1);
                    }
                    i = *target as usize;
                } else {
                    i += 1;
                }
            }
            _ => return Some(i),
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp() -> MissionItem {
        MissionItem::Land {
            lat_lon_deg: None,
            yaw_deg: None,
        }
    }

    #[test]
    fn jumps_repeat_then_fall_through() {
        let items = vec![
            wp(),
            wp(),
            MissionItem::Jump {
                target: 0,
                repeat: 2,
            },
            wp(),
        ];
        let mut p = Progress::with(Mission { items });
        let mut speed = None;
        let mut order = vec![];
        let mut at = p.resolve(0, &mut speed, &mut vec![]);
        while let Some(n) = at {
            order.push(n);
            at = p.resolve(n + 1, &mut speed, &mut vec![]);
        }
        assert_eq!(order, [0, 1, 0, 1, 0, 1, 3]);
    }

    #[test]
    fn speed_changes_apply_as_passed_and_loops_without_nav_items_end() {
        let items = vec![
            MissionItem::ChangeSpeed {
                speed_mps: Some(3.0),
            },
            wp(),
            MissionItem::ChangeSpeed { speed_mps: None },
            MissionItem::Jump {
                target: 3,
                repeat: -1,
            },
        ];
        let mut p = Progress::with(Mission { items });
        let mut speed = Some(7.0);
        let mut applied = vec![];
        assert_eq!(p.resolve(0, &mut speed, &mut applied), Some(1));
        assert_eq!((speed, applied.as_slice()), (Some(3.0), &[0u16][..]));
        assert_eq!(p.resolve(2, &mut speed, &mut applied), None);
        assert_eq!(speed, None);
    }
}
