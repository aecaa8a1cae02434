//! Plant cost: one RK4 step of the full model, and one simulated second of open-loop flight
//! at 1 kHz with every sensor sampled at 250 Hz (default noise, moderate turbulence).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use sim_plant::dynamics::{Inputs, Model, State, derivative, evaluate, rk4_step};
use sim_plant::environment::{Gusts, WindConfig};
use sim_plant::{Plant, PlantConfig, RotorCommand};

/// Hovering 0.1 m above the ground in ground effect, every effect on, gear in reach.
fn low_hover() -> (PlantConfig, State) {
    let a = airframe::quad_x();
    let mut config = PlantConfig::new(a);
    config.wind = WindConfig {
        mean_ned_mps: Vector3::new(2.0, -1.0, 0.0),
        gusts: Gusts::Moderate,
    };
    let x = Plant::hovering_state(&config, Vector3::new(0.0, 0.0, -0.1));
    (config, x)
}

fn rk4_full_model(c: &mut Criterion) {
    bench_rk4(c, "rk4_step_full_model_in_ground_effect", -0.1);
    bench_rk4(c, "rk4_step_full_model_at_20m", -20.0);
    let (config, x) = low_hover();
    let model = Model::new(&config.airframe, airframe::Effects::CORE);
    let inputs = Inputs::new(x.rotor_radps);
    c.bench_function("rk4_step_core_model", |b| {
        b.iter(|| {
            let f = |s: &State, d: &mut State| {
                derivative(&model, s, &inputs, d);
            };
            black_box(rk4_step(&f, black_box(&x), 1e-3))
        })
    });
    c.bench_function("evaluate_core_model", |b| {
        b.iter(|| black_box(evaluate(&model, black_box(&x), &inputs)))
    });
}

fn bench_rk4(c: &mut Criterion, name: &str, pd: f64) {
    let (config, mut x) = low_hover();
    x.pos_ned_m.z = pd;
    let model = Model::new(&config.airframe, config.effects);
    let mut inputs = Inputs::new(x.rotor_radps);
    inputs.wind_ned_mps = Vector3::new(2.0, -1.0, 0.3);
    inputs.density_ratio = 0.955;
    c.bench_function(name, |b| {
        b.iter(|| {
            let f = |s: &State, d: &mut State| {
                derivative(&model, s, &inputs, d);
            };
            black_box(rk4_step(&f, black_box(&x), 1e-3))
        })
    });
}

fn one_simulated_second(c: &mut Criterion) {
    second_of_flight(
        c,
        "plant_one_simulated_second_1khz_with_sensors_in_ground_effect",
        -0.1,
    );
    second_of_flight(
        c,
        "plant_one_simulated_second_1khz_with_sensors_at_20m",
        -20.0,
    );
}

/// 1000 physics steps and 250 sensor frames hovering open loop at `pd`, with default sensor
/// noise and moderate turbulence.
fn second_of_flight(c: &mut Criterion, name: &str, pd: f64) {
    let (config, mut x) = low_hover();
    x.pos_ned_m.z = pd;
    let hover_u = airframe::command_from_omega(x.rotor_radps[0], 100.0, 2200.0);
    let mut controls = [0.0; airframe::MAX_CHANNELS];
    controls[..4].iter_mut().for_each(|u| *u = hover_u);
    let start = {
        let mut p = Plant::new(config, x);
        p.command(RotorCommand::Normalized {
            armed: true,
            controls,
        });
        p
    };
    c.bench_function(name, |b| {
        b.iter_batched_ref(
            || start.clone(),
            |p| {
                for frame in 0..250 {
                    p.advance_to((frame + 1) * 4000);
                    black_box(p.sample_sensors());
                }
            },
            criterion::BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, rk4_full_model, one_simulated_second);
criterion_main!(benches);
