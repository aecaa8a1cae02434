//! `quadsitl bench --campaign`: the Monte Carlo hover campaign as `quadsitl montecarlo
//! --trials N --scenario hover --duration 20` runs it (whole vehicle started in the air,
//! default sensors, the default dispersion, one worker per core), timed `runs` times.
//!
//! Per run: wall seconds, this process's CPU seconds (every worker's), the simulated
//! seconds flown (each trial's held start included), CPU per simulated second, and the
//! parallel efficiency: CPU / (wall × workers), the share of the cores the campaign kept
//! busy. The medians are compared with the target.

use std::time::Instant;

use clap::Parser;
use workbench::campaign::{Shard, TrialRecord};

use super::cpu;
use super::report::median;
use crate::cli::{Cli, Command};
use crate::montecarlo;

/// The campaign's wall time the bench aims under, s (500 trials on a 2-core machine).
const WALL_TARGET_S: f64 = 5.0;
/// Simulated seconds of each trial's hover.
const HOVER_S: &str = "20";

struct Run {
    wall_s: f64,
    cpu_s: f64,
    sim_s: f64,
    failures: usize,
}

/// Runs the campaign bench; the exit code (1 when the campaign could not be flown).
pub fn run(trials: u64, runs: u32) -> i32 {
    let line = [
        "quadsitl",
        "montecarlo",
        "--trials",
        &trials.to_string(),
        "--scenario",
        "hover",
        "--duration",
        HOVER_S,
    ];
    let args = match Cli::try_parse_from(line).map(|c| c.command) {
        Ok(Some(Command::Montecarlo(m))) => m.run,
        _ => return failed("internal: the campaign's command line does not parse".into()),
    };
    let campaign = match montecarlo::setup::campaign(&args) {
        Ok(c) => c,
        Err(e) => return failed(e),
    };
    let workers = rayon::current_num_threads();
    println!(
        "quadsitl bench --campaign: {}, {runs} runs, {workers} workers",
        line[1..].join(" ")
    );
    println!();
    println!(
        "{:>4} {:>8} {:>8} {:>9} {:>11} {:>11} {:>9}",
        "run", "wall s", "CPU s", "sim s", "CPU ms/s", "efficiency", "failed"
    );
    let mut flown = Vec::new();
    for k in 1..=runs {
        let (cpu0, start) = (cpu::self_cpu_s(), Instant::now());
        let records = match montecarlo::fly_shard(&campaign, Shard::WHOLE, None, &|_| {}) {
            Ok(r) => r,
            Err(e) => return failed(e),
        };
        let run = Run {
            wall_s: start.elapsed().as_secs_f64(),
            cpu_s: cpu::self_cpu_s() - cpu0,
            sim_s: sim_seconds(&records),
            failures: records.iter().filter(|r| !r.passed).count(),
        };
        println!(
            "{k:>4} {:>8.3} {:>8.3} {:>9.0} {:>11.3} {:>10.1} % {:>9}",
            run.wall_s,
            run.cpu_s,
            run.sim_s,
            run.cpu_s * 1e3 / run.sim_s,
            100.0 * run.cpu_s / (run.wall_s * workers as f64),
            run.failures
        );
        flown.push(run);
    }
    let wall = median(flown.iter().map(|r| r.wall_s));
    let cpu_ms = median(flown.iter().map(|r| r.cpu_s * 1e3 / r.sim_s));
    let efficiency = median(
        flown
            .iter()
            .map(|r| 100.0 * r.cpu_s / (r.wall_s * workers as f64)),
    );
    println!();
    println!(
        "median: wall {wall:.3} s (target < {WALL_TARGET_S} s: {}), CPU {cpu_ms:.3} ms per \
         simulated s, parallel efficiency {efficiency:.1} % on {workers} workers",
        if wall < WALL_TARGET_S {
            "met"
        } else {
            "missed"
        }
    );
    0
}

/// The simulated seconds the trials flew, held starts included.
fn sim_seconds(records: &[TrialRecord]) -> f64 {
    records
        .iter()
        .filter_map(|r| r.metrics.get("sim_time_s"))
        .sum()
}

fn failed(message: String) -> i32 {
    eprintln!("quadsitl: error: {message}");
    1
}
