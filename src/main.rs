//! The `quadsitl` executable: parses the command line and hands each subcommand to its edge.

mod cli;
mod init;
mod replay;

use clap::Parser;

use cli::{Cli, Command, PlantAction, fail};

fn main() {
    let cli = Cli::parse();
    match cli.command {
        None => fail("plant serving is not wired yet"),
        Some(Command::Sitl(_)) => fail("plant serving is not wired yet"),
        Some(Command::Plant(p)) => match p.action {
            Some(PlantAction::Replay(r)) => {
                let loaded = airframe::resolve(&r.airframe).unwrap_or_else(|e| fail(e));
                for w in &loaded.warnings {
                    eprintln!("quadsitl: warning: {w}");
                }
                let job = replay::ReplayJob {
                    airframe: loaded.airframe,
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
            None => fail("plant serving is not wired yet"),
        },
    }
}
