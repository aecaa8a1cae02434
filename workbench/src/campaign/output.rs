//! A run's output directory:
//!
//! - `trials.jsonl`: one [`TrialRecord`] per line, in trial order;
//! - `shard.json`: the campaign identity and which shard this is (0/1 for a whole run), so
//!   the directory can be merged and its trials replayed;
//! - `summary.json`: the [`Summary`] of the trials here;
//! - `hist_<metric>.png`: each metric's histogram, failed trials in red.

use std::fs;
use std::io::{BufRead as _, BufReader, Write as _};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Campaign, Error, Shard, Summary, TrialRecord};
use crate::plot::histogram;

/// The trial records' file.
pub const TRIALS_FILE: &str = "trials.jsonl";
/// The shard identity's file.
pub const SHARD_FILE: &str = "shard.json";
/// The summary's file.
pub const SUMMARY_FILE: &str = "summary.json";

/// `shard.json`.
#[derive(Serialize, Deserialize)]
struct ShardFile {
    campaign: Campaign,
    shard: Shard,
    /// How many lines `trials.jsonl` should have, for a reader (merge checks the trials).
    trials_in_shard: u64,
}

/// A shard's directory as read back.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardOutput {
    /// The campaign it belongs to.
    pub campaign: Campaign,
    /// Which share of it.
    pub shard: Shard,
    /// Its trials, in file order.
    pub records: Vec<TrialRecord>,
}

/// Writes `shard`'s `records` of `campaign` to `dir` (made if need be): trials, shard
/// identity, summary and histograms. Returns the summary written.
pub fn write_shard(
    dir: &Path,
    campaign: &Campaign,
    shard: Shard,
    records: &[TrialRecord],
) -> Result<Summary, Error> {
    fs::create_dir_all(dir).map_err(io(dir))?;
    let mut in_order: Vec<&TrialRecord> = records.iter().collect();
    in_order.sort_by_key(|r| r.index);
    let mut lines = Vec::new();
    for record in &in_order {
        serde_json::to_writer(&mut lines, record).expect("a record is plain data");
        lines.push(b'\n');
    }
    write(&dir.join(TRIALS_FILE), &lines)?;
    let identity = ShardFile {
        campaign: campaign.clone(),
        shard,
        trials_in_shard: shard.trial_count(campaign.trials),
    };
    write(&dir.join(SHARD_FILE), &pretty(&identity))?;
    let summary = Summary::of(campaign, records);
    write(&dir.join(SUMMARY_FILE), &pretty(&summary))?;
    for metric in summary.metrics.keys() {
        let values = |passed: bool| -> Vec<f64> {
            in_order
                .iter()
                .filter(|r| r.passed == passed)
                .filter_map(|r| r.metrics.get(metric).copied())
                .collect()
        };
        let path = dir.join(format!("hist_{}.png", file_safe(metric)));
        histogram::draw(&path, metric, &values(true), &values(false))
            .map_err(|why| Error::Plot { path, why })?;
    }
    Ok(summary)
}

/// Reads a directory [`write_shard`] wrote. Checks each file's form, not that the trials
/// are the shard's (that is [`super::merge`]'s job).
pub fn read_shard(dir: &Path) -> Result<ShardOutput, Error> {
    let ShardFile {
        campaign, shard, ..
    } = read_identity(dir)?;
    let path = dir.join(TRIALS_FILE);
    let file = fs::File::open(&path).map_err(io(&path))?;
    let mut records = Vec::new();
    for (i, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(io(&path))?;
        if line.trim().is_empty() {
            continue;
        }
        let record = serde_json::from_str(&line).map_err(|source| Error::Json {
            path: path.clone(),
            line: i + 1,
            source,
        })?;
        records.push(record);
    }
    Ok(ShardOutput {
        campaign,
        shard,
        records,
    })
}

/// The campaign a run directory belongs to: what `--replay K` rebuilds trial K from.
pub fn read_campaign(dir: &Path) -> Result<Campaign, Error> {
    read_identity(dir).map(|file| file.campaign)
}

fn read_identity(dir: &Path) -> Result<ShardFile, Error> {
    let path = dir.join(SHARD_FILE);
    let text = fs::read_to_string(&path).map_err(io(&path))?;
    let file: ShardFile = serde_json::from_str(&text).map_err(|source| Error::Json {
        path: path.clone(),
        line: 0,
        source,
    })?;
    // serde checks the form; the shard's sense is ours to check.
    Shard::new(file.shard.index, file.shard.count).map_err(|why| Error::BadShard {
        text: format!("{} in {}", file.shard, path.display()),
        why,
    })?;
    Ok(file)
}

/// Pretty JSON with a final newline: struct fields in declaration order, maps sorted, floats
/// in their shortest round-trip form, so equal values give equal bytes.
fn pretty<T: Serialize>(value: &T) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(value).expect("a summary is plain data");
    bytes.push(b'\n');
    bytes
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut file = fs::File::create(path).map_err(io(path))?;
    file.write_all(bytes).map_err(io(path))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error {
    let path: PathBuf = path.to_path_buf();
    move |source| Error::Io {
        path: path.clone(),
        source,
    }
}

/// A metric name fit for a file name: anything but letters, digits, `_` and `-` becomes `_`.
fn file_safe(metric: &str) -> String {
    metric
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
