//! `quadsitl swarm` from the outside: bad input refused in one line with exit code 2 before
//! anything starts, and a vehicle that dies reported with its instance and last words while
//! the others fly on (or, with `--all-or-nothing`, all stop).
//!
//! The tests that start vehicles use instances in 161..=169 (sitl_launcher.rs has 150..160),
//! at `--speed max`; every child of those instances is SIGKILLed by PID when a test ends.

mod common;

use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use common::processes::{children, spawn_collecting_stderr, wait_until};

const EXE: &str = env!("CARGO_BIN_EXE_quadsitl");

/// Runs `quadsitl swarm ARGS…` to its end: (exit code, stderr).
fn swarm(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(EXE)
        .arg("swarm")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run quadsitl swarm");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[track_caller]
fn refused(args: &[&str], naming: &str) {
    let (code, stderr) = swarm(args);
    assert_eq!(code, Some(2), "{args:?}: {stderr}");
    assert_eq!(
        stderr.lines().count(),
        1,
        "{args:?}: not one line: {stderr}"
    );
    assert!(
        stderr.contains(naming),
        "{args:?}: {stderr} does not name {naming:?}"
    );
}

#[test]
fn a_count_beyond_the_200_instances_is_refused() {
    refused(&["201"], "1..=200");
    refused(&["0"], "1..=200");
    refused(&["many"], "1..=200");
}

#[test]
fn a_bad_instance_range_is_refused() {
    refused(&["--instances", "5..=3"], "empty");
    refused(&["--instances", "190..=200"], "0..=199");
    refused(&["--instances", "3..7"], "A..=B");
    refused(&["--instances=-1..=3"], "0..=199");
    refused(&["3", "--instances", "0..=4"], "holds 5");
    refused(&[], "--instances");
}

#[test]
fn bad_layouts_faults_and_options_are_refused_before_anything_starts() {
    refused(&["2", "--layout", "grid:0m"], "spacing");
    refused(&["2", "--layout", "hex:10m"], "grid:SPACINGm");
    refused(
        &["2", "--layout", "file:/nonexistent/homes.txt"],
        "/nonexistent/homes.txt",
    );
    refused(&["2", "--fault", "7:motor1-off@20"], "instance 7");
    refused(&["2", "--fault", "1:motor9-off@20"], "motor9");
    refused(&["2", "--instance", "5"], "--instances");
    refused(&["2", "--params", "p.toml"], "--params");
    refused(&["2", "--speed", "0"], "speed");
}

#[test]
fn a_view_on_a_port_in_use_or_none_to_join_is_refused_before_anything_starts() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("a loopback port");
    let port = taken.local_addr().expect("its address").port();
    // Instances no other test runs: nothing may start, so none does.
    let view = format!("--view={port}");
    refused(&["--instances", "150..=151", &view], &port.to_string());
    drop(taken);
    let join = format!("--view-join={port}");
    refused(&["--instances", "150..=151", &join], "--view-join");
}

/// A swarm started by a test, stopped and its instances' children killed when it ends.
struct Swarm {
    process: Child,
    instances: std::ops::RangeInclusive<u16>,
    stderr: mpsc::Receiver<String>,
}

impl Swarm {
    fn start(instances: std::ops::RangeInclusive<u16>, extra: &[&str]) -> Swarm {
        let (process, stderr) = spawn_collecting_stderr(
            Command::new(EXE)
                .arg("swarm")
                .arg(format!(
                    "--instances={}..={}",
                    instances.start(),
                    instances.end()
                ))
                .args(["--speed", "max", "--sensors", "ideal"])
                .args(extra),
        );
        Swarm {
            process,
            instances,
            stderr,
        }
    }

    fn children(&self, role: &str) -> Vec<(u16, libc::pid_t)> {
        self.instances
            .clone()
            .flat_map(|i| children(role, i).into_iter().map(move |p| (i, p)))
            .collect()
    }

    /// Waits until every vehicle's plant and autopilot run.
    fn wait_all_up(&mut self) {
        let n = self.instances.len();
        let up = wait_until(Duration::from_secs(20), || {
            self.children("plant").len() == n && self.children("autopilot").len() == n
        });
        assert!(up, "not every child came up");
    }

    /// Ctrl-C, as a user stops it; its exit status within 5 s.
    fn interrupt(&mut self) -> ExitStatus {
        // SAFETY: kill(2) on our own unreaped child.
        unsafe { libc::kill(self.process.id() as libc::pid_t, libc::SIGINT) };
        self.wait_exit(Duration::from_secs(5))
            .expect("the swarm stops")
    }

    fn wait_exit(&mut self, within: Duration) -> Option<ExitStatus> {
        let mut status = None;
        wait_until(within, || {
            status = self.process.try_wait().expect("try_wait");
            status.is_some()
        });
        status
    }

    fn stderr(&self) -> String {
        self.stderr
            .recv_timeout(Duration::from_secs(5))
            .expect("the launcher's stderr reaches its end")
    }
}

impl Drop for Swarm {
    fn drop(&mut self) {
        let _ = self.process.kill();
        let _ = self.process.wait();
        for role in ["plant", "autopilot"] {
            for (_, pid) in self.children(role) {
                // SAFETY: kill(2) by PID on a process of this test's own instances.
                unsafe { libc::kill(pid, libc::SIGKILL) };
            }
        }
    }
}

#[test]
fn a_dead_plant_is_reported_by_instance_and_the_others_fly_on() {
    let mut s = Swarm::start(161..=163, &[]);
    s.wait_all_up();
    let (_, plant) = s.children("plant")[1];
    assert_eq!(children("plant", 162), vec![plant]);
    // SAFETY: kill(2) by PID on this test's own child.
    unsafe { libc::kill(plant, libc::SIGKILL) };
    // Its autopilot is stopped; the other two vehicles keep both children.
    let stopped = wait_until(Duration::from_secs(5), || {
        children("autopilot", 162).is_empty()
    });
    assert!(stopped, "the dead plant's autopilot still runs");
    std::thread::sleep(Duration::from_millis(500));
    for i in [161, 163] {
        assert_eq!(children("plant", i).len(), 1, "instance {i}'s plant");
        assert_eq!(
            children("autopilot", i).len(),
            1,
            "instance {i}'s autopilot"
        );
    }
    assert!(s.process.try_wait().expect("try_wait").is_none());
    let status = s.interrupt();
    let stderr = s.stderr();
    assert_eq!(status.code(), Some(1), "a vehicle died: {stderr}");
    assert!(
        stderr.contains("vehicle 163 (instance 162): the plant exited (signal: 9 (SIGKILL))"),
        "{stderr}"
    );
    assert!(stderr.contains("its last words:\n    "), "{stderr}");
    for role in ["plant", "autopilot"] {
        assert!(s.children(role).is_empty(), "{role}s left after Ctrl-C");
    }
}

#[test]
fn all_or_nothing_stops_every_vehicle_when_one_dies() {
    let mut s = Swarm::start(164..=166, &["--all-or-nothing"]);
    s.wait_all_up();
    let (_, autopilot) = s.children("autopilot")[2];
    // SAFETY: kill(2) by PID on this test's own child.
    unsafe { libc::kill(autopilot, libc::SIGKILL) };
    let status = s
        .wait_exit(Duration::from_secs(5))
        .expect("the swarm stops by itself");
    let stderr = s.stderr();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("vehicle 167 (instance 166): the autopilot exited"),
        "{stderr}"
    );
    for role in ["plant", "autopilot"] {
        assert!(s.children(role).is_empty(), "{role}s left: {stderr}");
    }
}

#[test]
fn ctrl_c_with_every_vehicle_alive_is_exit_0() {
    let mut s = Swarm::start(167..=168, &[]);
    s.wait_all_up();
    let status = s.interrupt();
    assert_eq!(status.code(), Some(0), "{}", s.stderr());
    for role in ["plant", "autopilot"] {
        assert!(s.children(role).is_empty(), "{role}s left after Ctrl-C");
    }
}

#[test]
fn each_vehicle_of_a_swarm_writes_its_own_flight_log() {
    let dir = common::scratch_dir("swarm-log");
    let at = dir.path().to_str().expect("a UTF-8 path");
    let mut s = Swarm::start(169..=169, &["--log", at]);
    s.wait_all_up();
    // A few simulated seconds on the ground at --speed max, then Ctrl-C: the autopilot
    // closes its log on the way out.
    std::thread::sleep(Duration::from_secs(2));
    let status = s.interrupt();
    let stderr = s.stderr();
    assert_eq!(status.code(), Some(0), "{stderr}");
    let ulogs: Vec<_> = std::fs::read_dir(dir.path())
        .expect("the log directory")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ulg"))
        .collect();
    assert_eq!(ulogs.len(), 1, "{ulogs:?}");
    let name = ulogs[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.ends_with("_i169.ulg"),
        "{name}: the instance in the name"
    );
    let bytes = std::fs::read(&ulogs[0]).expect("the log reads");
    let log = flightlog::ulog::Log::parse(&bytes).expect("a whole ULog");
    let attitude = log
        .datasets
        .iter()
        .find(|d| d.name() == "vehicle_attitude")
        .expect("vehicle_attitude logged");
    // At --speed max two seconds of wall time are well over a simulated second at 100 Hz.
    assert!(attitude.len() > 100, "{} attitude rows", attitude.len());
    assert!(log.dropouts.is_empty(), "{:?}", log.dropouts);
}
