//! Running a shard's trials: the runner seam, and the parallel loop around it.

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Campaign, Draw, Shard};

/// One trial to fly: its place in the campaign, the seed for the simulator's noise, and the
/// vehicle it flies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trial {
    /// k in 0..N.
    pub index: u64,
    /// The simulator's seed (wind, sensor noise).
    pub seed: u64,
    /// The dispersed plant.
    pub draw: Draw,
}

/// What a trial's flight came to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrialOutcome {
    /// Whether the scenario's pass criteria held.
    pub passed: bool,
    /// Why it failed (or anything worth keeping when it passed).
    pub reason: Option<String>,
    /// Figures of the flight, named with their unit (`peak_tilt_deg`, `tracking_rms_m`,
    /// `settling_time_s`, `touchdown_speed_mps`); a metric that does not apply is absent.
    /// Non-finite values are dropped: JSON has no NaN, and a NaN metric has no percentile.
    pub metrics: BTreeMap<String, f64>,
}

/// The seam to the simulator: the root package flies a trial in-process.
pub trait TrialRunner: Sync {
    /// Flies `trial` to the end of the scenario. Must depend on nothing but `trial` (and
    /// the campaign it was built for), so trials replay and shards agree.
    fn run(&self, trial: &Trial) -> TrialOutcome;
}

impl<F: Fn(&Trial) -> TrialOutcome + Sync> TrialRunner for F {
    fn run(&self, trial: &Trial) -> TrialOutcome {
        self(trial)
    }
}

/// A trial and its outcome: one line of `trials.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// k in 0..N.
    pub index: u64,
    /// The trial's seed.
    pub seed: u64,
    /// The dispersed plant.
    pub draw: Draw,
    /// Whether the pass criteria held.
    pub passed: bool,
    /// Why it failed, if it did.
    pub reason: Option<String>,
    /// The flight's figures.
    pub metrics: BTreeMap<String, f64>,
}

impl TrialRecord {
    /// The record of `trial` flown to `outcome`; a non-finite figure is left out (JSON has
    /// no NaN).
    pub fn of(trial: &Trial, outcome: TrialOutcome) -> TrialRecord {
        TrialRecord {
            index: trial.index,
            seed: trial.seed,
            draw: trial.draw,
            passed: outcome.passed,
            reason: outcome.reason,
            metrics: outcome
                .metrics
                .into_iter()
                .filter(|(_, v)| v.is_finite())
                .collect(),
        }
    }
}

/// How far a run is, reported after each trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Trials finished.
    pub done: u64,
    /// Trials this run will fly.
    pub total: u64,
    /// Of those finished, how many failed.
    pub failures: u64,
}

impl Campaign {
    /// Flies `shard`'s trials on all cores and returns their records in trial order,
    /// calling `progress` (from the worker threads) after each. A trial whose runner panics
    /// is recorded as failed with the panic's message, so one bad draw cannot take a
    /// campaign of thousands down with it.
    pub fn run(
        &self,
        shard: Shard,
        runner: &dyn TrialRunner,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Vec<TrialRecord> {
        let indices: Vec<u64> = shard.trials(self.trials).collect();
        let total = indices.len() as u64;
        // One lock for both counts, held while reporting, so reports arrive in order and
        // each is a consistent (done, failures) pair; a flight takes far longer than this.
        let counts = Mutex::new((0u64, 0u64));
        // An indexed parallel iterator collects in input order, whichever worker finished
        // first.
        indices
            .into_par_iter()
            .map(|index| {
                let record = self.run_one(index, runner);
                let mut counts = counts
                    .lock()
                    .unwrap_or_else(|poisoned| poisoned.into_inner());
                counts.0 += 1;
                counts.1 += u64::from(!record.passed);
                progress(Progress {
                    done: counts.0,
                    total,
                    failures: counts.1,
                });
                record
            })
            .collect()
    }

    fn run_one(&self, index: u64, runner: &dyn TrialRunner) -> TrialRecord {
        let trial = self
            .trial(index)
            .expect("a shard's trials are below the campaign's N");
        let outcome =
            catch_unwind(AssertUnwindSafe(|| runner.run(&trial))).unwrap_or_else(|panic| {
                let message = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "no message".to_string());
                TrialOutcome {
                    passed: false,
                    reason: Some(format!("the trial panicked: {message}")),
                    metrics: BTreeMap::new(),
                }
            });
        TrialRecord::of(&trial, outcome)
    }
}
