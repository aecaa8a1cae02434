//! What can go wrong in a campaign, each as one line that names the thing (the CLI prints
//! it and exits 2).

use std::path::PathBuf;

/// A refusal or failure of the campaign library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A `--disperse` entry that is not `NAME=σ`.
    #[error("--disperse entry '{0}' is not NAME=σ")]
    MalformedDispersion(String),
    /// A `--disperse` name we do not disperse.
    #[error("--disperse: unknown parameter '{name}' (known: {known})")]
    UnknownParameter {
        /// The name as given.
        name: String,
        /// The names we know, comma-separated.
        known: String,
    },
    /// A σ that is not a finite, non-negative number (or too large for a factor).
    #[error("--disperse {name}={value}: {why}")]
    BadSigma {
        /// The parameter.
        name: String,
        /// σ as given.
        value: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// The same name twice in one `--disperse`.
    #[error("--disperse: '{0}' is given twice")]
    DuplicateParameter(String),
    /// A `--shard` that is not `i/n` with 0 ≤ i < n.
    #[error("--shard '{text}': {why}")]
    BadShard {
        /// The shard as given (or read).
        text: String,
        /// What is wrong with it.
        why: String,
    },
    /// Environment variables that do not name one shard.
    #[error("{var}: {why}")]
    Environment {
        /// The variable (or flag) at fault.
        var: &'static str,
        /// What is wrong with it.
        why: String,
    },
    /// A trial index outside 0..N.
    #[error("trial {index} is outside the campaign's 0..{trials}")]
    TrialOutOfRange {
        /// The index asked for.
        index: u64,
        /// N.
        trials: u64,
    },
    /// A file that could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A file that is not the JSON we write (`line` 0: the whole file).
    #[error("{}{}: {source}", path.display(), line_suffix(*line))]
    Json {
        /// The file.
        path: PathBuf,
        /// The 1-based line of a JSON-lines file, 0 for a whole-file document.
        line: usize,
        /// What the parser said.
        source: serde_json::Error,
    },
    /// A histogram that plotters could not draw.
    #[error("{}: {why}", path.display())]
    Plot {
        /// The PNG.
        path: PathBuf,
        /// What plotters said.
        why: String,
    },
    /// Merge: nothing to merge.
    #[error("merge: no shard directories given")]
    NothingToMerge,
    /// Merge: a shard of another campaign, or split another way.
    #[error("merge: {} is not the same campaign as {}: {why}", dir.display(), first.display())]
    Mismatch {
        /// The directory that differs.
        dir: PathBuf,
        /// The first directory given, which the others are held to.
        first: PathBuf,
        /// The first difference.
        why: String,
    },
    /// Merge: the same shard twice.
    #[error("merge: shard {shard} is in both {} and {}", first.display(), second.display())]
    DuplicateShard {
        /// The shard, `i/n`.
        shard: String,
        /// Where it was first.
        first: PathBuf,
        /// Where it was again.
        second: PathBuf,
    },
    /// Merge: shards absent from the directories given.
    #[error("merge: shards missing: {0}")]
    MissingShards(String),
    /// Merge: a shard's trials are not exactly its share of 0..N.
    #[error("merge: {}: {why}", dir.display())]
    BadTrials {
        /// The shard's directory.
        dir: PathBuf,
        /// Which trial, and what is wrong.
        why: String,
    },
}

fn line_suffix(line: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(" line {line}")
    }
}
