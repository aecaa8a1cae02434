//! One supervised child process: started so that it dies with the launcher, its stderr relayed
//! line by line and its last lines kept, stopped politely and then firmly.

use std::collections::VecDeque;
use std::ffi::OsString;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How many of a child's last stderr lines are kept for the report when it dies.
const KEPT_LINES: usize = 20;
/// glibc's tunables, taken from the environment when a process starts.
const GLIBC_TUNABLES: &str = "GLIBC_TUNABLES";
/// Turns off glibc's restartable-sequence registration. Nothing in the children uses rseq,
/// and with it registered every lockstep hand-over pays the kernel's rseq update on the way
/// back to user space (`quadsitl bench`: 0.12 ms of CPU per simulated second).
const RSEQ_OFF: &str = "glibc.pthread.rseq=0";

/// The children's GLIBC_TUNABLES: the user's own, if any, with rseq off added.
fn without_rseq(user: Option<OsString>) -> OsString {
    match user {
        Some(mut tunables) if !tunables.is_empty() => {
            tunables.push(":");
            tunables.push(RSEQ_OFF);
            tunables
        }
        _ => OsString::from(RSEQ_OFF),
    }
}
/// How long a stopped child gets between SIGTERM and SIGKILL.
pub const STOP_GRACE: Duration = Duration::from_secs(2);
/// How long the relay may take to drain what a dead child wrote before the report.
const DRAIN_WAIT: Duration = Duration::from_secs(1);
/// Poll period while waiting for a child to exit.
const WAIT_POLL: Duration = Duration::from_millis(10);

/// A child process and the relay of its stderr.
pub struct Child {
    /// What the messages call it: "plant" or "autopilot" (in a swarm, with its instance).
    pub name: String,
    process: std::process::Child,
    /// Set once the child has been reaped (its PID may then belong to someone else).
    status: Option<ExitStatus>,
    relay: Option<JoinHandle<()>>,
    last_lines: Arc<Mutex<VecDeque<String>>>,
}

impl Child {
    /// Starts `exe args…` with stdout inherited and stderr relayed as `[name] line`.
    ///
    /// The child asks the kernel for SIGTERM when its parent dies (PR_SET_PDEATHSIG), so it
    /// does not outlive a launcher that is SIGKILLed. Linux sends that signal when the
    /// *thread* that forked the child ends, so children must be spawned from the launcher's
    /// main thread, which lives as long as the process.
    ///
    /// With `cpu`, the child runs on that CPU only (see [`lockstep_cpu`]).
    pub fn spawn(
        name: String,
        exe: &Path,
        args: &[OsString],
        cpu: Option<usize>,
    ) -> std::io::Result<Child> {
        let launcher = std::process::id() as libc::pid_t;
        // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes within it.
        let cpu_set = cpu.map(|c| unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(c, &mut set);
            set
        });
        let mut command = std::process::Command::new(exe);
        command
            .args(args)
            .env(
                GLIBC_TUNABLES,
                without_rseq(std::env::var_os(GLIBC_TUNABLES)),
            )
            .stdin(Stdio::null())
            .stdout(Stdio::inherit())
            .stderr(Stdio::piped());
        // SAFETY: the closure runs between fork and exec and calls only async-signal-safe
        // functions (prctl, getppid, sched_setaffinity); it allocates nothing.
        unsafe {
            command.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // The launcher may have died between fork and prctl; then no signal will come.
                if libc::getppid() != launcher {
                    return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
                }
                if let Some(set) = &cpu_set {
                    let size = std::mem::size_of::<libc::cpu_set_t>();
                    if libc::sched_setaffinity(0, size, set) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                }
                Ok(())
            });
        }
        let mut process = command.spawn()?;
        let last_lines = Arc::new(Mutex::new(VecDeque::with_capacity(KEPT_LINES)));
        let relay = process.stderr.take().map(|stderr| {
            let kept = Arc::clone(&last_lines);
            let name = name.clone();
            std::thread::spawn(move || relay(&name, stderr, &kept))
        });
        Ok(Child {
            name,
            process,
            status: None,
            relay,
            last_lines,
        })
    }

    /// The child's PID.
    pub fn pid(&self) -> u32 {
        self.process.id()
    }

    /// The exit status if the child has exited (reaping it), without waiting.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            // An error here means there is no child to wait for: count it as gone.
            self.status = match self.process.try_wait() {
                Ok(s) => s,
                Err(_) => Some(ExitStatus::default()),
            };
        }
        self.status
    }

    /// Sends SIGTERM unless the child has already exited.
    pub fn terminate(&mut self) {
        if self.exited().is_none() {
            // SAFETY: kill(2) with the PID of our own unreaped child, which cannot be reused.
            unsafe { libc::kill(self.pid() as libc::pid_t, libc::SIGTERM) };
        }
    }

    /// SIGKILLs the child if it still runs and reaps it.
    pub fn kill(&mut self) {
        if self.exited().is_none() {
            let _ = self.process.kill();
            self.status = self.process.wait().ok().or(Some(ExitStatus::default()));
        }
    }

    /// The last lines the child wrote to stderr, after waiting briefly for the relay to
    /// reach the end of what it wrote.
    pub fn last_words(&mut self) -> Vec<String> {
        let deadline = Instant::now() + DRAIN_WAIT;
        while self.relay.as_ref().is_some_and(|r| !r.is_finished()) && Instant::now() < deadline {
            std::thread::sleep(WAIT_POLL);
        }
        if self.relay.as_ref().is_some_and(JoinHandle::is_finished) {
            let _ = self.relay.take().map(JoinHandle::join);
        }
        let kept = self.last_lines.lock().unwrap_or_else(|e| e.into_inner());
        kept.iter().cloned().collect()
    }
}

impl Child {
    /// "the NAME exited (STATUS); its last words:" and its last stderr lines, indented.
    pub fn death_report(&mut self, role: &str) -> String {
        let status = self.exited().map_or_else(String::new, |s| s.to_string());
        let mut report = format!("the {role} exited ({status}); its last words:");
        let words = self.last_words();
        if words.is_empty() {
            report.push_str("\n    (nothing on stderr)");
        }
        for line in words {
            report.push_str("\n    ");
            report.push_str(&line);
        }
        report
    }
}

impl Drop for Child {
    /// A child never outlives its handle, whatever path the launcher leaves by.
    fn drop(&mut self) {
        self.kill();
    }
}

/// SIGTERM to every child still running, up to `STOP_GRACE` for them to go, then SIGKILL.
pub fn stop_all(children: &mut [&mut Child]) {
    for c in children.iter_mut() {
        c.terminate();
    }
    let deadline = Instant::now() + STOP_GRACE;
    while children.iter_mut().any(|c| c.exited().is_none()) && Instant::now() < deadline {
        std::thread::sleep(WAIT_POLL);
    }
    for c in children.iter_mut() {
        c.kill();
    }
}

/// Copies the child's stderr to ours line by line, keeping the last `KEPT_LINES`.
fn relay(name: &str, stderr: std::process::ChildStderr, kept: &Mutex<VecDeque<String>>) {
    let mut reader = BufReader::new(stderr);
    let mut buf = Vec::new();
    loop {
        buf.clear();
        match reader.read_until(b'\n', &mut buf) {
            Ok(0) | Err(_) => return,
            Ok(_) => {}
        }
        let line = String::from_utf8_lossy(&buf);
        let line = line.trim_end_matches(['\n', '\r']);
        // A closed stderr of ours must not stop the draining, or the child would block.
        let _ = writeln!(std::io::stderr().lock(), "[{name}] {line}");
        let mut kept = kept.lock().unwrap_or_else(|e| e.into_inner());
        if kept.len() == KEPT_LINES {
            kept.pop_front();
        }
        kept.push_back(line.to_owned());
    }
}

/// The CPU both children of instance `instance` share at `--speed max`, if this process may
/// run on more than one. In lockstep the plant and the autopilot never compute at the same
/// time: on one CPU each hands over to the other without a cross-CPU wake-up, which is most of
/// what a frame costs (measured with `quadsitl bench`). Instances spread over the CPUs.
pub fn lockstep_cpu(instance: u16) -> Option<usize> {
    let allowed = allowed_cpus()?;
    (allowed.len() > 1).then(|| allowed[instance as usize % allowed.len()])
}

/// As [`lockstep_cpu`], never the first CPU this process may run on: for a pair whose view
/// a browser on this machine shows. Pinned there at `--speed max`, the pair starved that
/// CPU's kernel work (CPU 0's) until a browser showing the page froze, unable even to exit
/// (a thread in uninterruptible `__flush_work`); unpinned, every hand-over is a cross-CPU
/// wake-up, which made the bench's flight cost 3.4× (`quadsitl bench --view`).
pub fn lockstep_cpu_beside_the_first(instance: u16) -> Option<usize> {
    let allowed = allowed_cpus()?;
    let others = allowed.get(1..).filter(|o| !o.is_empty())?;
    Some(others[instance as usize % others.len()])
}

/// Runs `start` with this thread kept to the first CPU this process may run on, then gives
/// the thread its CPUs back: the threads `start` spawns stay on the first CPU (a new thread
/// inherits its creator's affinity). A view's threads go there, beside the browser and off
/// the CPUs [`lockstep_cpu_beside_the_first`] gives the lockstep pairs, which they would
/// otherwise preempt now and then.
pub fn spawning_on_the_first_cpu<T>(start: impl FnOnce() -> T) -> T {
    let Some(before) = this_threads_cpus() else {
        return start();
    };
    let cpus = cpus_in(&before);
    if cpus.len() < 2 {
        return start();
    }
    let first = cpus[0];
    let size = std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: sched_setaffinity reads a cpu_set_t of the size given, for the calling thread
    // (0); CPU_SET writes within the set.
    unsafe {
        let mut only: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(first, &mut only);
        let pinned = libc::sched_setaffinity(0, size, &only) == 0;
        let out = start();
        if pinned {
            libc::sched_setaffinity(0, size, &before);
        }
        out
    }
}

/// The CPUs this process may run on, in order.
fn allowed_cpus() -> Option<Vec<usize>> {
    this_threads_cpus().map(|set| cpus_in(&set))
}

/// The calling thread's CPU mask.
fn this_threads_cpus() -> Option<libc::cpu_set_t> {
    // SAFETY: sched_getaffinity writes a cpu_set_t of the size given.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        (libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) == 0)
            .then_some(set)
    }
}

/// The CPUs in `set`, in order.
fn cpus_in(set: &libc::cpu_set_t) -> Vec<usize> {
    // SAFETY: CPU_ISSET reads within the set.
    (0..libc::CPU_SETSIZE as usize)
        .filter(|&c| unsafe { libc::CPU_ISSET(c, set) })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rseq_off_is_added_to_the_users_tunables() {
        assert_eq!(without_rseq(None), "glibc.pthread.rseq=0");
        assert_eq!(without_rseq(Some("".into())), "glibc.pthread.rseq=0");
        assert_eq!(
            without_rseq(Some("glibc.malloc.check=3".into())),
            "glibc.malloc.check=3:glibc.pthread.rseq=0"
        );
    }
}
