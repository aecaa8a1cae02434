//! The `quadsitl` executable: parses the command line and hands each subcommand to its edge.

use clap::Parser;

use quadsitl::cli::{self, Cli, Command, MontecarloAction, PlantAction, PlantArgs, SitlArgs, fail};
use quadsitl::{
    analyze_cmd, autopilot_server, bench, fly, mission_cmd, montecarlo, plant_cmd, plant_server,
    plot_cmd, replay, sitl, swarm, vectors_cmd, view,
};

fn main() {
    let cli = Cli::try_parse().unwrap_or_else(|e| one_line(e));
    start_diagnostics(cli.log_level.as_deref());
    match cli.command {
        None => std::process::exit(sitl::run(&default_sitl_args())),
        Some(Command::Sitl(args)) => std::process::exit(sitl::run(&args)),
        Some(Command::Swarm(args)) => std::process::exit(swarm::run(&args)),
        Some(Command::Autopilot(args)) => match autopilot_server::run(&args) {
            Ok(never) => match never {},
            Err(e) => fail(e),
        },
        Some(Command::Bench(args)) => std::process::exit(bench::run(&args)),
        Some(Command::Fly(args)) => std::process::exit(fly::run(&args)),
        Some(Command::Mission(m)) => std::process::exit(mission_cmd::run(&m)),
        Some(Command::Analyze(a)) => std::process::exit(analyze_cmd::run(&a)),
        Some(Command::Identify(a)) => std::process::exit(quadsitl::identify_cmd::run(&a)),
        Some(Command::ExportVectors(v)) => std::process::exit(vectors_cmd::run(&v)),
        Some(Command::View(v)) => std::process::exit(view::replay::run(&v)),
        Some(Command::Plot(p)) => std::process::exit(plot_cmd::run(&p.log, p.out.as_deref())),
        Some(Command::Montecarlo(m)) => std::process::exit(match &m.action {
            Some(MontecarloAction::Merge(args)) => montecarlo::merge(args),
            None => montecarlo::run(&m.run),
        }),
        Some(Command::Plant(p)) => match p.action {
            Some(PlantAction::Replay(r)) => replay(r),
            None => serve_plant(&p.serve),
        },
    }
}

/// Installs the diagnostics subscriber. A `--log-level` becomes `RUST_LOG` for the processes
/// this one starts, so a SITL's children show what the launcher was asked to.
fn start_diagnostics(log_level: Option<&str>) {
    let filter = quadsitl::diagnostics::filter(log_level).unwrap_or_else(|e| fail(e));
    if let Some(spec) = log_level {
        // SAFETY: no other thread exists yet, so none reads the environment meanwhile.
        unsafe { std::env::set_var("RUST_LOG", spec) };
    }
    quadsitl::diagnostics::install(filter);
}

/// A command line clap refused, as one line and exit code 2 (help and version as clap
/// prints them).
fn one_line(e: clap::Error) -> ! {
    use clap::error::ErrorKind::*;
    if matches!(
        e.kind(),
        DisplayHelp | DisplayVersion | DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit()
    }
    let text = e.render().to_string();
    // The first paragraph: clap puts what is missing on the indented lines after the first.
    let first: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    if first.is_empty() {
        eprintln!("quadsitl: the command line is not valid");
    } else {
        eprintln!("quadsitl: {}", first.join(" "));
    }
    std::process::exit(2)
}

/// The options `quadsitl sitl` has when none are given.
fn default_sitl_args() -> SitlArgs {
    match Cli::try_parse_from(["quadsitl", "sitl"]).map(|c| c.command) {
        Ok(Some(Command::Sitl(args))) => args,
        _ => fail("internal: default sitl arguments do not parse"),
    }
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
        airframe: cli::load_airframe(&r.airframe).unwrap_or_else(|e| fail(e)),
        inputs: r.inputs,
        out: r.out,
        dt_s: r.dt,
        init: r.init,
        home_alt_m: r.home_alt,
        core: r.core,
    };
    match replay::run(&job) {
        Ok(rows) => {
            tracing::info!(target: "quadsitl", "wrote {rows} rows to {}", job.out.display())
        }
        Err(e) => fail(e),
    }
}
