//! `quadsitl fly --in-process` on the example survey (issue 14's ≥ 1,000× real time): one
//! whole flight per iteration, from reading the plan to the report. The setup prints the
//! flight's simulated seconds; the real-time factor is that over criterion's time.

use clap::Parser;
use criterion::{Criterion, criterion_group, criterion_main};
use quadsitl::cli::{Cli, Command};

const PLAN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/missions/examples/survey.plan");

fn fly_survey(c: &mut Criterion) {
    let args = match Cli::try_parse_from(["quadsitl", "fly", PLAN, "--in-process"]) {
        Ok(Cli {
            command: Some(Command::Fly(a)),
            ..
        }) => a,
        _ => panic!("the fly arguments parse"),
    };
    let plan = missions::read_file(args.file.as_ref())
        .expect("the example reads")
        .0;
    let flight = |plan| quadsitl::fly::fly_plan(&args, plan).expect("a report");
    let first = flight(plan.clone());
    assert!(first.completed, "{:?}", first.failure);
    eprintln!(
        "fly_in_process_survey: {:.1} simulated s a flight",
        first.sim_time_s
    );
    let mut group = c.benchmark_group("fly");
    group.sample_size(20);
    group.bench_function("fly_in_process_survey", |b| b.iter(|| flight(plan.clone())));
    group.finish();
}

criterion_group!(benches, fly_survey);
criterion_main!(benches);
