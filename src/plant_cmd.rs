//! Builds the plant a `quadsitl plant` command line describes.

use airframe::Airframe;
use nalgebra::Vector3;
use sim_plant::environment::WindConfig;
use sim_plant::esc::EscLinkConfig;
use sim_plant::faults::{FaultSchedule, FaultSpec};
use sim_plant::sensors::{MagField, SensorConfig};
use sim_plant::{Plant, PlantConfig};

use crate::cli::{PlantArgs, Triple};
use crate::plant_server::ServeOptions;

/// The plant and how to serve it, from the command line.
pub fn build(args: &PlantArgs) -> Result<(Plant, ServeOptions), String> {
    let airframe = crate::cli::load_airframe(&args.airframe).map_err(|e| e.to_string())?;
    build_on(args, airframe)
}

/// As [`build`], the plant's airframe given instead of `--airframe` (a Monte Carlo trial's
/// dispersed one).
pub fn build_on(args: &PlantArgs, airframe: Airframe) -> Result<(Plant, ServeOptions), String> {
    let Triple([decl, incl, strength]) = args.mag_field;
    if !(strength > 0.0 && strength < 2.0 && (-90.0..=90.0).contains(&incl)) {
        return Err(format!(
            "--mag-field: {decl},{incl},{strength} is not an Earth field (inclination −90..90°, 0 < G < 2)"
        ));
    }
    let faults = fault_schedule(&args.faults, &airframe)?;
    let Triple(wind) = args.wind;
    let physics_dt_us = if args.rate == 1000 { 500 } else { 1000 };
    let config = PlantConfig {
        effects: args.effects(airframe.effects),
        airframe,
        home: args.home.0,
        wind: WindConfig {
            mean_ned_mps: Vector3::from(wind),
            gusts: args.gusts,
        },
        sensors: SensorConfig::preset(args.sensors),
        mag_field: MagField {
            declination_deg: decl,
            inclination_deg: incl,
            strength_gauss: strength,
        },
        seed: args.seed,
        physics_dt_us,
        battery_min_soc: args.battery_min / 100.0,
        faults,
        esc_link: EscLinkConfig {
            delay_frames: args.esc_delay_frames,
            dshot: args.dshot,
        },
    };
    let n = config.airframe.rotor_count();
    let initial = if args.init.is_empty() {
        Plant::resting_state(&config.airframe, config.effects)
    } else {
        // `--init` starts in the air unless it says otherwise: level, at rest, rotors at the
        // hover speed for the density there, then the overrides.
        let pd = args.init.get("pd").unwrap_or(-10.0);
        let mut x = Plant::hovering_state(&config, Vector3::new(0.0, 0.0, pd));
        args.init
            .apply(&mut x, n)
            .map_err(|e| format!("--init: {e}"))?;
        x
    };
    let plant = Plant::new(config, initial);
    let opts = ServeOptions {
        instance: args.instance,
        tcp: args.tcp,
        speed: args.speed,
        frame_period_us: 1_000_000 / args.rate as u64,
    };
    Ok((plant, opts))
}

/// The `--fault` entries as the plant's timeline, each parsed and checked against
/// `airframe` (PX4 motor numbers translated, motors and sensor instances it lacks refused);
/// the first bad one is the error, naming it and why. `quadsitl sitl` calls this too, so a
/// bad entry stops it before its children start.
pub fn fault_schedule(entries: &[String], airframe: &Airframe) -> Result<FaultSchedule, String> {
    let mut schedule = FaultSchedule::new();
    for text in entries {
        let spec: FaultSpec = text.parse().map_err(|e| format!("--fault {e}"))?;
        spec.resolve(airframe)
            .and_then(|entry| schedule.add(entry))
            .map_err(|e| format!("--fault {text:?} on {}: {e}", airframe.name))?;
    }
    Ok(schedule)
}
