//! What can go wrong writing or reading a vector set: one line naming the file and the reason.

use std::path::PathBuf;

/// A refusal to write or read test vectors.
#[derive(Debug, thiserror::Error)]
pub enum VectorError {
    /// A file or directory that could not be created, written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A file that is not what the format says it is.
    #[error("{}: {reason}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where.
        reason: String,
    },
}
