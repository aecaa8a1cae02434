//! What several integration tests share (each test uses a part of it).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub mod cli;
pub mod flight;
pub mod judge;
pub mod processes;

/// A path of one test's own under the system temp dir, named by the process and `what`, so
/// tests run in parallel without sharing files; whatever is there (a file or a directory) is
/// removed on creation, left over from a crashed run, and on drop, also when the test fails.
pub struct TempPath(PathBuf);

impl TempPath {
    /// `quadsitl-PID-{what}` under the temp dir, with nothing there yet.
    pub fn new(what: &str) -> Self {
        let path = std::env::temp_dir().join(format!("quadsitl-{}-{what}", std::process::id()));
        remove(&path);
        Self(path)
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        remove(&self.0);
    }
}

/// Removes the file or directory at `path`, if there is one.
fn remove(path: &Path) {
    let _ = match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => std::fs::remove_dir_all(path),
        Ok(_) => std::fs::remove_file(path),
        Err(_) => Ok(()),
    };
}

/// A directory of one test's own (`TempPath`), created empty.
pub fn scratch_dir(what: &str) -> TempPath {
    let dir = TempPath::new(what);
    std::fs::create_dir_all(dir.path()).expect("create the scratch directory");
    dir
}
