//! `quadsitl montecarlo`: a campaign of N in-process trials of one scenario on dispersed
//! plants, on all cores (the workbench's campaign library does the dispersion, seeds,
//! sharding, output and merging; this module flies the trials). `--replay K` flies trial K
//! of a campaign's directory again, bit for bit; `montecarlo merge` joins shards.
//!
//! Exit codes: 0 every trial passed, 1 some failed, 2 bad input (one line naming it).

pub mod scenarios;
pub mod setup;

use std::path::{Path, PathBuf};

use workbench::campaign::{
    self, Campaign, Shard, Trial, TrialOutcome, TrialRecord, TrialRunner, progress_bar,
};

use crate::cli::{MergeArgs, MontecarloArgs};
use scenarios::Scenario;
use setup::TrialSetup;

pub const EXIT_ALL_PASSED: i32 = 0;
pub const EXIT_SOME_FAILED: i32 = 1;
pub const EXIT_BAD_INPUT: i32 = 2;

/// The campaign's trials flown in this process.
pub struct Runner {
    setup: TrialSetup,
}

impl Runner {
    /// The runner of `campaign`, or why it cannot be flown.
    pub fn new(campaign: &Campaign) -> Result<Runner, String> {
        Ok(Runner {
            setup: setup::setup(campaign)?,
        })
    }

    /// Flies `trial`, writing its ULog into `log_dir` when given.
    pub fn fly(&self, trial: &Trial, log_dir: Option<&Path>) -> TrialOutcome {
        Scenario::fly(&self.setup, trial, log_dir)
    }
}

impl TrialRunner for Runner {
    fn run(&self, trial: &Trial) -> TrialOutcome {
        self.fly(trial, None)
    }
}

/// Flies `campaign`'s `shard` on `threads` workers (all cores when `None`); the records.
pub fn fly_shard(
    campaign: &Campaign,
    shard: Shard,
    threads: Option<usize>,
    progress: &(dyn Fn(campaign::Progress) + Sync),
) -> Result<Vec<TrialRecord>, String> {
    let runner = Runner::new(campaign)?;
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    let pool = pool
        .build()
        .map_err(|e| format!("--threads: cannot start the workers: {e}"))?;
    Ok(pool.install(|| campaign.run(shard, &runner, progress)))
}

/// Runs `quadsitl montecarlo`; returns the exit code.
pub fn run(args: &MontecarloArgs) -> i32 {
    match run_or_refuse(args) {
        Ok(code) => code,
        Err(e) => refuse(e),
    }
}

fn run_or_refuse(args: &MontecarloArgs) -> Result<i32, String> {
    if let Some(k) = args.replay {
        return replay(args, k);
    }
    if args.log.is_some() {
        return Err("--log DIR goes with --replay K (a campaign writes no logs)".into());
    }
    let campaign = setup::campaign(args)?;
    let env = |k: &str| std::env::var(k).ok();
    let shard =
        Shard::resolve(args.shard.as_deref(), args.shards, &env).map_err(|e| e.to_string())?;
    if let Some(0) = args.threads {
        return Err("--threads: at least 1".into());
    }
    let out = out_dir(args.out.as_deref(), &campaign.scenario);
    let total = shard.trial_count(campaign.trials);
    eprintln!(
        "quadsitl montecarlo: {} trials of {} (shard {shard}: {total}), seed {}, into {}",
        campaign.trials,
        campaign.scenario,
        campaign.seed,
        out.display()
    );
    let records = fly_shard(&campaign, shard, args.threads, &progress_bar(total))?;
    let summary =
        campaign::write_shard(&out, &campaign, shard, &records).map_err(|e| e.to_string())?;
    Ok(report(&summary, &out))
}

/// Prints the summary's verdict and the failing trials; the exit code.
fn report(summary: &campaign::Summary, out: &Path) -> i32 {
    println!(
        "{} trials, {} failed ({:.1} %); wrote {}",
        summary.trials_run,
        summary.failures,
        summary.failure_rate * 100.0,
        out.display()
    );
    for f in &summary.failing {
        println!(
            "failed: trial {} (seed {}): {}",
            f.index,
            f.seed,
            f.reason.as_deref().unwrap_or("no reason given")
        );
    }
    if summary.failures == 0 {
        EXIT_ALL_PASSED
    } else {
        EXIT_SOME_FAILED
    }
}

/// `--replay K`: trial K of the campaign in `--out`, flown again; its outcome as JSON.
fn replay(args: &MontecarloArgs, index: u64) -> Result<i32, String> {
    let dir = match (&args.out, &args.scenario) {
        (Some(dir), _) => dir.clone(),
        (None, Some(label)) => out_dir(None, label),
        (None, None) => return Err("--replay K needs the campaign's directory: --out DIR".into()),
    };
    let campaign = campaign::read_campaign(&dir).map_err(|e| e.to_string())?;
    let trial = campaign
        .trial(index)
        .map_err(|e| format!("--replay {index}: {e}"))?;
    let runner = Runner::new(&campaign)?;
    let outcome = runner.fly(&trial, args.log.as_deref());
    let record = TrialRecord::of(&trial, outcome);
    let json = serde_json::to_string(&record).map_err(|e| e.to_string())?;
    println!("{json}");
    Ok(if record.passed {
        EXIT_ALL_PASSED
    } else {
        EXIT_SOME_FAILED
    })
}

/// Runs `quadsitl montecarlo merge`; returns the exit code.
pub fn merge(args: &MergeArgs) -> i32 {
    let merged = match campaign::merge(&args.dirs) {
        Ok(m) => m,
        Err(e) => return refuse(e.to_string()),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| out_dir(None, &merged.campaign.scenario));
    if let Err(e) = merged.write(&out) {
        return refuse(e.to_string());
    }
    report(&merged.summary, &out)
}

/// `--out`, else `montecarlo-<scenario>` (a mission's file stem).
fn out_dir(out: Option<&Path>, scenario: &str) -> PathBuf {
    if let Some(dir) = out {
        return dir.to_path_buf();
    }
    let name = match scenario.strip_prefix("mission:") {
        Some(file) => format!(
            "mission-{}",
            Path::new(file)
                .file_stem()
                .map_or("plan".into(), |s| s.to_string_lossy())
        ),
        None => scenario.to_string(),
    };
    PathBuf::from(format!("montecarlo-{name}"))
}

fn refuse(message: String) -> i32 {
    eprintln!("quadsitl: error: {message}");
    EXIT_BAD_INPUT
}
