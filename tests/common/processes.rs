//! The launcher tests' view of processes: children found in /proc by their command lines, a
//! launcher's stderr collected whole, polling with a deadline.

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Starts `command` with stdin and stdout closed and its stderr collected: the receiver
/// gets all of it once the process has closed it.
pub fn spawn_collecting_stderr(command: &mut Command) -> (Child, mpsc::Receiver<String>) {
    let mut process = command
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start quadsitl");
    let mut pipe = process.stderr.take().expect("stderr is piped");
    let (tx, stderr) = mpsc::channel();
    std::thread::spawn(move || {
        let mut text = String::new();
        let _ = pipe.read_to_string(&mut text);
        let _ = tx.send(text);
    });
    (process, stderr)
}

/// Live processes whose command line is `quadsitl ROLE … --instance=I …` (a zombie's
/// command line reads empty, so a dead child no longer counts).
pub fn children(role: &str, instance: u16) -> Vec<libc::pid_t> {
    let instance = format!("--instance={instance}");
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<libc::pid_t>().ok())
        .filter(|pid| {
            let Ok(raw) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
                return false;
            };
            let argv: Vec<&[u8]> = raw.split(|b| *b == 0).collect();
            argv.get(1) == Some(&role.as_bytes()) && argv.contains(&instance.as_bytes())
        })
        .collect()
}

/// Polls `done` every 20 ms for up to `within`; returns whether it came true.
pub fn wait_until(within: Duration, mut done: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + within;
    loop {
        if done() {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
