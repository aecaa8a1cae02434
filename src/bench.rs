//! `quadsitl bench`: how fast and how cheaply the SITL flies a whole flight (takeoff → hold
//! → land, until the vehicle disarms itself). First the two-process SITL at `--speed max`, flown over MAVLink by a
//! client inside the bench with the default telemetry on both links (the client's CPU is not
//! counted); then the same flight in process for comparison. Each `--runs` times; the
//! figures reported are the medians.
//!
//! Measured per flight: simulated seconds (telemetry `time_boot_ms` in process two, the
//! plant's clock in process), wall seconds over the same window, the real-time factor
//! (their ratio), and CPU — both children's user + system time from `/proc`, or this
//! process's own — per simulated second. The figures are reported, not asserted: exit code
//! 0 when every flight completed, 1 with a message when one did not.

mod client;
mod cpu;
mod in_process;
mod report;
mod two_process;

use crate::cli::BenchArgs;

/// Runs the benchmark; returns the exit code.
pub fn run(args: &BenchArgs) -> i32 {
    let exe = match std::env::current_exe() {
        Ok(exe) => exe,
        Err(e) => return failed(format!("cannot find this executable to start: {e}")),
    };
    let runs = args.runs;
    println!(
        "quadsitl bench: takeoff → hold {} s → land → auto-disarm, {runs} runs each",
        args.hold_s
    );
    println!();
    println!(
        "Two processes: quadsitl plant --speed max + quadsitl autopilot (instance {}), \
         default telemetry on the GCS and API links, both drained by the bench's client",
        args.instance
    );
    report::two_process_header();
    let mut two = Vec::new();
    for k in 1..=runs {
        match two_process::fly_once(&exe, args.instance, args.hold_s, args.stream_budget) {
            Ok(r) => {
                report::two_process_row(&k.to_string(), &r);
                two.push(r);
            }
            Err(e) => return failed(format!("two-process run {k}: {e}")),
        }
    }
    let two = report::two_process_medians(&two);

    println!();
    println!("In process: Sim::with_vehicle, default sensors, the same flight");
    report::in_process_header();
    let mut one = Vec::new();
    for k in 1..=runs {
        match in_process::fly_once(args.hold_s) {
            Ok(r) => {
                report::in_process_row(&k.to_string(), &r);
                one.push(r);
            }
            Err(e) => return failed(format!("in-process run {k}: {e}")),
        }
    }
    let one = report::in_process_medians(&one);
    report::summary(runs, &two, &one);
    0
}

/// One line on stderr and exit code 1: the bench ran but a flight did not complete.
fn failed(message: String) -> i32 {
    eprintln!("quadsitl: error: {message}");
    1
}
