//! The plant pipeline, one physics step at a time: actuator commands → rotor commands
//! (command map, faults) → wind → air density → RK4 → battery → ground-contact bookkeeping
//! → the fault schedule's changes now due. Sensors are sampled on request at the HIL frame
//! instants.

use airframe::frames::{Euler, GRAVITY_MPS2, Geodetic};
use airframe::{Airframe, Effects, MAX_CHANNELS, MAX_ROTORS, omega_from_command};
use nalgebra::{UnitQuaternion, Vector3};

use crate::battery::BatteryState;
use crate::dynamics::{Inputs, Model, State, derivative, evaluate, rk4_step};
use crate::environment::{Wind, WindConfig, density_ratio};
use crate::esc::{EscLink, EscLinkConfig};
use crate::faults::{Fault, FaultError, FaultSchedule, FaultState, FiredFault, Hardware};
use crate::sensors::{MagField, SensorConfig, SensorFrame, SensorSuite, SensorTruth};

/// Everything that fixes a plant run.
#[derive(Debug, Clone)]
pub struct PlantConfig {
    pub airframe: Airframe,
    /// The effects beyond the core model that run (the airframe's own, possibly narrowed).
    pub effects: Effects,
    pub home: Geodetic,
    pub wind: WindConfig,
    pub sensors: SensorConfig,
    pub mag_field: MagField,
    pub seed: u64,
    /// Physics step, µs (1000 = 1 kHz).
    pub physics_dt_us: u64,
    /// The charge the pack never drains below, 0..1 (PX4 SITL's SIM_BAT_MIN_PCT: a SITL at
    /// 100× real time would otherwise empty a pack while a script waits; 0 = physics only).
    pub battery_min_soc: f64,
    /// Faults on a timeline of simulated time, fired from inside [`Plant::step`].
    pub faults: FaultSchedule,
    /// What the ESC link does to commands: delay frames, DShot quantization (none by
    /// default).
    pub esc_link: EscLinkConfig,
}

impl PlantConfig {
    /// Defaults around an airframe: its own effects, default home, calm air, default
    /// sensors, seed 0, 1 kHz physics.
    pub fn new(airframe: Airframe) -> PlantConfig {
        PlantConfig {
            effects: airframe.effects,
            airframe,
            home: airframe::frames::DEFAULT_HOME,
            wind: WindConfig::default(),
            sensors: SensorConfig::preset(crate::sensors::SensorPreset::Default),
            mag_field: MagField::default(),
            seed: 0,
            physics_dt_us: 1000,
            battery_min_soc: 0.0,
            faults: FaultSchedule::new(),
            esc_link: EscLinkConfig::default(),
        }
    }
}

/// How the rotors are being commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RotorCommand {
    /// HIL_ACTUATOR_CONTROLS: normalized commands per HIL channel and the armed flag.
    Normalized {
        armed: bool,
        controls: [f64; MAX_CHANNELS],
    },
    /// Rotor speeds directly, physical order (open-loop replay).
    Speed([f64; MAX_ROTORS]),
}

/// A command arranged by physical rotor, as each physics step maps it.
#[derive(Debug, Clone, Copy)]
enum RotorTargets {
    /// Each rotor's normalized command (from its channel) and the armed flag.
    Normalized {
        armed: bool,
        controls: [f64; MAX_ROTORS],
    },
    /// Speeds, non-finite and negative ones made 0.
    Speed([f64; MAX_ROTORS]),
}

impl RotorTargets {
    fn from_command(command: &RotorCommand, airframe: &Airframe) -> RotorTargets {
        match command {
            RotorCommand::Normalized { armed, controls } => {
                let mut by_rotor = [0.0; MAX_ROTORS];
                for (u, rotor) in by_rotor.iter_mut().zip(&airframe.rotors) {
                    *u = controls[rotor.channel];
                }
                RotorTargets::Normalized {
                    armed: *armed,
                    controls: by_rotor,
                }
            }
            RotorCommand::Speed(w) => {
                let mut speeds = [0.0; MAX_ROTORS];
                for (s, &w) in speeds.iter_mut().zip(&w[..airframe.rotor_count()]) {
                    *s = if w.is_finite() { w.max(0.0) } else { 0.0 };
                }
                RotorTargets::Speed(speeds)
            }
        }
    }
}

/// One rotor as its ESC measures it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EscReading {
    pub speed_radps: f64,
    pub current_a: f64,
}

/// How long the vehicle must have been off the ground for its next contact to be a landing,
/// µs: a bounce's re-contact, or a gear point lifting and settling as the vehicle tips on
/// the ground, comes sooner and is not the touchdown.
const LANDING_AFTER_AIRBORNE_US: u64 = 500_000;

/// The moment the vehicle last landed: its first contact after at least 0.5 s off the
/// ground, with the velocity it had then.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    pub time_us: u64,
    pub vel_ned_mps: Vector3<f64>,
}

/// Ground truth, for judging, logs and the HIL_STATE_QUATERNION stream.
#[derive(Debug, Clone, Copy)]
pub struct Truth {
    pub time_us: u64,
    pub state: State,
    pub vel_ned_mps: Vector3<f64>,
    pub accel_ned_mps2: Vector3<f64>,
    pub specific_force_body_mps2: Vector3<f64>,
    pub position: Geodetic,
    pub battery: BatteryState,
    pub in_contact: bool,
    pub last_touchdown: Option<Touchdown>,
}

impl Truth {
    /// The attitude as ZYX Euler angles (worked out on demand: the truth streamed at 50 Hz
    /// for logs carries the quaternion alone).
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.state.attitude())
    }
}

/// Sensor frames further apart than this are not one interval of the accelerometers'
/// integration (the plant was paused or reset), µs.
const MAX_ACCEL_WINDOW_US: u64 = 20_000;

/// The simulated vehicle and its world.
#[derive(Debug, Clone)]
pub struct Plant {
    airframe: Airframe,
    model: Model,
    home: Geodetic,
    physics_dt_us: u64,
    battery_min_soc: f64,
    time_us: u64,
    state: State,
    /// The motors' commands, per physical rotor (mapped once per frame, not per step).
    targets: RotorTargets,
    /// Commands on their way to the motors.
    esc_link: EscLink,
    battery: BatteryState,
    wind: Wind,
    wind_ned_mps: Vector3<f64>,
    density_ratio: f64,
    /// Altitude at which `density_ratio` was last computed.
    density_alt_m: f64,
    sensors: SensorSuite,
    faults: FaultState,
    schedule: FaultSchedule,
    /// The schedule's changes since the edge last took them.
    fired: Vec<FiredFault>,
    in_contact: bool,
    /// When the vehicle last left the ground (`None` while it has never been off it).
    left_ground_us: Option<u64>,
    last_touchdown: Option<Touchdown>,
    /// When the accelerometers last sampled, with the velocity and attitude then: they
    /// report the mean specific force since, as a MEMS part's delta velocity does.
    last_accel_sample: Option<(u64, Vector3<f64>, UnitQuaternion<f64>)>,
}

impl Plant {
    /// A plant starting from `initial` at simulated time 0, disarmed.
    pub fn new(config: PlantConfig, initial: State) -> Plant {
        let model = Model::new(&config.airframe, config.effects);
        let battery = BatteryState::full(&config.airframe.battery);
        // Until something commands them, the rotors keep the speeds the initial state gives
        // them: stopped at rest on the ground, at hover for a start in the air (a plant runs
        // free until its autopilot first answers, SPEC §3, and must not drop meanwhile).
        let targets =
            RotorTargets::from_command(&RotorCommand::Speed(initial.rotor_radps), &config.airframe);
        let mut plant = Plant {
            sensors: SensorSuite::new(
                config.sensors,
                config.airframe.imu_count,
                config.home,
                config.mag_field,
                config.seed,
            ),
            wind: Wind::new(config.wind, config.seed),
            wind_ned_mps: config.wind.mean_ned_mps,
            airframe: config.airframe,
            model,
            home: config.home,
            physics_dt_us: config.physics_dt_us.max(1),
            battery_min_soc: config.battery_min_soc.clamp(0.0, 1.0),
            time_us: 0,
            state: initial,
            targets,
            esc_link: EscLink::new(config.esc_link),
            battery,
            density_ratio: 1.0,
            density_alt_m: f64::NAN,
            faults: FaultState::default(),
            schedule: config.faults,
            fired: Vec::new(),
            in_contact: false,
            left_ground_us: None,
            last_touchdown: None,
            last_accel_sample: None,
        };
        plant.update_density();
        plant.in_contact = plant.touching();
        if !plant.in_contact {
            // Started in the air: off the ground since time 0.
            plant.left_ground_us = Some(0);
        }
        // What is due at time 0 holds from the first step and the first sensor frame.
        plant.fire_due_faults();
        plant
    }

    /// The level vehicle resting on its gear at home, rotors stopped (contact equilibrium).
    pub fn resting_state(airframe: &Airframe, effects: Effects) -> State {
        let law = crate::dynamics::contact::ContactLaw::from_gear(&airframe.gear);
        let pd = if effects.ground_contact {
            law.resting_pd_m(airframe.mass_kg * GRAVITY_MPS2)
        } else {
            0.0
        };
        State::at_rest(Vector3::new(0.0, 0.0, pd))
    }

    /// Hovering level at `pos_ned_m`, rotors at the hover speed for the air density there.
    pub fn hovering_state(config: &PlantConfig, pos_ned_m: Vector3<f64>) -> State {
        let mut x = State::at_rest(pos_ned_m);
        let ratio = if config.effects.density_scaling {
            density_ratio(config.home.alt_amsl_m - pos_ned_m.z)
        } else {
            1.0
        };
        let w = config.airframe.hover_omega_at_density_ratio(ratio);
        x.rotor_radps[..config.airframe.rotor_count()]
            .iter_mut()
            .for_each(|r| *r = w);
        x
    }

    /// Simulated time, µs.
    pub fn time_us(&self) -> u64 {
        self.time_us
    }

    /// Start the clock at `time_us` instead of 0, the state as it is (before the first step
    /// only; later calls change nothing): PX4 rejects a sample stamped 0, so the plant
    /// process's first frame comes one frame period in, with nothing integrated yet.
    pub fn start_clock_at(&mut self, time_us: u64) {
        if self.time_us == 0 {
            self.time_us = time_us;
            self.fire_due_faults();
        }
    }

    /// Home: the NED origin of the plant's state, on the ground.
    pub fn home(&self) -> &Geodetic {
        &self.home
    }

    /// The physics step, µs.
    pub fn physics_dt_us(&self) -> u64 {
        self.physics_dt_us
    }

    /// The airframe this plant treats as the truth.
    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }

    /// The continuous state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Overwrite the continuous state (tests, `--init`, scripted upsets).
    pub fn set_state(&mut self, state: State) {
        self.state = state;
        self.last_accel_sample = None;
    }

    /// The frame's commands: the motors hold them until the next call (with an ESC delay of
    /// d frames, they get the commands of d calls before, and hold the last ones until then).
    pub fn command(&mut self, command: RotorCommand) {
        if let Some(arrived) = self.esc_link.pass(command) {
            self.targets = RotorTargets::from_command(&arrived, &self.airframe);
        }
    }

    /// Apply a fault through the fault API, now.
    pub fn apply_fault(&mut self, fault: Fault) -> Result<(), FaultError> {
        self.faults.apply(fault, Hardware::of(&self.airframe))
    }

    /// The faults in force.
    pub fn faults(&self) -> &FaultState {
        &self.faults
    }

    /// The changes the fault schedule has made since the last call, oldest first (the
    /// core prints nothing: the edge logs these).
    pub fn take_fired_faults(&mut self) -> std::vec::Drain<'_, FiredFault> {
        self.fired.drain(..)
    }

    /// Apply the schedule's changes due by now. One comparison when nothing is due: the
    /// step calls it every time.
    #[inline]
    fn fire_due_faults(&mut self) {
        if self.time_us >= self.schedule.next_due_us() {
            let hardware = Hardware::of(&self.airframe);
            self.schedule
                .fire(self.time_us, &mut self.faults, hardware, &mut self.fired);
        }
    }

    /// The top rotor speed the battery allows now (ω_max′ of the command map).
    pub fn omega_max_available_radps(&self) -> f64 {
        let top = self.airframe.rotor.omega_max_radps;
        if self.model.effects.battery {
            self.battery.omega_max_radps(&self.airframe.battery, top)
        } else {
            top
        }
    }

    /// Recompute ρ/ρ₀ when the vehicle has moved more than 0.5 m vertically since the last
    /// time: density changes by 5e-5 per metre, and the ISA power law is the dearest line of
    /// the step.
    fn update_density(&mut self) {
        if !self.model.effects.density_scaling {
            self.density_ratio = 1.0;
            return;
        }
        let alt = self.home.alt_amsl_m - self.state.pos_ned_m.z;
        if self.density_alt_m.is_nan() || (alt - self.density_alt_m).abs() > 0.5 {
            self.density_ratio = density_ratio(alt);
            self.density_alt_m = alt;
        }
    }

    fn touching(&self) -> bool {
        let law = &self.model.contact;
        self.model.effects.ground_contact
            && self.state.pos_ned_m.z + law.reach_m >= 0.0
            && law.touching(
                &self.state.pos_ned_m,
                &self.state.attitude().to_rotation_matrix(),
            )
    }

    fn inputs(&self) -> Inputs {
        let mut inputs = Inputs::new([0.0; MAX_ROTORS]);
        let (lo, hi) = (
            self.airframe.rotor.omega_min_radps,
            self.omega_max_available_radps(),
        );
        for i in 0..self.airframe.rotor_count() {
            let (driven, efficiency) = self.faults.rotor_effect(i);
            inputs.rotor_efficiency[i] = efficiency;
            if driven {
                inputs.rotor_cmd_radps[i] = match &self.targets {
                    RotorTargets::Normalized { armed, controls } => {
                        omega_from_command(controls[i], *armed, lo, hi)
                    }
                    RotorTargets::Speed(w) => w[i],
                };
            }
        }
        inputs.wind_ned_mps = self.wind_ned_mps + self.faults.gust_ned_mps;
        inputs.density_ratio = self.density_ratio;
        inputs
    }

    fn evaluate_now(&self) -> crate::dynamics::Evaluation {
        evaluate(&self.model, &self.state, &self.inputs())
    }

    /// Advance one physics step.
    pub fn step(&mut self) {
        let dt = self.physics_dt_us as f64 * 1e-6;
        // The airspeed scales the turbulence only: calm air skips the rotation.
        let air_speed = if self.wind.is_turbulent() {
            (self.state.vel_ned_mps() - self.wind_ned_mps).norm()
        } else {
            0.0
        };
        self.wind_ned_mps = self.wind.step(dt, -self.state.pos_ned_m.z, air_speed);
        self.update_density();
        let inputs = self.inputs();
        let model = &self.model;
        let next = rk4_step(
            &|x: &State, d: &mut State| {
                derivative(model, x, &inputs, d);
            },
            &self.state,
            dt,
        );
        // A non-finite state (impossible inputs are filtered above) would poison every later
        // step: keep the last good one instead.
        if next.is_finite() {
            self.state = next;
            self.state.renormalize();
        }
        for r in &mut self.state.rotor_radps[..self.airframe.rotor_count()] {
            *r = r.max(0.0);
        }
        if self.model.effects.battery {
            let shaft_w: f64 = (0..self.airframe.rotor_count())
                .map(|i| self.shaft_power_w(i, inputs.rotor_efficiency[i]))
                .sum();
            self.battery.step(&self.airframe.battery, shaft_w, dt);
            self.battery.soc = self.battery.soc.max(self.battery_min_soc);
        }
        self.time_us += self.physics_dt_us;
        let in_contact = self.touching();
        if !in_contact && self.in_contact {
            self.left_ground_us = Some(self.time_us);
        }
        let landing = self
            .left_ground_us
            .is_some_and(|t| self.time_us - t >= LANDING_AFTER_AIRBORNE_US);
        if in_contact && !self.in_contact && landing {
            self.last_touchdown = Some(Touchdown {
                time_us: self.time_us,
                vel_ned_mps: self.state.vel_ned_mps(),
            });
        }
        self.in_contact = in_contact;
        self.fire_due_faults();
    }

    /// The mechanical power rotor `i` takes from its motor now, W: its drag torque (scaled
    /// by `efficiency`, a chipped propeller's) times its speed.
    fn shaft_power_w(&self, i: usize, efficiency: f64) -> f64 {
        let w = self.state.rotor_radps[i];
        efficiency * self.model.kq * self.density_ratio * w * w * w
    }

    /// Advance whole physics steps until simulated time reaches `time_us`.
    pub fn advance_to(&mut self, time_us: u64) {
        while self.time_us + self.physics_dt_us <= time_us {
            self.step();
        }
    }

    /// What a telemetry ESC measures on each rotor now, physical order: the rotor's speed and
    /// the current its motor draws (a stopped rotor reads 0 rpm; a chipped propeller turns at
    /// its commanded speed on less current). The pack voltage is the battery's.
    pub fn esc_readings(&self) -> [EscReading; MAX_ROTORS] {
        let mut out = [EscReading::default(); MAX_ROTORS];
        let volts = self.battery.voltage_v.max(1e-3);
        for (i, r) in out.iter_mut().enumerate().take(self.airframe.rotor_count()) {
            let (_, efficiency) = self.faults.rotor_effect(i);
            *r = EscReading {
                speed_radps: self.state.rotor_radps[i],
                current_a: self.shaft_power_w(i, efficiency)
                    / self.airframe.battery.drive_efficiency
                    / volts,
            };
        }
        out
    }

    /// The battery pack's state now (what a power module measures).
    pub fn battery(&self) -> &BatteryState {
        &self.battery
    }

    /// The last landing ([`Truth::last_touchdown`]) without building the whole truth.
    pub fn last_touchdown(&self) -> Option<Touchdown> {
        self.last_touchdown
    }

    /// Ground truth now.
    pub fn truth(&self) -> Truth {
        let e = self.evaluate_now();
        let att = self.state.attitude();
        let specific = e.non_gravity_force_body_n / self.model.mass_kg;
        Truth {
            time_us: self.time_us,
            state: self.state,
            vel_ned_mps: att * self.state.vel_body_mps,
            accel_ned_mps2: att * specific + Vector3::new(0.0, 0.0, GRAVITY_MPS2),
            specific_force_body_mps2: specific,
            position: self.home.offset_ned(&self.state.pos_ned_m),
            battery: self.battery,
            in_contact: self.in_contact,
            last_touchdown: self.last_touchdown,
        }
    }

    /// Sample the sensors now (call at the HIL frame instants).
    pub fn sample_sensors(&mut self) -> SensorFrame {
        let attitude = self.state.attitude();
        let vel_ned = attitude * self.state.vel_body_mps;
        let specific = match self.last_accel_sample {
            // The mean over the interval, in the body frame half-way through it: what a
            // sampled instant would miss (a touchdown's impulse lasts a few ms) is in it.
            Some((t0, v0, q0)) if self.time_us > t0 && self.time_us - t0 <= MAX_ACCEL_WINDOW_US => {
                let dt = (self.time_us - t0) as f64 * 1e-6;
                let mean_ned = (vel_ned - v0) / dt - Vector3::new(0.0, 0.0, GRAVITY_MPS2);
                q0.slerp(&attitude, 0.5).inverse_transform_vector(&mean_ned)
            }
            _ => self.evaluate_now().non_gravity_force_body_n * self.model.inv_mass,
        };
        self.last_accel_sample = Some((self.time_us, vel_ned, attitude));
        let truth = SensorTruth {
            time_us: self.time_us,
            pos_ned_m: self.state.pos_ned_m,
            vel_ned_mps: vel_ned,
            attitude,
            rate_body_radps: self.state.rate_body_radps,
            specific_force_body_mps2: specific,
        };
        self.sensors.sample(&truth, &self.faults.sensors)
    }

    /// The GPS latency the sensors are configured with (for EKF2_GPS_DELAY).
    pub fn gps_latency_us(&self) -> u64 {
        self.sensors.gps_latency_us()
    }

    /// Adds a constant `gyro_radps` and `accel_mps2` (body FRD) to every IMU's bias: a
    /// Monte Carlo trial's calibration error, which the autopilot must find by itself.
    pub fn offset_imu_biases(&mut self, gyro_radps: &Vector3<f64>, accel_mps2: &Vector3<f64>) {
        self.sensors.offset_imu_biases(gyro_radps, accel_mps2);
    }
}
