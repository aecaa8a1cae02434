//! Monte Carlo campaigns: N trials of one scenario on a dispersed vehicle, run on all cores,
//! split into shards across machines if need be, and summarised.
//!
//! The library owns everything but the flight: dispersion, seed derivation, sharding, the
//! output files, merging and summaries. The root package implements [`TrialRunner`] with
//! its in-process simulator and parses the command line. A campaign is a pure function of
//! its identity ([`Campaign`]): trial k's seed and draw depend on (seed, k) alone, so a
//! campaign run whole or in any number of shards writes the same `summary.json`.

mod dispersion;
mod error;
mod merge;
mod output;
mod progress;
mod run;
mod seed;
mod shard;
mod summary;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use dispersion::{Dispersion, Draw, Param};
pub use error::Error;
pub use merge::{Merged, merge};
pub use output::{ShardOutput, read_campaign, read_shard, write_shard};
pub use progress::progress_bar;
pub use run::{Progress, Trial, TrialOutcome, TrialRecord, TrialRunner};
pub use seed::trial_seed;
pub use shard::Shard;
pub use summary::{Failing, MetricStats, Summary};

/// What a campaign is: everything its results depend on, and nothing about how it is split.
/// Shards merge only when their campaigns are equal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Campaign {
    /// The scenario's label as the command line spelled it (`hover`, `mission:FILE`, …).
    pub scenario: String,
    /// The campaign seed every trial's seed derives from.
    pub seed: u64,
    /// N, the number of trials in the whole campaign.
    pub trials: u64,
    /// Simulated seconds per trial; `None` for the scenario's own length.
    pub duration_s: Option<f64>,
    /// What is dispersed, and by how much.
    pub dispersion: Dispersion,
    /// Anything else the runner's results depend on (faults, airframe, sensors, wind), as
    /// the command line spelled it, so shards flown differently refuse to merge.
    pub options: BTreeMap<String, String>,
}

impl Campaign {
    /// Trial `index` rebuilt from the identity alone: what `--replay K` runs again.
    pub fn trial(&self, index: u64) -> Result<Trial, Error> {
        if index >= self.trials {
            return Err(Error::TrialOutOfRange {
                index,
                trials: self.trials,
            });
        }
        let seed = trial_seed(self.seed, index);
        Ok(Trial {
            index,
            seed,
            draw: self.dispersion.draw(seed),
        })
    }
}

#[cfg(test)]
mod tests;
