//! `quadsitl sitl` from the outside: the launcher as a user runs it, its two children found
//! in /proc by their command lines, signals sent by PID.
//!
//! Each test has an instance of its own in 150..160, so its children's ports and command
//! lines (`quadsitl plant --instance=I …`) are its own even with tests running in parallel.
//! Every process a test starts, and every child of its instance, is SIGKILLed by PID when
//! the test ends, passed or failed.
//!
//! To hold the launcher in a known state without any switch in the product, some tests give
//! it a FIFO as the airframe file: the plant then blocks opening it, alive but without its
//! HIL port, and the launcher waits for that port before it starts the autopilot. Tests that
//! need both children running check that the autopilot stays up for a second first.

mod common;

use std::ffi::CString;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::TempPath;
use common::processes::{children, spawn_collecting_stderr, wait_until};

const EXE: &str = env!("CARGO_BIN_EXE_quadsitl");
/// How long a child may take to go once its launcher is gone or has stopped it (the
/// launcher's grace is 2 s before SIGKILL; PR_SET_PDEATHSIG acts at once).
const GONE_WITHIN: Duration = Duration::from_secs(2);

/// A launcher started by a test.
struct Launcher {
    process: Child,
    instance: u16,
    status: Option<ExitStatus>,
    stderr: mpsc::Receiver<String>,
}

impl Launcher {
    /// `quadsitl sitl --instance=I --speed max EXTRA…`, stdout discarded, stderr collected.
    fn start(instance: u16, extra: &[&str]) -> Launcher {
        let (process, stderr) = spawn_collecting_stderr(
            Command::new(EXE)
                .arg("sitl")
                .arg(format!("--instance={instance}"))
                .args(["--speed", "max"])
                .args(extra),
        );
        Launcher {
            process,
            instance,
            status: None,
            stderr,
        }
    }

    fn pid(&self) -> libc::pid_t {
        self.process.id() as libc::pid_t
    }

    /// The exit status once the launcher has exited.
    fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.process.try_wait().expect("try_wait on the launcher");
        }
        self.status
    }

    /// Waits up to `within` for the launcher to exit.
    fn wait_exit(&mut self, within: Duration) -> Option<ExitStatus> {
        wait_until(within, || self.exited().is_some());
        self.exited()
    }

    /// Sends `signal` to the launcher (still running: it has not been reaped).
    fn signal(&mut self, signal: libc::c_int) {
        assert!(self.exited().is_none(), "the launcher is not running");
        // SAFETY: kill(2) on our own unreaped child.
        assert_eq!(unsafe { libc::kill(self.pid(), signal) }, 0);
    }

    /// Sends `signal` (named `name`) to the launcher alone and expects it to exit 0 within
    /// the children's grace and a second.
    fn stops_cleanly_on(&mut self, signal: libc::c_int, name: &str) {
        self.signal(signal);
        let status = self.wait_exit(GONE_WITHIN + Duration::from_secs(1));
        let status = status.unwrap_or_else(|| panic!("the launcher exits on {name}"));
        assert_eq!(status.code(), Some(0), "{}", self.stderr());
    }

    /// Everything the launcher wrote to stderr (call once it has exited).
    fn stderr(&self) -> String {
        self.stderr
            .recv_timeout(Duration::from_secs(5))
            .expect("the launcher's stderr reaches its end")
    }

    fn plants(&self) -> Vec<libc::pid_t> {
        children("plant", self.instance)
    }

    fn autopilots(&self) -> Vec<libc::pid_t> {
        children("autopilot", self.instance)
    }

    /// Waits until the plant runs, blocked on the FIFO airframe, and returns its PID.
    fn waiting_plant(&mut self) -> libc::pid_t {
        let mut plant = None;
        wait_until(Duration::from_secs(5), || {
            plant = self.plants().first().copied();
            plant.is_some() || self.exited().is_some()
        });
        let plant = plant.unwrap_or_else(|| panic!("no plant started: {}", self.stderr()));
        // Held on the FIFO, the plant never opens its port, so the autopilot must not start.
        std::thread::sleep(Duration::from_millis(300));
        assert!(self.autopilots().is_empty(), "the autopilot started early");
        assert!(
            self.exited().is_none(),
            "the launcher exited: {}",
            self.stderr()
        );
        plant
    }

    /// The PIDs of both children (plants, then autopilots) once they have stayed up a second.
    fn children_staying_up(&mut self) -> Vec<libc::pid_t> {
        assert!(self.both_children_stay_up(), "{}", self.stderr());
        self.plants().into_iter().chain(self.autopilots()).collect()
    }

    /// Whether both children come up and stay up for a second (`false`: the launcher
    /// exited first).
    fn both_children_stay_up(&mut self) -> bool {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut up_since: Option<Instant> = None;
        while Instant::now() < deadline {
            if self.exited().is_some() {
                return false;
            }
            let up = !self.plants().is_empty() && !self.autopilots().is_empty();
            match up_since {
                _ if !up => up_since = None,
                None => up_since = Some(Instant::now()),
                Some(t) if t.elapsed() >= Duration::from_secs(1) => return true,
                Some(_) => {}
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        panic!("within 10 s neither did both children stay up nor did the launcher exit");
    }
}

impl Drop for Launcher {
    fn drop(&mut self) {
        if self.exited().is_none() {
            let _ = self.process.kill();
            let _ = self.process.wait();
        }
        for pid in self.plants().into_iter().chain(self.autopilots()) {
            // SAFETY: kill(2) by PID on a process of this test's own instance.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    }
}

/// The command line of process `pid`, one string per argument.
fn argv(pid: libc::pid_t) -> Vec<String> {
    let raw = std::fs::read(format!("/proc/{pid}/cmdline")).expect("the process's cmdline");
    raw.split(|b| *b == 0)
        .filter(|a| !a.is_empty())
        .map(|a| String::from_utf8_lossy(a).into_owned())
        .collect()
}

/// Whether `pid` is a live process (neither gone nor a zombie).
fn alive(pid: libc::pid_t) -> bool {
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
        return false;
    };
    // The state follows the parenthesized command name, which may itself hold ") ".
    let state = stat
        .rsplit_once(") ")
        .and_then(|(_, rest)| rest.chars().next());
    !matches!(state, Some('Z' | 'X') | None)
}

/// A FIFO to give the plant as its airframe file, removed on drop.
struct Fifo(TempPath);

impl Fifo {
    fn new(test: &str) -> Fifo {
        let path = TempPath::new(&format!("sitl-{test}.fifo"));
        let name = path.path().to_str().expect("a UTF-8 temp path");
        let c = CString::new(name).expect("no NUL");
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
        Fifo(path)
    }

    fn airframe(&self) -> String {
        format!("--airframe={}", self.0.path().display())
    }
}

/// A launcher on `instance` with a FIFO (named by `test`) as the plant's airframe, once its
/// plant waits on it; the FIFO (held until the test ends), the launcher, the plant's PID.
fn waiting_plant_launcher(test: &str, instance: u16) -> (Fifo, Launcher, libc::pid_t) {
    let fifo = Fifo::new(test);
    let mut l = Launcher::start(instance, &[&fifo.airframe()]);
    let plant = l.waiting_plant();
    (fifo, l, plant)
}

#[test]
fn an_autopilot_that_dies_stops_the_plant_and_is_reported() {
    let mut l = Launcher::start(150, &[]);
    assert!(l.both_children_stay_up(), "{}", l.stderr());
    let plant = l.plants();
    for pid in l.autopilots() {
        // SAFETY: kill(2) by PID on this test's own autopilot child.
        unsafe { libc::kill(pid, libc::SIGKILL) };
    }
    let status = l
        .wait_exit(Duration::from_secs(5))
        .expect("the launcher exits once the autopilot has died");
    let stderr = l.stderr();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("quadsitl: the autopilot exited") && stderr.contains("its last words:"),
        "{stderr}"
    );
    // Its last words: what it said before dying (its start-up line at least).
    assert!(stderr.contains("autopilot: vehicle 151"), "{stderr}");
    assert!(
        !plant.iter().any(|p| alive(*p)),
        "the plant outlived the autopilot"
    );
}

#[test]
fn a_plant_that_cannot_start_is_reported_and_no_autopilot_starts() {
    let mut l = Launcher::start(151, &["--airframe=/nonexistent/quadsitl-airframe.toml"]);
    let status = l
        .wait_exit(Duration::from_secs(5))
        .expect("the launcher exits");
    let stderr = l.stderr();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("quadsitl: the plant exited (exit status: 2); its last words:"),
        "{stderr}"
    );
    assert!(
        stderr.contains("no such built-in airframe or file"),
        "{stderr}"
    );
    assert!(!stderr.contains("[autopilot]"), "{stderr}");
    assert!(l.plants().is_empty() && l.autopilots().is_empty());
}

#[test]
fn the_plant_dies_with_a_sigkilled_launcher() {
    let (_fifo, mut l, plant) = waiting_plant_launcher("sigkill", 152);
    l.signal(libc::SIGKILL);
    // No handler runs in a SIGKILLed launcher: only PR_SET_PDEATHSIG can stop the plant.
    assert!(
        wait_until(GONE_WITHIN, || !alive(plant)),
        "the plant outlived its SIGKILLed launcher"
    );
}

#[test]
fn both_children_die_with_a_sigkilled_launcher() {
    let mut l = Launcher::start(153, &[]);
    let pids = l.children_staying_up();
    l.signal(libc::SIGKILL);
    assert!(
        wait_until(GONE_WITHIN, || !pids.iter().any(|p| alive(*p))),
        "a child outlived its SIGKILLed launcher"
    );
}

#[test]
fn sigterm_stops_the_plant_and_exits_0() {
    let (_fifo, mut l, plant) = waiting_plant_launcher("sigterm", 154);
    l.stops_cleanly_on(libc::SIGTERM, "SIGTERM");
    assert!(!alive(plant), "the plant outlived the launcher");
}

#[test]
fn sigterm_stops_both_children_and_exits_0() {
    let mut l = Launcher::start(155, &[]);
    let pids = l.children_staying_up();
    l.stops_cleanly_on(libc::SIGTERM, "SIGTERM");
    assert!(
        !pids.iter().any(|p| alive(*p)),
        "a child outlived the launcher"
    );
}

#[test]
fn sigint_stops_the_plant_and_exits_0() {
    let (_fifo, mut l, plant) = waiting_plant_launcher("sigint", 156);
    // Only the launcher: a terminal's Ctrl-C would reach the children too, and the
    // launcher must stop them when it alone is interrupted.
    l.stops_cleanly_on(libc::SIGINT, "SIGINT");
    assert!(!alive(plant), "the plant outlived the launcher");
}

#[test]
fn the_plant_gets_the_options_as_given() {
    let fifo = Fifo::new("options");
    let airframe = fifo.airframe();
    let mut l = Launcher::start(
        157,
        &[
            &airframe,
            "--home",
            "-35.36,149.16,584",
            "--wind=-1,2,0.5",
            "--sensors",
            "ideal",
            "--seed",
            "9",
            "--rate",
            "500",
            "--tcp",
        ],
    );
    let argv = argv(l.waiting_plant());
    for expected in [
        "plant",
        "--instance=157",
        "--speed=max",
        "--home=-35.36,149.16,584",
        "--wind=-1,2,0.5",
        "--sensors=ideal",
        "--seed=9",
        "--rate=500",
        "--tcp",
        airframe.as_str(),
    ] {
        assert!(
            argv.iter().any(|a| a == expected),
            "{expected} not in {argv:?}"
        );
    }
}

#[test]
fn bad_options_are_refused_before_anything_starts() {
    for bad in [&["--instance=200"][..], &["--speed=0"], &["--home=91,0,0"]] {
        let out = Command::new(EXE)
            .arg("sitl")
            .args(bad)
            .stdin(Stdio::null())
            .output()
            .expect("run quadsitl sitl");
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
    }
}

/// The README's `quadsitl sitl … --fault …` example line, as its arguments after `sitl`.
fn readme_sitl_fault_line() -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let line = readme
        .lines()
        .find(|l| l.starts_with("quadsitl sitl ") && l.contains("--fault"))
        .expect("a `quadsitl sitl … --fault` example in the README");
    let command = line.split_once('#').map_or(line, |(c, _)| c);
    command
        .split_whitespace()
        .skip(2)
        .map(String::from)
        .collect()
}

#[test]
fn the_readme_fault_example_reaches_the_plant_and_fires() {
    let args = readme_sitl_fault_line();
    let faults: Vec<&String> = args
        .iter()
        .skip_while(|a| *a != "--fault")
        .skip(1)
        .step_by(2)
        .collect();
    assert_eq!(faults.len(), 2, "{args:?}");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut l = Launcher::start(158, &args);
    assert!(l.both_children_stay_up(), "{}", l.stderr());
    let plant = argv(l.plants()[0]);
    for f in &faults {
        let expected = format!("--fault={f}");
        assert!(plant.contains(&expected), "{expected} not in {plant:?}");
    }
    // At --speed max (about 200× real time) the 14 simulated seconds the example spans
    // pass within the second the children stayed up; one more leaves room for a busy CPU.
    std::thread::sleep(Duration::from_secs(1));
    l.signal(libc::SIGTERM);
    assert!(l.wait_exit(GONE_WITHIN + Duration::from_secs(1)).is_some());
    let stderr = l.stderr();
    for fired in [
        "[plant] plant: fault applied at t = 5.000 s: Rotor { index: 2, health: Degraded(0.6) } (scheduled)",
        "[plant] plant: fault applied at t = 10.000 s: WindGust([[0.0, 8.0, 0.0]]) (scheduled)",
        "[plant] plant: fault applied at t = 14.000 s: WindGust([[0.0, 0.0, 0.0]]) (scheduled)",
    ] {
        assert!(stderr.contains(fired), "{fired:?} not in:\n{stderr}");
    }
}
