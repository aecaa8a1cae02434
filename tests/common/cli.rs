//! Running the executable as a user types it, and the README lines that say how.

use std::path::Path;
use std::process::{Command, Output};

/// The lines of the first `sh` block after the README heading `heading`, exactly as written
/// there, blank lines left out.
pub fn readme_sh_lines(heading: &str) -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let section = readme
        .split(heading)
        .nth(1)
        .unwrap_or_else(|| panic!("the README has no section {heading:?}"));
    let block = section
        .split("```sh\n")
        .nth(1)
        .unwrap_or_else(|| panic!("{heading:?} has no sh block"));
    block
        .split("```")
        .next()
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(str::to_owned)
        .collect()
}

/// Runs `line` (`quadsitl …`, split at white space) in `dir` and waits for it.
pub fn run_in(dir: &Path, line: &str) -> Output {
    let mut words = line.split_whitespace();
    assert_eq!(words.next(), Some("quadsitl"), "{line}");
    Command::new(env!("CARGO_BIN_EXE_quadsitl"))
        .args(words)
        .current_dir(dir)
        .output()
        .expect("quadsitl runs")
}

/// Runs `line` in `dir`, requires it to succeed, and gives its standard output.
pub fn run_ok(dir: &Path, line: &str) -> String {
    let o = run_in(dir, line);
    assert!(
        o.status.success(),
        "{line}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}
