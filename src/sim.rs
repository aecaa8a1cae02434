//! The in-process closed loop: the plant and the autopilot in one process, the plant edge's
//! HIL message values handed to the autopilot edge without sockets — the same core code and
//! the same conversions the two processes run. Deterministic: one seed, one trajectory, bit
//! for bit. Used by the flight-quality tests, the benchmarks and Monte Carlo.

use airframe::Airframe;
use autopilot::estimator::{EkfParams, Estimate};
use autopilot::flight::{FlightCore, FlightParams, Output, Setpoint};
use autopilot::params::VehicleParams;
use autopilot::sensors::GpsSample;
use autopilot::vehicle::Vehicle;
use mavlink_io::Message;
use nalgebra::Vector3;
use sim_plant::environment::WindConfig;
use sim_plant::esc::EscLinkConfig;
use sim_plant::faults::FaultSchedule;
use sim_plant::sensors::{SensorConfig, SensorPreset};
use sim_plant::{Plant, PlantConfig, Truth};

use crate::autopilot_edge::{self, FrameAssembler, HilFrame};
use crate::feed::{AutopilotFrame, FrameSink, NoFeed, PlantFrame};
use crate::plant_edge::{self, FrameBuilder};

/// How a closed-loop run is set up beyond the airframe and the seed.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// The plant's sensor models (`SensorConfig::preset(...)`, or tailored).
    pub sensors: SensorConfig,
    /// HIL_SENSOR period, µs (4000 = 250 Hz).
    pub frame_period_us: u64,
    /// Start hovering this high above home (m), or on the ground when `None`.
    pub start_altitude_m: Option<f64>,
    /// Faults on the plant's timeline (the plant fires them inside its step).
    pub faults: FaultSchedule,
    /// Mean wind and turbulence (calm by default).
    pub wind: WindConfig,
    /// The ESC link's delay and quantization (none by default).
    pub esc_link: EscLinkConfig,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            sensors: SensorConfig::preset(SensorPreset::Default),
            frame_period_us: 4000,
            start_altitude_m: None,
            faults: FaultSchedule::new(),
            wind: WindConfig::default(),
            esc_link: EscLinkConfig::default(),
        }
    }
}

/// Who flies the plant: the flight core on a fixed setpoint (controller tests), or the
/// whole vehicle with its commander and navigator.
#[derive(Debug, Clone)]
enum Pilot {
    Setpoint {
        core: Box<FlightCore>,
        setpoint: Setpoint,
    },
    Vehicle(Box<Vehicle>),
}

impl Pilot {
    fn step(&mut self, frame: &HilFrame) -> Output {
        match self {
            Pilot::Setpoint { core, setpoint } => core.step(&frame.input, setpoint),
            Pilot::Vehicle(v) => {
                if let Some(b) = frame.battery {
                    v.on_battery(b);
                }
                if let Some(e) = frame.esc {
                    v.on_esc(&e);
                }
                // In-process the client clock is the simulated clock (SPEC §4), so runs stay
                // bit-exact.
                v.step(&frame.input, frame.time_us())
            }
        }
    }

    fn core(&self) -> &FlightCore {
        match self {
            Pilot::Setpoint { core, .. } => core,
            Pilot::Vehicle(v) => v.core(),
        }
    }
}

/// The plant and the autopilot in lockstep.
#[derive(Debug, Clone)]
pub struct Sim {
    plant: Plant,
    pilot: Pilot,
    frame_period_us: u64,
    /// The two ends of the HIL frame, as the two processes have them.
    frames: FrameBuilder,
    assembler: FrameAssembler,
    /// The latest frame's messages (reused).
    datagram: Vec<Message>,
    /// The plant's down-position when the estimator set its origin: the estimator's local
    /// z is zero there (its origin altitude itself carries the first fix's GPS error).
    origin_truth_pd_m: Option<f64>,
    /// The GPS fix the autopilot received on the latest frame, if one came.
    last_gps: Option<GpsSample>,
}

impl Sim {
    /// A closed loop: the plant treats `airframe` as the truth, the autopilot flies its own
    /// copy of it (`plant_airframe` lets a Monte Carlo trial disperse only the plant's).
    pub fn new(airframe: &Airframe, params: FlightParams, seed: u64) -> Sim {
        Sim::with_options(airframe, airframe, params, seed, SimOptions::default())
    }

    /// A closed loop with a dispersed plant airframe and explicit options.
    pub fn with_options(
        plant_airframe: &Airframe,
        autopilot_airframe: &Airframe,
        mut params: FlightParams,
        seed: u64,
        options: SimOptions,
    ) -> Sim {
        let (plant, frame_period_us) = Sim::plant(plant_airframe, seed, &options, &mut params.ekf);
        let mut core = FlightCore::new(autopilot_airframe, params);
        // No land detector flies a bare flight core: it is airborne if it starts in the air.
        core.set_in_air(options.start_altitude_m.is_some());
        Sim::assemble(
            plant,
            Pilot::Setpoint {
                core: Box::new(core),
                setpoint: Setpoint::Idle,
            },
            frame_period_us,
        )
    }

    /// A closed loop flown by the whole vehicle (commander, navigator, flight core), on the
    /// ground unless `options` start it in the air: then armed and holding where it first
    /// fixes its position ([`Vehicle::start_airborne`]).
    pub fn with_vehicle(
        plant_airframe: &Airframe,
        autopilot_airframe: &Airframe,
        mut params: VehicleParams,
        seed: u64,
        options: SimOptions,
    ) -> Sim {
        let (plant, frame_period_us) =
            Sim::plant(plant_airframe, seed, &options, &mut params.flight.ekf);
        let mut vehicle = Vehicle::new(autopilot_airframe, params);
        if let Some(h) = options.start_altitude_m {
            vehicle.start_airborne(h);
        }
        Sim::assemble(plant, Pilot::Vehicle(Box::new(vehicle)), frame_period_us)
    }

    /// The whole vehicle flying a plant built elsewhere (`quadsitl fly --in-process` builds
    /// it from the same command line as `quadsitl plant`), one frame every `frame_period_us`.
    pub fn with_plant(
        plant: Plant,
        autopilot_airframe: &Airframe,
        mut params: VehicleParams,
        frame_period_us: u64,
    ) -> Sim {
        params.flight.ekf.gps_delay_ms = plant.gps_latency_us() as f64 / 1000.0;
        let vehicle = Vehicle::new(autopilot_airframe, params);
        Sim::assemble(plant, Pilot::Vehicle(Box::new(vehicle)), frame_period_us)
    }

    /// The plant and the frame period; sets the autopilot's EKF2_GPS_DELAY in `ekf` to the
    /// plant's GPS latency: the autopilot knows it only as that parameter, as `quadsitl sitl`
    /// sets it.
    fn plant(
        plant_airframe: &Airframe,
        seed: u64,
        options: &SimOptions,
        ekf: &mut EkfParams,
    ) -> (Plant, u64) {
        let mut config = PlantConfig::new(plant_airframe.clone());
        config.sensors = options.sensors;
        config.seed = seed;
        config.faults = options.faults.clone();
        config.wind = options.wind;
        config.esc_link = options.esc_link;
        let initial = match options.start_altitude_m {
            Some(h) => Plant::hovering_state(&config, Vector3::new(0.0, 0.0, -h)),
            None => Plant::resting_state(&config.airframe, config.effects),
        };
        let plant = Plant::new(config, initial);
        ekf.gps_delay_ms = plant.gps_latency_us() as f64 / 1000.0;
        (plant, options.frame_period_us)
    }

    fn assemble(plant: Plant, pilot: Pilot, frame_period_us: u64) -> Sim {
        Sim {
            plant,
            pilot,
            frame_period_us,
            frames: FrameBuilder::default(),
            assembler: FrameAssembler::default(),
            datagram: Vec::with_capacity(4),
            origin_truth_pd_m: None,
            last_gps: None,
        }
    }

    /// One HIL frame: sample, hand the frame's messages across, answer, integrate one frame
    /// period.
    pub fn step(&mut self) {
        self.step_with(&mut NoFeed);
    }

    /// [`Sim::step`], feeding `sink` what each side knows after the frame.
    pub fn step_with(&mut self, sink: &mut impl FrameSink) {
        let sensors = self.frames.build(&mut self.plant, &mut self.datagram);
        sink.plant_frame(&PlantFrame {
            plant: &self.plant,
            sensors: &sensors,
        });
        let frame = self
            .assembler
            .assemble(&self.datagram)
            .expect("a frame ends with HIL_SENSOR");
        self.last_gps = frame.input.gps;
        let out = self.pilot.step(&frame);
        sink.autopilot_frame(&AutopilotFrame {
            input: &frame.input,
            esc: frame.esc.as_ref(),
            core: self.pilot.core(),
            vehicle: match &self.pilot {
                Pilot::Vehicle(v) => Some(v),
                Pilot::Setpoint { .. } => None,
            },
        });
        if self.origin_truth_pd_m.is_none() && self.pilot.core().estimate().origin.is_some() {
            self.origin_truth_pd_m = Some(self.plant.state().pos_ned_m.z);
        }
        let time_us = frame.time_us();
        let answer = autopilot_edge::actuator_controls(time_us, out.armed, &out.controls);
        self.plant.command(plant_edge::rotor_command(&answer));
        self.plant.advance_to(time_us + self.frame_period_us);
    }

    /// Holds the plant where it is — the state put back after every frame, as a hand holds a
    /// vehicle still — until the autopilot's estimate is valid ([`Sim::estimate_valid`]),
    /// then lets go; at most `limit_s` of simulated time. For a run that starts in the air:
    /// the estimator needs seconds to align, and without it the controllers fly blind on the
    /// nominal hover thrust, which a dispersed plant's weight does not match. Returns whether
    /// the estimate was valid in time (the plant is let go either way).
    pub fn hold_until_estimated(&mut self, limit_s: f64) -> bool {
        self.hold_until_estimated_with(limit_s, &mut NoFeed)
    }

    /// [`Sim::hold_until_estimated`], feeding `sink` every frame.
    pub fn hold_until_estimated_with(&mut self, limit_s: f64, sink: &mut impl FrameSink) -> bool {
        let held = *self.plant.state();
        let end_us = self.plant.time_us() + (limit_s * 1e6).round() as u64;
        while !self.estimate_valid() {
            if self.plant.time_us() >= end_us {
                return false;
            }
            self.step_with(sink);
            self.plant.set_state(held);
        }
        true
    }

    /// Whether the autopilot's estimate is valid on every axis: attitude, velocity,
    /// horizontal position and height.
    pub fn estimate_valid(&self) -> bool {
        let f = self.estimate().flags;
        f.attitude_valid && f.velocity_valid && f.horiz_pos_valid && f.alt_valid
    }

    /// Run whole frames for `seconds` of simulated time.
    pub fn run_for(&mut self, seconds: f64) {
        let end = self.plant.time_us() + (seconds * 1e6).round() as u64;
        while self.plant.time_us() < end {
            self.step();
        }
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.plant.time_us() as f64 * 1e-6
    }

    /// The plant's state alone (for judging; the autopilot never reads it): what
    /// [`Sim::truth`] gives as `state`, without evaluating the forces for the rest.
    pub fn true_state(&self) -> &sim_plant::dynamics::state::State {
        self.plant.state()
    }

    /// The plant's battery alone (for judging and reports; the autopilot hears it only as
    /// BATTERY_STATUS).
    pub fn true_battery(&self) -> &sim_plant::battery::BatteryState {
        self.plant.battery()
    }

    /// Ground truth (for judging; the autopilot never reads it).
    pub fn truth(&self) -> Truth {
        self.plant.truth()
    }

    /// The autopilot's estimate.
    pub fn estimate(&self) -> Estimate {
        *self.pilot.core().estimate()
    }

    /// Where the autopilot's local origin lies in the plant's NED frame (home on the ground),
    /// once the estimator has one: what turns the autopilot's positions into truth's.
    pub fn origin_in_plant_ned(&self) -> Option<Vector3<f64>> {
        self.pilot
            .core()
            .estimate()
            .origin
            .map(|o| self.plant.home().ned_to(&o))
    }

    /// Where the autopilot's local frame (its positions' zero) lies in the plant's NED frame:
    /// horizontally through the origin's latitude and longitude (so the first fix's GPS
    /// error counts, as it does for any GPS-referenced position), vertically where the
    /// vehicle truly was when the origin was set (the estimator's local z is zero there; the
    /// origin's altitude itself carries that fix's GPS error).
    pub fn local_origin_in_plant_ned(&self) -> Option<Vector3<f64>> {
        let origin = self.origin_in_plant_ned()?;
        Some(Vector3::new(origin.x, origin.y, self.origin_truth_pd_m?))
    }

    /// The estimated position in the plant's NED frame, for judging the estimate: from the
    /// local frame's zero, [`Sim::local_origin_in_plant_ned`].
    pub fn estimated_pos_in_plant_ned(&self) -> Option<Vector3<f64>> {
        Some(self.local_origin_in_plant_ned()? + self.pilot.core().estimate().pos_ned_m)
    }

    /// The GPS fix the autopilot received on the latest frame (as it got it), if any.
    pub fn last_gps_fix(&self) -> Option<GpsSample> {
        self.last_gps
    }

    /// What the flight core is asked to fly from now on (a loop flown by the whole vehicle
    /// takes its orders through [`Sim::vehicle_mut`] instead, and ignores this).
    pub fn set_setpoint(&mut self, setpoint: Setpoint) {
        if let Pilot::Setpoint { setpoint: sp, .. } = &mut self.pilot {
            *sp = setpoint;
        }
    }

    /// Tell a bare flight core whether it is airborne, as the land detector tells a whole
    /// vehicle's: a test that takes a bare core off the ground says when it has left it (the
    /// estimator's wind and drag fusion run only in the air). A whole vehicle's own land
    /// detector decides, so there this does nothing.
    pub fn set_in_air(&mut self, in_air: bool) {
        if let Pilot::Setpoint { core, .. } = &mut self.pilot {
            core.set_in_air(in_air);
        }
    }

    /// New parameters for a bare flight core from now on, its loops' state kept (as a
    /// parameter change in flight keeps it). A whole vehicle takes its parameters through
    /// its own store ([`Sim::vehicle_mut`]), so there this does nothing.
    pub fn set_core_params(&mut self, params: &FlightParams) {
        if let Pilot::Setpoint { core, .. } = &mut self.pilot {
            core.set_params(params);
        }
    }

    /// Fly trajectories with a state-feedback law on `gain` ([`FlightCore::fly_lqr`]),
    /// whoever flies the plant.
    pub fn fly_lqr(&mut self, gain: autopilot::control::LqrGain) {
        match &mut self.pilot {
            Pilot::Setpoint { core, .. } => core.fly_lqr(gain),
            Pilot::Vehicle(v) => v.fly_lqr(gain),
        }
    }

    /// The vehicle, when the whole vehicle flies.
    pub fn vehicle_mut(&mut self) -> Option<&mut Vehicle> {
        match &mut self.pilot {
            Pilot::Vehicle(v) => Some(v),
            Pilot::Setpoint { .. } => None,
        }
    }

    /// The plant, for scripted upsets, faults and parameter overrides.
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// The autopilot's flight core.
    pub fn core(&self) -> &FlightCore {
        self.pilot.core()
    }
}
