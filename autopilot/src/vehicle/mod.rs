//! The vehicle: the flight core, the commander's state machine and the navigator, stepped
//! together once per sensor frame. Pure: the simulated clock comes with each frame; the
//! second clock SPEC §4 names (`client_us`: wall time in a process, simulated time
//! in-process) comes with every call that waits on a person or a client.

mod airborne;
mod commands;
mod geofence;
mod manual;
mod modes;
mod supervise;

pub use geofence::FenceRefusal;
pub use manual::{ManualControl, ManualParams, StickScale, Sticks};

use airframe::frames::{Euler, Geodetic};
use airframe::{Airframe, MAX_ROTORS};
use missions::{Fence, Mission};

use crate::commander::{
    BatteryLevel, Command, CommandResult, EscSample, FailsafeAction, GeofenceMonitor,
    HealthMonitor, LandDetector, LandDetectorParams, Mode, Notice, RotorMonitor, Severity,
};
use crate::control::TrajectorySetpoint;
use crate::estimator::{Estimate, Resets};
use crate::flight::{FlightCore, Output, Setpoint};
use crate::hysteresis::Sustained;
use crate::navigator::{NavEvent, NavInput, Navigator};
use crate::params::VehicleParams;
use crate::sensors::{EscReport, SensorInput};
use crate::status::{
    BatterySample, Health, Home, LandedState, MissionStatus, SystemState, VehicleStatus,
};

/// The navigator and the manual modes run at the position loop's 50 Hz.
const NAV_PERIOD_US: u64 = 20_000;
/// Height above where the vehicle last stood from which it is clear of the ground, m.
const CLEAR_OF_GROUND_M: f64 = 1.0;

/// When a client's input (sticks, offboard setpoint) arrived, by the client clock.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stamped<T> {
    value: T,
    client_us: u64,
}

/// The whole autopilot of one vehicle.
#[derive(Debug, Clone)]
pub struct Vehicle {
    params: VehicleParams,
    core: FlightCore,
    navigator: Navigator,
    land: LandDetector,
    manual: ManualControl,
    motor_count: usize,

    armed: bool,
    mode: Mode,
    home: Option<Home>,
    /// Altitude AMSL to take off to once armed in AUTO.TAKEOFF.
    pending_takeoff_amsl_m: Option<f64>,
    /// Client time of arming (COM_DISARM_PRFLT counts from it).
    armed_client_us: Option<u64>,
    /// Airborne at least once since arming.
    flown_since_arm: bool,
    /// On the ground after a flight (COM_DISARM_LAND counts it).
    landed_after_flight: Sustained,
    /// The failsafe acting now, if any.
    failsafe: Option<FailsafeAction>,
    /// Started in the air and the estimate not yet valid on every axis: position loss cannot
    /// be judged before the estimator first had a position, nor a rotor by the body's
    /// response before it knows the body's attitude (on the ground, arming waits for both).
    awaiting_estimate: bool,
    /// The geofence (uploaded with mission_type FENCE) and its watch.
    fence: Fence,
    geofence: GeofenceMonitor,
    battery_level: BatteryLevel,
    /// Client time of the latest GCS heartbeat (the data link is watched once one came).
    gcs_heartbeat_client_us: Option<u64>,
    data_link_lost: bool,
    offboard_sp: Option<Stamped<Setpoint>>,
    sticks: Option<Stamped<Sticks>>,

    time_us: u64,
    client_us: u64,
    next_nav_us: u64,
    last_nav_us: Option<u64>,
    nav_setpoint: Option<TrajectorySetpoint>,
    /// The estimate's resets the setpoints have moved with.
    resets_seen: Resets,
    health: HealthMonitor,
    battery: Option<BatterySample>,
    /// The rotor-failure detector and what it found.
    rotors: RotorMonitor,
    /// The rotor found lost (physical index) and when, µs of simulated time.
    motor_lost: Option<(usize, u64)>,
    /// The ESCs' latest report.
    esc: Option<EscSample>,
    /// Each rotor's name and PX4 motor number, physical order, for notices.
    rotor_names: Vec<String>,
    /// Each rotor's HIL channel, physical order.
    rotor_channels: Vec<usize>,
    output: Output,
    notices: Vec<Notice>,
    nav_events: Vec<NavEvent>,
}

impl Vehicle {
    /// A disarmed vehicle on the ground, flying its own copy of `airframe`.
    pub fn new(airframe: &Airframe, params: VehicleParams) -> Vehicle {
        Vehicle {
            core: FlightCore::new(airframe, params.flight.clone()),
            navigator: Navigator::new(params.navigator),
            land: LandDetector::new(LandDetectorParams::default()),
            manual: ManualControl::default(),
            motor_count: airframe.rotors.len(),
            params,
            armed: false,
            mode: Mode::Loiter,
            home: None,
            pending_takeoff_amsl_m: None,
            armed_client_us: None,
            flown_since_arm: false,
            landed_after_flight: Sustained::default(),
            failsafe: None,
            awaiting_estimate: false,
            fence: Fence::default(),
            geofence: GeofenceMonitor::default(),
            battery_level: BatteryLevel::Ok,
            gcs_heartbeat_client_us: None,
            data_link_lost: false,
            offboard_sp: None,
            sticks: None,
            time_us: 0,
            client_us: 0,
            next_nav_us: 0,
            last_nav_us: None,
            nav_setpoint: None,
            resets_seen: Resets::default(),
            health: HealthMonitor::default(),
            battery: None,
            rotors: RotorMonitor::new(airframe),
            motor_lost: None,
            esc: None,
            rotor_names: airframe
                .rotors
                .iter()
                .map(|r| format!("Motor {} ({})", r.channel + 1, r.name))
                .collect(),
            rotor_channels: airframe.rotors.iter().map(|r| r.channel).collect(),
            output: Output {
                armed: false,
                controls: [0.0; 16],
            },
            notices: Vec::new(),
            nav_events: Vec::new(),
        }
    }

    /// One sensor frame: estimate, decide, control. `client_us` is the client clock now.
    pub fn step(&mut self, input: &SensorInput, client_us: u64) -> Output {
        self.time_us = input.imu.time_us;
        self.client_us = client_us;
        self.health.on_sensors(input);
        self.core.set_in_air(!self.land.landed());
        self.core
            .set_clear_of_ground(self.clear_of_ground(self.core.estimate()));
        let setpoint = self.setpoint();
        self.output = self.core.step(input, &setpoint);
        self.supervise();
        self.output
    }

    /// A command from a ground station; `client_us` is the client clock now.
    pub fn command(&mut self, cmd: Command, client_us: u64) -> CommandResult {
        self.client_us = client_us;
        commands::handle(self, cmd)
    }

    /// Simulated time of the latest frame, µs.
    pub fn time_us(&self) -> u64 {
        self.time_us
    }

    /// The parameters in use.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// New parameters, effective from the next frame (nothing is reset).
    pub fn set_params(&mut self, params: VehicleParams) {
        self.core.set_params(&params.flight);
        self.navigator.set_params(params.navigator);
        self.params = params;
    }

    /// What the ESCs report, by HIL channel; taken in the physical order of the rotors.
    pub fn on_esc(&mut self, report: &EscReport) {
        let mut speed_radps = [None; MAX_ROTORS];
        for (s, &channel) in speed_radps.iter_mut().zip(&self.rotor_channels) {
            *s = report.speed_radps.get(channel).copied().flatten();
        }
        self.core.on_esc(&speed_radps);
        self.esc = Some(EscSample {
            time_us: report.time_us,
            speed_radps,
        });
    }

    /// "Motor k (Mi)" for physical rotor `index`.
    fn rotor_name(&self, index: usize) -> String {
        self.rotor_names
            .get(index)
            .cloned()
            .unwrap_or_else(|| format!("Rotor {}", index + 1))
    }

    /// The rotor found lost, if any (physical index, 0 = M1).
    pub fn motor_lost(&self) -> Option<usize> {
        self.motor_lost.map(|(index, _)| index)
    }

    /// A battery measurement.
    pub fn on_battery(&mut self, sample: BatterySample) {
        if sample.voltage_v.is_finite() && sample.remaining.is_finite() {
            self.battery = Some(sample);
        }
    }

    /// A ground station's heartbeat arrived (the data link is alive).
    pub fn on_gcs_heartbeat(&mut self, client_us: u64) {
        self.gcs_heartbeat_client_us = Some(client_us);
        if self.data_link_lost {
            self.data_link_lost = false;
            self.notice(Severity::Info, "Data link regained");
        }
    }

    /// Stick positions from MANUAL_CONTROL.
    pub fn on_sticks(&mut self, sticks: Sticks, client_us: u64) {
        self.sticks = Some(Stamped {
            value: sticks,
            client_us,
        });
    }

    /// An offboard setpoint (SET_POSITION_TARGET_*, SET_ATTITUDE_TARGET), already in the
    /// local NED frame. `Idle` is refused (offboard cannot stop the motors in the air).
    pub fn on_offboard(&mut self, setpoint: Setpoint, client_us: u64) {
        if setpoint != Setpoint::Idle {
            self.offboard_sp = Some(Stamped {
                value: setpoint,
                client_us,
            });
        }
    }

    /// Replaces the mission (a hold replaces a mission being flown).
    pub fn set_mission(&mut self, mission: Mission) {
        self.navigator.set_mission(mission);
        if self.mode == Mode::Mission && self.armed {
            self.notice(Severity::Info, "Mission replaced: holding");
            self.enter_mode(Mode::Loiter);
        }
    }

    /// The mission on board.
    pub fn mission(&self) -> &Mission {
        self.navigator.mission()
    }

    /// Makes item `seq` the current one; `false` when out of range.
    pub fn set_mission_current(&mut self, seq: u16) -> bool {
        let ok = self.navigator.set_current(seq);
        if ok {
            self.nav_events.push(NavEvent::CurrentChanged(seq));
        }
        ok
    }

    /// The mission's state for telemetry.
    pub fn mission_status(&self) -> MissionStatus {
        self.navigator.mission_status()
    }

    /// The estimator's output.
    pub fn estimate(&self) -> Estimate {
        *self.core.estimate()
    }

    /// Fly position and velocity setpoints with a state-feedback law on `gain`
    /// ([`FlightCore::fly_lqr`]).
    pub fn fly_lqr(&mut self, gain: crate::control::LqrGain) {
        self.core.fly_lqr(gain);
    }

    /// Fly an identification manoeuvre on top of the holds (`None`: stop); see
    /// [`FlightCore::set_excitation`].
    pub fn set_excitation(&mut self, excitation: Option<crate::control::Excitation>) {
        self.core.set_excitation(excitation);
    }

    /// The flight core (for logs and tests).
    pub fn core(&self) -> &FlightCore {
        &self.core
    }

    /// Whether the motors are armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The home position, once set.
    pub fn home(&self) -> Option<Home> {
        self.home
    }

    /// Notices since the last call (STATUSTEXT), oldest first.
    pub fn take_notices(&mut self) -> Vec<Notice> {
        std::mem::take(&mut self.notices)
    }

    /// Navigator events since the last call (MISSION_ITEM_REACHED, MISSION_CURRENT).
    pub fn take_nav_events(&mut self) -> Vec<NavEvent> {
        std::mem::take(&mut self.nav_events)
    }

    /// Everything telemetry reports.
    pub fn status(&self) -> VehicleStatus {
        let est = *self.core.estimate();
        let health = self.health(&est);
        VehicleStatus {
            time_us: self.time_us,
            armed: self.armed,
            mode: self.mode,
            landed: self.landed_state(),
            system_state: self.system_state(&est),
            estimate: est,
            home: self.home,
            gps: self.health.last_gps(),
            baro_alt_amsl_m: self.health.baro_alt_amsl_m(),
            battery: self.battery,
            battery_level: self.battery_level,
            controls: self.output.controls,
            motor_count: self.motor_count,
            thrust_norm: self.core.thrust_norm(),
            mission: self.navigator.mission_status(),
            health,
        }
    }

    fn landed_state(&self) -> LandedState {
        if self.land.landed() {
            LandedState::OnGround
        } else if self.mode == Mode::Takeoff {
            LandedState::Takeoff
        } else if self.navigator.is_landing() && self.mode.is_auto() {
            LandedState::Landing
        } else {
            LandedState::InAir
        }
    }

    /// In the air and a metre clear of where it last stood: gear contact makes torques no
    /// rotor does, so the rotor monitor and the IMU vote judge the body only there.
    pub(super) fn clear_of_ground(&self, est: &Estimate) -> bool {
        !self.awaiting_estimate
            && !self.land.landed()
            && self.land.height_above_ground_m(est.pos_ned_m.z) > CLEAR_OF_GROUND_M
    }

    fn system_state(&self, est: &Estimate) -> SystemState {
        if !est.flags.attitude_valid && !self.armed {
            SystemState::Boot
        } else if self.armed
            && (self.battery_level == BatteryLevel::Emergency
                || (self.motor_lost.is_some() && self.motor_count == 4)
                || self.core.on_imu_model())
        {
            SystemState::Emergency
        } else if (self.failsafe.is_some() || est.attitude_fault || self.motor_lost.is_some())
            && self.armed
        {
            SystemState::Critical
        } else if self.armed {
            SystemState::Active
        } else {
            SystemState::Standby
        }
    }

    fn health(&self, est: &Estimate) -> Health {
        let mut h = self.health.health(est, self.core.imu_voter());
        h.motors = self.motor_lost.is_none();
        h.prearm = commands::prearm_facts(self, est, &h)
            .is_some_and(|f| crate::commander::prearm_check(&f, &self.params.commander).is_ok());
        h
    }

    fn notice(&mut self, severity: Severity, text: impl Into<String>) {
        self.notices.push(Notice {
            severity,
            text: text.into(),
        });
    }

    /// The navigator's view of the vehicle, once the estimator has an origin.
    fn nav_input(&self) -> Option<NavInput> {
        let est = self.core.estimate();
        let origin = est.origin?;
        Some(NavInput {
            time_us: self.time_us,
            pos_ned_m: est.pos_ned_m,
            vel_ned_mps: est.vel_ned_mps,
            yaw_rad: Euler::from_quaternion(&est.attitude).yaw_rad,
            origin,
            home: self.home,
            landed: self.land.landed(),
        })
    }

    /// The present position, geodetic, once there is an origin.
    fn position(&self) -> Option<Geodetic> {
        self.core.estimate().global_position()
    }

    /// Disarms (with a notice saying why) and returns the vehicle to a mode it can arm in.
    fn disarm(&mut self, why: &str) {
        self.armed = false;
        self.armed_client_us = None;
        self.flown_since_arm = false;
        self.landed_after_flight.reset();
        self.failsafe = None;
        self.nav_setpoint = None;
        self.notice(Severity::Info, format!("Disarmed ({why})"));
        if matches!(self.mode, Mode::Land | Mode::Rtl | Mode::Takeoff) {
            self.mode = Mode::Loiter;
        }
    }
}
