//! `quadsitl bench`: how fast and how cheaply the SITL flies a whole flight (takeoff → hold
//! → land, until the vehicle disarms itself). First the two-process SITL at `--speed max`, flown over MAVLink by a
//! client inside the bench with the default telemetry on both links (the client's CPU is not
//! counted); then the same flight in process for comparison. Each `--runs` times; the
//! figures reported are the medians.
//!
//! Measured per flight: simulated seconds (telemetry `time_boot_ms` in process two, the
//! plant's clock in process), wall seconds over the same window, the real-time factor
//! (their ratio), and CPU — both children's user + system time from `/proc`, or this
//! process's own — per simulated second. The two-process total is the plant's and the
//! autopilot's, split by process as the median flight split it; this process's own CPU over
//! the window (the client, and the launcher of the two children) is printed beside it and
//! not counted. The figures are reported, not asserted: exit code 0 when every flight
//! completed, 1 with a message when one did not.

mod campaign;
mod client;
mod cpu;
mod in_process;
mod page;
mod report;
mod swarm;
mod two_process;

use crate::cli::BenchArgs;
use two_process::Extra;

/// Runs the benchmark; returns the exit code.
pub fn run(args: &BenchArgs) -> i32 {
    if args.campaign {
        return campaign::run(args.trials, args.runs);
    }
    let exe = match std::env::current_exe() {
        Ok(exe) => exe,
        Err(e) => return failed(format!("cannot find this executable to start: {e}")),
    };
    // A bad airframe is a bad argument (exit 2), not a failed bench.
    let airframe =
        crate::cli::load_airframe(&args.airframe).unwrap_or_else(|e| crate::cli::fail(e));
    if let Some(vehicles) = args.swarm {
        return swarm::run(&swarm::SwarmBench {
            exe: &exe,
            vehicles,
            warmup: std::time::Duration::from_secs_f64(args.warmup_s),
            window: std::time::Duration::from_secs_f64(args.window_s),
            airframe: &args.airframe,
        });
    }
    let runs = args.runs;
    println!(
        "quadsitl bench: takeoff → hold {} s → land → auto-disarm, {runs} runs each, {} ({} IMU{})",
        args.hold_s,
        args.airframe,
        airframe.imu_count,
        if airframe.imu_count == 1 { "" } else { "s" }
    );
    println!();
    println!(
        "Two processes: quadsitl plant --speed max + quadsitl autopilot (instance {}), \
         default telemetry on the GCS and API links, both drained by the bench's client",
        args.instance
    );
    let extra = match (args.log, args.view) {
        (true, _) => Extra::Log,
        (false, true) => Extra::View,
        (false, false) => Extra::None,
    };
    let (two, with_extra) = if extra != Extra::None {
        println!(
            "each flight without, then with {}, alternately",
            extra.label()
        );
        match paired_tables(runs, &exe, args, extra) {
            Ok((two, other)) => (two, Some(other)),
            Err(e) => return failed(e),
        }
    } else {
        match table(runs, "two-process", || {
            two_process::fly_once(&exe, args, Extra::None)
        }) {
            Ok(medians) => (medians, None),
            Err(e) => return failed(e),
        }
    };

    println!();
    println!("In process: Sim::with_vehicle, default sensors, the same flight");
    let one = match table(runs, "in-process", || {
        in_process::fly_once(&airframe, args.hold_s)
    }) {
        Ok(medians) => medians,
        Err(e) => return failed(e),
    };
    report::summary(runs, &two, &one);
    if let Some(other) = with_extra {
        report::extra_cost(runs, extra.label(), &two, &other);
    }
    0
}

/// The two-process flights without and with `extra` (`--log` or `--view`), alternately (so
/// a machine's drift touches both alike): both tables, then both medians.
fn paired_tables(
    runs: u32,
    exe: &std::path::Path,
    args: &BenchArgs,
    extra: Extra,
) -> Result<(report::Medians, report::Medians), String> {
    let (mut plain, mut other) = (Vec::new(), Vec::new());
    report::header::<two_process::Run>();
    for k in 1..=runs {
        for (with, flown) in [(Extra::None, &mut plain), (extra, &mut other)] {
            let label = with.label();
            let run = two_process::fly_once(exe, args, with)
                .map_err(|e| format!("two-process {label} run {k}: {e}"))?;
            report::row(&format!("{k} {label}"), &run);
            flown.push(run);
        }
    }
    print!("without:      ");
    let plain = report::medians(&plain);
    print!("with {:<8} ", format!("{}:", extra.label()));
    let other = report::medians(&other);
    Ok((plain, other))
}

/// Flies `runs` flights with `fly`, printing the table of `kind` row by row, then the
/// medians; returns those, or why a flight did not complete.
fn table<F: report::Flight>(
    runs: u32,
    kind: &str,
    mut fly: impl FnMut() -> Result<F, String>,
) -> Result<report::Medians, String> {
    report::header::<F>();
    let mut flown = Vec::new();
    for k in 1..=runs {
        let run = fly().map_err(|e| format!("{kind} run {k}: {e}"))?;
        report::row(&k.to_string(), &run);
        flown.push(run);
    }
    Ok(report::medians(&flown))
}

/// One line on stderr and exit code 1: the bench ran but a flight did not complete.
fn failed(message: String) -> i32 {
    eprintln!("quadsitl: error: {message}");
    1
}
