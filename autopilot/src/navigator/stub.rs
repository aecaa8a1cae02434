//! TEMPORARY STUB (replaced by the nav branch).
use super::*;
use crate::control::TrajectorySetpoint;
use crate::status::{MissionState, MissionStatus};
use missions::Mission;
#[derive(Debug, Clone)]
pub struct Navigator {
    params: NavigatorParams,
    mission: Mission,
    current: u16,
    task: Option<Task>,
    hold: Option<Vector3<f64>>,
    landing: bool,
}
impl Navigator {
    pub fn new(params: NavigatorParams) -> Self {
        Self {
            params,
            mission: Mission::default(),
            current: 0,
            task: None,
            hold: None,
            landing: false,
        }
    }
    pub fn set_params(&mut self, params: NavigatorParams) {
        self.params = params;
    }
    pub fn set_mission(&mut self, mission: Mission) {
        self.mission = mission;
        self.current = 0;
    }
    pub fn mission(&self) -> &Mission {
        &self.mission
    }
    pub fn set_current(&mut self, seq: u16) -> bool {
        if (seq as usize) < self.mission.items.len() {
            self.current = seq;
            true
        } else {
            false
        }
    }
    pub fn mission_status(&self) -> MissionStatus {
        MissionStatus {
            count: self.mission.items.len() as u16,
            current: self.current,
            state: if self.mission.items.is_empty() {
                MissionState::NoMission
            } else {
                MissionState::NotStarted
            },
        }
    }
    pub fn set_cruise_speed(&mut self, _speed_mps: Option<f64>) {}
    pub fn start(&mut self, task: Task, input: &NavInput) {
        self.task = Some(task);
        self.hold = Some(input.pos_ned_m);
        self.landing = false;
        if let Task::Takeoff { alt_amsl_m } = task {
            let mut h = input.pos_ned_m;
            h.z = -(alt_amsl_m - input.origin.alt_amsl_m);
            self.hold = Some(h);
        }
    }
    pub fn task(&self) -> Option<Task> {
        self.task
    }
    pub fn is_landing(&self) -> bool {
        self.landing
    }
    pub fn step(&mut self, input: &NavInput, events: &mut Vec<NavEvent>) -> TrajectorySetpoint {
        let hold = *self.hold.get_or_insert(input.pos_ned_m);
        match self.task {
            Some(Task::Land) | Some(Task::Rtl) => {
                if !self.landing {
                    self.landing = true;
                    events.push(NavEvent::LandingStarted);
                }
                let mut sp = TrajectorySetpoint::position(hold, input.yaw_rad);
                sp.pos_ned_m.z = f64::NAN;
                sp.vel_ned_mps.z = self.params.mpc_land_speed;
                sp
            }
            Some(Task::Takeoff { .. }) => {
                if (input.pos_ned_m.z - hold.z).abs() < self.params.nav_mc_alt_rad {
                    events.push(NavEvent::TakeoffDone);
                    self.task = Some(Task::Loiter);
                }
                TrajectorySetpoint::position(hold, input.yaw_rad)
            }
            _ => TrajectorySetpoint::position(hold, input.yaw_rad),
        }
    }
}
