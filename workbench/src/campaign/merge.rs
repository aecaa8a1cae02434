//! Merging shard directories into the whole campaign. Refuses rather than summarise less
//! than the campaign: every shard of one split, each once, each holding exactly its trials,
//! all of one campaign.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::output::{ShardOutput, read_shard, write_shard};
use super::{Campaign, Error, Shard, Summary, TrialRecord};

/// The whole campaign put back together.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    /// The campaign every shard belonged to.
    pub campaign: Campaign,
    /// All N trials, in trial order.
    pub records: Vec<TrialRecord>,
    /// Their summary: the one the unsharded run writes.
    pub summary: Summary,
}

impl Merged {
    /// Writes the merged campaign to `dir` as the unsharded run would (shard 0/1).
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        write_shard(dir, &self.campaign, Shard::WHOLE, &self.records).map(|_| ())
    }
}

/// Reads the shard directories `dirs` and merges them, naming the directory and the reason
/// when they are not exactly one whole campaign.
pub fn merge<P: AsRef<Path>>(dirs: &[P]) -> Result<Merged, Error> {
    let shards = dirs
        .iter()
        .map(|dir| read_shard(dir.as_ref()).map(|s| (dir.as_ref().to_path_buf(), s)))
        .collect::<Result<Vec<(PathBuf, ShardOutput)>, Error>>()?;
    let (first_dir, first) = shards.first().ok_or(Error::NothingToMerge)?;
    let (campaign, count) = (first.campaign.clone(), first.shard.count);
    let mut by_index: BTreeMap<u64, &Path> = BTreeMap::new();
    for (dir, shard) in &shards {
        let mismatch = |why: String| Error::Mismatch {
            dir: dir.clone(),
            first: first_dir.clone(),
            why,
        };
        if let Some(why) = difference(&campaign, &shard.campaign) {
            return Err(mismatch(why));
        }
        if shard.shard.count != count {
            return Err(mismatch(format!(
                "split into {} shards, not {count}",
                shard.shard.count
            )));
        }
        if let Some(other) = by_index.insert(shard.shard.index, dir) {
            return Err(Error::DuplicateShard {
                shard: shard.shard.to_string(),
                first: other.to_path_buf(),
                second: dir.clone(),
            });
        }
        check_trials(dir, shard)?;
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::MissingShards(listed(&missing)));
    }
    let mut records: Vec<TrialRecord> = shards.into_iter().flat_map(|(_, s)| s.records).collect();
    records.sort_by_key(|r| r.index);
    let summary = Summary::of(&campaign, &records);
    Ok(Merged {
        campaign,
        records,
        summary,
    })
}

/// The first way `b` is not the campaign `a`, if any.
fn difference(a: &Campaign, b: &Campaign) -> Option<String> {
    let differs = |what: &str, x: String, y: String| Some(format!("{what} {y}, not {x}"));
    if a.scenario != b.scenario {
        differs("scenario", a.scenario.clone(), b.scenario.clone())
    } else if a.seed != b.seed {
        differs("seed", a.seed.to_string(), b.seed.to_string())
    } else if a.trials != b.trials {
        differs("trials", a.trials.to_string(), b.trials.to_string())
    } else if a.duration_s != b.duration_s {
        let duration =
            |d: Option<f64>| d.map_or("the scenario's own".to_string(), |s| format!("{s} s"));
        differs("duration", duration(a.duration_s), duration(b.duration_s))
    } else if a.dispersion != b.dispersion {
        let json = |d| serde_json::to_string(d).unwrap_or_default();
        differs("dispersion", json(&a.dispersion), json(&b.dispersion))
    } else if a.options != b.options {
        differs(
            "options",
            format!("{:?}", a.options),
            format!("{:?}", b.options),
        )
    } else {
        None
    }
}

/// Checks that `shard` holds each of its trials once, and only its own, each with the seed
/// and draw the campaign gives it (a record edited or from another build would not).
fn check_trials(dir: &Path, shard: &ShardOutput) -> Result<(), Error> {
    let refuse = |why: String| Error::BadTrials {
        dir: dir.to_path_buf(),
        why,
    };
    let mut seen = BTreeMap::new();
    for record in &shard.records {
        let k = record.index;
        let expected = shard.campaign.trial(k).map_err(|e| refuse(e.to_string()))?;
        if !shard.shard.contains(k) {
            return Err(refuse(format!(
                "trial {k} belongs to shard {}/{}, not {}",
                k % shard.shard.count,
                shard.shard.count,
                shard.shard
            )));
        }
        if seen.insert(k, ()).is_some() {
            return Err(refuse(format!("trial {k} appears twice")));
        }
        if record.seed != expected.seed || record.draw != expected.draw {
            return Err(refuse(format!(
                "trial {k}'s seed or draw is not the one the campaign gives it"
            )));
        }
    }
    let missing: Vec<String> = shard
        .shard
        .trials(shard.campaign.trials)
        .filter(|k| !seen.contains_key(k))
        .map(|k| k.to_string())
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(refuse(format!("trials missing: {}", listed(&missing))))
    }
}

/// A list for a one-line message: the first ten, then how many more.
fn listed(items: &[String]) -> String {
    match items.len() {
        0..=10 => items.join(", "),
        n => format!("{} and {} more", items[..10].join(", "), n - 10),
    }
}
