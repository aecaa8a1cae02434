//! The `quadsitl` executable: parses the command line and hands each subcommand to its edge.

use clap::Parser;

use quadsitl::cli::{self, Cli, Command, PlantAction, PlantArgs, fail};
use quadsitl::{plant_cmd, plant_server, replay};

fn main() {
    let cli = Cli::parse();
    match cli.command {
        None => sitl(&default_plant_args()),
        Some(Command::Sitl(args)) => sitl(&args),
        Some(Command::Plant(p)) => match p.action {
            Some(PlantAction::Replay(r)) => replay(r),
            None => serve_plant(&p.serve),
        },
    }
}

/// The options `quadsitl sitl` has when none are given.
fn default_plant_args() -> PlantArgs {
    match Cli::try_parse_from(["quadsitl", "sitl"]).map(|c| c.command) {
        Ok(Some(Command::Sitl(args))) => args,
        _ => fail("internal: default sitl arguments do not parse"),
    }
}

/// The whole SITL. The autopilot is not built yet, so this runs the plant alone.
fn sitl(args: &PlantArgs) {
    eprintln!(
        "quadsitl: the autopilot is not part of this build yet: starting the plant alone on \
         127.0.0.1:{} — connect a PX4-compatible autopilot to it (PX4 SITL with the simulator_mavlink module)",
        4560 + args.instance
    );
    serve_plant(args);
}

fn serve_plant(args: &PlantArgs) {
    let (plant, opts) = plant_cmd::build(args).unwrap_or_else(|e| fail(e));
    match plant_server::serve(plant, opts) {
        Ok(never) => match never {},
        Err(e) => fail(e),
    }
}

fn replay(r: cli::ReplayArgs) {
    let job = replay::ReplayJob {
        airframe: cli::load_airframe(&r.airframe),
        inputs: r.inputs,
        out: r.out,
        dt_s: r.dt,
        init: r.init,
        home_alt_m: r.home_alt,
        core: r.core,
    };
    match replay::run(&job) {
        Ok(rows) => eprintln!("quadsitl: wrote {rows} rows to {}", job.out.display()),
        Err(e) => fail(e),
    }
}
