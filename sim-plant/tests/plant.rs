//! The plant pipeline as a SITL vehicle uses it: it sits, lifts off, lands and records the
//! touchdown; sensors see specific force; faults act; runs are deterministic.

use airframe::{MAX_CHANNELS, command_from_omega, frames::GRAVITY_MPS2};
use nalgebra::Vector3;
use sim_plant::faults::{Fault, RotorHealth};
use sim_plant::sensors::{SensorConfig, SensorPreset};
use sim_plant::{Plant, PlantConfig, RotorCommand};

fn config(preset: SensorPreset) -> PlantConfig {
    let mut c = PlantConfig::new(airframe::quad_x());
    c.sensors = SensorConfig::preset(preset);
    c
}

/// Normalized commands asking every rotor for `omega` (quad-x channels 0..4).
fn all_rotors(plant: &Plant, omega: f64) -> RotorCommand {
    let a = plant.airframe();
    let u = command_from_omega(
        omega,
        a.rotor.omega_min_radps,
        plant.omega_max_available_radps(),
    );
    let mut controls = [0.0; MAX_CHANNELS];
    controls[..4].iter_mut().for_each(|c| *c = u);
    RotorCommand::Normalized {
        armed: true,
        controls,
    }
}

#[test]
fn rests_on_the_ground_within_a_millimetre_for_a_minute() {
    // Full model (ground contact, ground effect, rotor drag, density, battery), disarmed.
    let c = config(SensorPreset::Ideal);
    let start = Plant::resting_state(&c.airframe, c.effects);
    let mut p = Plant::new(c, start);
    let mut worst: f64 = 0.0;
    for s in 1..=60 {
        p.advance_to(s * 1_000_000);
        worst = worst.max((p.state().pos_ned_m - start.pos_ned_m).norm());
    }
    println!(
        "resting: worst displacement over 60 s {:.3e} m, rests at pd {:.5} m",
        worst, start.pos_ned_m.z
    );
    assert!(worst < 1e-3);
    assert!(p.truth().in_contact);
}

#[test]
fn idles_armed_then_lifts_off_and_lands_recording_touchdown() {
    // Full model. Armed idle keeps it down; 30 % above hover speed lifts it off; easing to
    // 97 % of hover brings it back down, and the touchdown speed is recorded.
    let c = config(SensorPreset::Ideal);
    let start = Plant::resting_state(&c.airframe, c.effects);
    let hover = c.airframe.hover_omega_radps();
    let mut p = Plant::new(c, start);
    p.command(all_rotors(&p, 100.0));
    p.advance_to(2_000_000);
    let drift = (p.state().pos_ned_m - start.pos_ned_m).norm();
    println!("armed idle 2 s: displacement {drift:.2e} m");
    assert!(drift < 1e-3, "idle must not move it");
    p.command(all_rotors(&p, 1.3 * hover));
    p.advance_to(3_000_000);
    let up = start.pos_ned_m.z - p.state().pos_ned_m.z;
    println!("1 s at 1.3 x hover: climbed {up:.2} m");
    assert!(up > 1.0 && !p.truth().in_contact);
    p.command(all_rotors(&p, 0.97 * hover));
    let mut t = 3_000_000;
    while !p.truth().in_contact && t < 20_000_000 {
        t += 4000;
        p.advance_to(t);
    }
    let td = p.truth().last_touchdown.expect("touched down");
    println!(
        "touchdown at {:.2} s, {:.2} m/s down",
        td.time_us as f64 * 1e-6,
        td.vel_ned_mps.z
    );
    assert!(td.vel_ned_mps.z > 0.3, "it was descending");
    // It settles on its gear, without bouncing back into the air.
    p.command(RotorCommand::Normalized {
        armed: false,
        controls: [0.0; MAX_CHANNELS],
    });
    let mut airborne_again = false;
    for _ in 0..500 {
        t += 4000;
        p.advance_to(t);
        airborne_again |= !p.truth().in_contact;
    }
    assert!(!airborne_again, "bounced");
    assert!((p.state().pos_ned_m.z - start.pos_ned_m.z).abs() < 2e-3);
}

#[test]
fn a_hop_after_a_landing_is_not_a_new_touchdown_but_a_flight_is() {
    // Dropped from 2 m, disarmed: the landing is its first contact, at over 4 m/s (6.3 m/s
    // less the drag of the fall). A hop of
    // 0.2 s (lifted 0.2 m, as a bounce or a tipping gear point lifts) comes down slowly and is
    // not the touchdown; a 5 m fall (about a second) is.
    let c = config(SensorPreset::Ideal);
    let mut x = Plant::resting_state(&c.airframe, c.effects);
    let rest_pd = x.pos_ned_m.z;
    x.pos_ned_m.z -= 2.0;
    let mut p = Plant::new(c, x);
    let mut t = 0;
    let run_until = |p: &mut Plant, t: &mut u64, until: &dyn Fn(&Plant) -> bool| {
        while !until(p) && *t < 30_000_000 {
            *t += 1000;
            p.advance_to(*t);
        }
    };
    run_until(&mut p, &mut t, &|p| p.truth().in_contact);
    let landing = p.truth().last_touchdown.expect("landed");
    println!("dropped 2 m: touchdown {:.2} m/s", landing.vel_ned_mps.z);
    assert!(landing.vel_ned_mps.z > 4.0);
    // Lifted `up_m` at rest, and one step taken off the ground.
    let lift = |p: &mut Plant, t: &mut u64, up_m: f64| {
        let mut s = *p.state();
        s.pos_ned_m.z = rest_pd - up_m;
        s.vel_body_mps = Vector3::zeros();
        s.rate_body_radps = Vector3::zeros();
        p.set_state(s);
        *t += 1000;
        p.advance_to(*t);
        assert!(!p.truth().in_contact);
    };
    // Settled, then a 0.2 m hop: about 0.2 s off the ground.
    t += 2_000_000;
    p.advance_to(t);
    lift(&mut p, &mut t, 0.2);
    run_until(&mut p, &mut t, &|p| p.truth().in_contact);
    assert_eq!(
        p.truth().last_touchdown,
        Some(landing),
        "a hop is no landing"
    );
    // A 5 m drop: a second off the ground, so its contact is the new touchdown.
    t += 2_000_000;
    p.advance_to(t);
    lift(&mut p, &mut t, 5.0);
    run_until(&mut p, &mut t, &|p| p.truth().in_contact);
    let second = p.truth().last_touchdown.expect("landed again");
    println!("dropped 5 m: touchdown {:.2} m/s", second.vel_ned_mps.z);
    assert!(second.time_us > landing.time_us + 2_000_000 && second.vel_ned_mps.z > 1.0);
}

#[test]
fn ideal_accelerometer_reads_specific_force() {
    let c = config(SensorPreset::Ideal);
    let hover = Plant::hovering_state(&c, Vector3::new(0.0, 0.0, -10.0));
    let mut p = Plant::new(c.clone(), hover);
    // At rest on the ground: −g on body z.
    let rest = Plant::resting_state(&c.airframe, c.effects);
    let mut g = Plant::new(c, rest);
    let a = g.sample_sensors().imus[0].accel_mps2.unwrap();
    assert!(
        (a - Vector3::new(0.0, 0.0, -GRAVITY_MPS2)).norm() < 1e-6,
        "{a}"
    );
    // Free fall (disarmed, rotors stopped): zero.
    let mut x = *p.state();
    x.rotor_radps = [0.0; airframe::MAX_ROTORS];
    p.set_state(x);
    let a = p.sample_sensors().imus[0].accel_mps2.unwrap();
    assert!(a.norm() < 1e-9, "{a}");
}

#[test]
fn a_motor_fault_takes_that_rotor_away_and_disarming_spins_all_down() {
    // Full model, in the air at hover. PX4 motor 1 is M1 (front-right, CCW).
    let c = config(SensorPreset::Ideal);
    let x = Plant::hovering_state(&c, Vector3::new(0.0, 0.0, -50.0));
    let mut p = Plant::new(c.clone(), x);
    let hover = p.state().rotor_radps[0];
    p.command(all_rotors(&p, hover));
    p.apply_fault(Fault::Rotor {
        index: 0,
        health: RotorHealth::Off,
    })
    .unwrap();
    p.advance_to(200_000);
    let s = p.state();
    println!(
        "M1 off 0.2 s: w1 {:.0} rad/s, p {:+.2} q {:+.2} r {:+.2}",
        s.rotor_radps[0], s.rate_body_radps.x, s.rate_body_radps.y, s.rate_body_radps.z
    );
    assert!(s.rotor_radps[0] < 0.01 * hover);
    assert!(s.rate_body_radps.x > 0.0 && s.rate_body_radps.y < 0.0 && s.rate_body_radps.z < 0.0);
    assert!(
        p.apply_fault(Fault::Rotor {
            index: 4,
            health: RotorHealth::Off
        })
        .is_err()
    );

    let mut p = Plant::new(c, x);
    p.command(RotorCommand::Normalized {
        armed: false,
        controls: [0.5; MAX_CHANNELS],
    });
    p.advance_to(25_000);
    let r = p.state().rotor_radps[0] / hover;
    println!("disarmed: rotors at {:.3} of hover after one lag", r);
    assert!((r - (-1.0f64).exp()).abs() < 0.01, "first-order spin-down");
}

#[test]
fn the_battery_sags_under_load_and_lowers_the_top_speed() {
    let c = config(SensorPreset::Ideal);
    let x = Plant::hovering_state(&c, Vector3::new(0.0, 0.0, -50.0));
    let mut p = Plant::new(c, x);
    let full = p.omega_max_available_radps();
    p.command(all_rotors(&p, 2000.0));
    p.advance_to(5_000_000);
    let t = p.truth();
    println!(
        "5 s near full power: {:.2} V, {:.1} A, {:.1} mAh, top speed {:.0} -> {:.0} rad/s",
        t.battery.voltage_v,
        t.battery.current_a,
        t.battery.consumed_mah,
        full,
        p.omega_max_available_radps()
    );
    assert!(p.omega_max_available_radps() < 0.97 * full);
    assert!(t.battery.consumed_mah > 10.0);
}

#[test]
fn same_seed_same_run_bit_for_bit() {
    // Default sensors and moderate turbulence: every random source comes from the seed.
    let run = |seed: u64| {
        let mut c = config(SensorPreset::Default);
        c.seed = seed;
        c.wind.gusts = sim_plant::environment::Gusts::Moderate;
        let x = Plant::hovering_state(&c, Vector3::new(0.0, 0.0, -20.0));
        let mut p = Plant::new(c, x);
        p.command(all_rotors(&p, 1000.0));
        let mut samples = Vec::new();
        for f in 1..=500 {
            p.advance_to(f * 4000);
            let s = p.sample_sensors();
            samples.push((s.imus[0].gyro_radps.unwrap(), p.state().pos_ned_m));
        }
        samples
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7), run(8));
}

#[test]
fn an_imu_bias_offset_shifts_every_imus_reading_by_exactly_it() {
    // Default sensors on three IMUs: the same seed with and without the offset differ by the
    // offset alone (to within the 16-bit quantization), on every IMU, and keep doing so.
    let mut c = config(SensorPreset::Default);
    c.airframe.imu_count = 3;
    let hover = Plant::hovering_state(&c, Vector3::new(0.0, 0.0, -10.0));
    let mut plain = Plant::new(c.clone(), hover);
    let mut offset = Plant::new(c, hover);
    let gyro = Vector3::new(0.01, -0.02, 0.005);
    let accel = Vector3::new(0.2, 0.0, -0.3);
    offset.offset_imu_biases(&gyro, &accel);
    let (gyro_lsb, accel_lsb) = (
        2000f64.to_radians() / 32768.0,
        16.0 * GRAVITY_MPS2 / 32768.0,
    );
    for k in 1..=500u64 {
        let (a, b) = (plain.sample_sensors(), offset.sample_sensors());
        assert_eq!(b.imus().len(), 3);
        for (ia, ib) in a.imus().iter().zip(b.imus()) {
            let dg = ib.gyro_radps.unwrap() - ia.gyro_radps.unwrap() - gyro;
            let da = ib.accel_mps2.unwrap() - ia.accel_mps2.unwrap() - accel;
            assert!(dg.amax() <= 1.01 * gyro_lsb, "frame {k}: gyro off by {dg}");
            assert!(
                da.amax() <= 1.01 * accel_lsb,
                "frame {k}: accel off by {da}"
            );
        }
        plain.advance_to(k * 4000);
        offset.advance_to(k * 4000);
    }
}
