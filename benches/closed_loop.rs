//! Autopilot and closed-loop cost: one flight-core step at 250 Hz (estimator, controllers,
//! allocation) averaged over a recorded hover, the estimators alone on the same frames (the
//! EKF, and the complementary filter it replaced as the attitude source), and one simulated
//! second of the in-process closed loop with default sensor noise and the EKF.
//!
//! The hover is recorded from the closed loop itself: armed, holding 10 m above home with
//! default sensors in a 2.5 m/s wind with light gusts. The timed steps replay its sensor
//! frames into the flight core as it was when the recording began, so they are that
//! flight's steps exactly; the setup panics if the recording is not a hover.

use std::hint::black_box;

use autopilot::control::TrajectorySetpoint;
use autopilot::estimator::{ComplementaryFilter, ComplementaryParams};
use autopilot::flight::{FlightCore, FlightParams, Setpoint};
use autopilot::sensors::SensorInput;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use quadsitl::feed::{AutopilotFrame, FrameSink, PlantFrame};
use quadsitl::sim::{Sim, SimOptions};
use sim_plant::environment::{Gusts, WindConfig};

/// The recorded hover's height above home, m, and how far from it it may stray.
const HOVER_M: f64 = 10.0;
const HOVER_BAND_M: f64 = 1.0;
/// Mean wind (toward, NED) the hover holds against, m/s: 2.5 m/s, blowing toward 037°.
const WIND_NED_MPS: [f64; 3] = [2.0, 1.5, 0.0];
/// Simulated time the loop flies before the recording (the EKF aligned, wind learnt), s.
const SETTLE_S: f64 = 10.0;
/// Frames recorded and timed: 10 s at 250 Hz.
const RECORDED_FRAMES: usize = 2500;

fn hold() -> Setpoint {
    Setpoint::Trajectory(TrajectorySetpoint::position(Vector3::zeros(), 0.0))
}

/// The autopilot's sensor frames of a hover, and what was true while it flew them.
#[derive(Default)]
struct Recorder {
    inputs: Vec<SensorInput>,
    /// Frames on which the flight core commanded its rotors (it allocates only when armed).
    armed: usize,
    /// Frames with the gear on the ground.
    in_contact: usize,
    /// The lowest and highest true height above home, m.
    range_m: Option<(f64, f64)>,
}

impl FrameSink for Recorder {
    fn plant_frame(&mut self, frame: &PlantFrame) {
        let truth = frame.plant.truth();
        let h = -truth.state.pos_ned_m.z;
        let (lo, hi) = self.range_m.get_or_insert((h, h));
        (*lo, *hi) = (lo.min(h), hi.max(h));
        self.in_contact += usize::from(truth.in_contact);
    }

    fn autopilot_frame(&mut self, frame: &AutopilotFrame) {
        self.inputs.push(*frame.input);
        self.armed += usize::from(frame.core.trace().allocation.is_some());
    }
}

/// The flight core as the hover's recording began, and the sensor frames it then flew.
fn recorded_hover() -> (FlightCore, Vec<SensorInput>) {
    let a = airframe::quad_x();
    let options = SimOptions {
        start_altitude_m: Some(HOVER_M),
        wind: WindConfig {
            mean_ned_mps: Vector3::from(WIND_NED_MPS),
            gusts: Gusts::Light,
        },
        ..SimOptions::default()
    };
    let mut sim = Sim::with_options(&a, &a, FlightParams::default(), 1, options);
    sim.set_setpoint(hold());
    sim.run_for(SETTLE_S);
    let start = sim.core().clone();
    let mut rec = Recorder::default();
    for _ in 0..RECORDED_FRAMES {
        sim.step_with(&mut rec);
    }
    let (lo, hi) = rec.range_m.expect("frames were recorded");
    assert!(
        rec.armed == RECORDED_FRAMES && rec.in_contact == 0,
        "not a hover: armed on {} and on the ground on {} of {RECORDED_FRAMES} frames",
        rec.armed,
        rec.in_contact
    );
    assert!(
        (lo - HOVER_M).abs() <= HOVER_BAND_M && (hi - HOVER_M).abs() <= HOVER_BAND_M,
        "not a hover at {HOVER_M} m: heights {lo:.2} to {hi:.2} m"
    );
    // The replay is the recorded flight: the same core on the same frames ends commanding
    // the rotors as the flight did, bit for bit.
    let mut replay = start.clone();
    for i in &rec.inputs {
        replay.step(i, &hold());
    }
    let controls = |core: &FlightCore| core.last_allocation().map(|a| a.controls);
    assert_eq!(
        controls(&replay),
        controls(sim.core()),
        "the replay is the flight"
    );
    eprintln!(
        "autopilot_step_250hz_average: {RECORDED_FRAMES} frames of an armed hover at \
         {lo:.2} to {hi:.2} m, gear never on the ground"
    );
    (start, rec.inputs)
}

/// Time `step` over every recorded frame, from a fresh copy of `first` each pass, averaged
/// per frame.
fn per_frame<T: Clone>(
    c: &mut Criterion,
    name: &str,
    first: &T,
    inputs: &[SensorInput],
    step: impl Fn(&mut T, &SensorInput),
) {
    c.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            let mut done = 0;
            while done < iters {
                let mut state = first.clone();
                let start = std::time::Instant::now();
                for i in inputs {
                    step(&mut state, black_box(i));
                }
                total += start.elapsed();
                done += inputs.len() as u64;
            }
            total.mul_f64(iters as f64 / done as f64)
        })
    });
}

/// The flight core's step, and the estimators alone, on the recorded hover's frames.
fn on_the_recorded_hover(c: &mut Criterion) {
    let (first, inputs) = recorded_hover();
    let sp = hold();
    per_frame(
        c,
        "autopilot_step_250hz_average",
        &first,
        &inputs,
        |core, i| {
            black_box(core.step(i, &sp));
        },
    );
    per_frame(
        c,
        "ekf_update_250hz_average",
        first.ekf(),
        &inputs,
        |ekf, i| {
            ekf.update(i);
            black_box(ekf.estimate());
        },
    );
    let cf = ComplementaryFilter::new(ComplementaryParams::default());
    per_frame(
        c,
        "complementary_update_250hz_average",
        &cf,
        &inputs,
        |cf, i| {
            cf.update(i);
            black_box(cf.attitude());
        },
    );
}

fn closed_loop_second(c: &mut Criterion) {
    let a = airframe::quad_x();
    let options = SimOptions {
        start_altitude_m: Some(10.0),
        ..SimOptions::default()
    };
    let mut warm = Sim::with_options(&a, &a, FlightParams::default(), 1, options);
    warm.set_setpoint(hold());
    warm.run_for(5.0);
    c.bench_function("closed_loop_one_simulated_second_default_sensors", |b| {
        b.iter_batched_ref(
            || warm.clone(),
            |sim| sim.run_for(1.0),
            criterion::BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, on_the_recorded_hover, closed_loop_second);
criterion_main!(benches);
