//! `quadsitl bench --swarm N`: the cost of N vehicles at real time. It starts `quadsitl
//! swarm` on the top N instances (…=199) at `--speed 1`, drains the GCS port 14550 and every
//! API port with its own listeners (so every stream is sent, as to a ground station that
//! keeps up), waits for the warm-up, then measures a window of wall time:
//!
//! - CPU: every process of the swarm — the launcher (its threads too) and all 2 N children
//!   — from `/proc` schedstat, over the window, as % of one core per vehicle;
//! - frame lag: each plant counts every frame's wall-clock lag (see [`crate::pacing`]); the
//!   bench starts their count at the window with SIGUSR1 and reads each one's p99 and max
//!   from its last words when the swarm stops;
//! - memory: PSS (`/proc/PID/smaps_rollup`) summed over the same processes, per vehicle;
//! - messages a second on 14550 and on the API ports.
//!
//! The bench's own CPU (the listeners) is printed beside it and not counted.

use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::os::fd::AsRawFd;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::cpu;
use crate::ports;

/// How long the swarm may take to print its table (every child up).
const START_WAIT: Duration = Duration::from_secs(180);
/// The frame lag target (issue 18): every frame's lag at the 99th percentile.
const LAG_P99_TARGET_MS: f64 = 20.0;

/// What the bench measures of one swarm.
pub struct SwarmBench<'a> {
    pub exe: &'a Path,
    pub vehicles: u16,
    pub warmup: Duration,
    pub window: Duration,
    pub airframe: &'a str,
}

/// Runs it; returns the exit code (1 when the swarm did not run, or a vehicle died).
pub fn run(b: &SwarmBench) -> i32 {
    match measure(b) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("quadsitl: error: bench --swarm: {e}");
            1
        }
    }
}

fn measure(b: &SwarmBench) -> Result<(), String> {
    let n = b.vehicles;
    let first = ports::MAX_INSTANCE + 1 - n;
    let instances = first..=ports::MAX_INSTANCE;
    let mut listen_ports = vec![ports::GCS_REMOTE_PORT];
    listen_ports.extend(instances.clone().map(ports::api_remote_port));
    let systems = instances.clone().map(ports::system_id).collect();
    let listeners = Listeners::bind(&listen_ports, systems)?;
    let dir = std::env::temp_dir().join(format!("quadsitl-bench-swarm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    println!(
        "quadsitl bench --swarm {n}: quadsitl swarm --instances {first}..={} --speed 1 \
         --airframe {}; warm-up {} s, window {} s; the bench drains 14550 and every API port",
        ports::MAX_INSTANCE,
        b.airframe,
        b.warmup.as_secs_f64(),
        b.window.as_secs_f64()
    );
    let mut swarm = Command::new(b.exe)
        .arg("swarm")
        .arg(format!("--instances={first}..={}", ports::MAX_INSTANCE))
        .args(["--speed", "1", "--airframe", b.airframe])
        .current_dir(&dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start quadsitl swarm: {e}"))?;
    let launcher = swarm.id();
    let stdout = swarm.stdout.take().ok_or("no stdout")?;
    let stderr = swarm.stderr.take().ok_or("no stderr")?;
    let lags = Arc::new(Mutex::new(HashMap::<u16, (u64, f64, f64)>::new()));
    let relay = {
        let lags = Arc::clone(&lags);
        std::thread::spawn(move || collect_lags(stderr, &lags))
    };
    let result = (|| {
        let started = Instant::now();
        wait_for_table(stdout, n)?;
        println!(
            "all {n} vehicles up after {:.1} s",
            started.elapsed().as_secs_f64()
        );
        std::thread::sleep(b.warmup);
        let children = children_of(launcher);
        if children.len() != 2 * n as usize {
            return Err(format!(
                "{} children running, not {}",
                children.len(),
                2 * n
            ));
        }
        let mut all = children.clone();
        all.push(launcher);
        let plants: Vec<u32> = children
            .iter()
            .copied()
            .filter(|&p| role(p).as_deref() == Some("plant"))
            .collect();
        for &p in &plants {
            // SAFETY: kill(2) by PID on a plant of the swarm this bench started.
            unsafe { libc::kill(p as libc::pid_t, libc::SIGUSR1) };
        }
        let (cpu0, own0, counts0, t0) = (
            cpu_of(&all)?,
            cpu::self_cpu_s(),
            listeners.counts(),
            Instant::now(),
        );
        std::thread::sleep(b.window);
        let (cpu1, own1, counts1, wall_s) = (
            cpu_of(&all)?,
            cpu::self_cpu_s(),
            listeners.counts(),
            t0.elapsed().as_secs_f64(),
        );
        let alive = children_of(launcher).len();
        let pss_kb: u64 = all.iter().filter_map(|&p| pss_kb(p)).sum();
        let launcher_cpu = cpu::process_cpu_s(launcher).unwrap_or(0.0);
        Ok((
            cpu1 - cpu0,
            own1 - own0,
            [counts1[0] - counts0[0], counts1[1] - counts0[1]],
            wall_s,
            alive,
            pss_kb,
            launcher_cpu,
            plants.len(),
        ))
    })();
    // SAFETY: kill(2) on our own unreaped child (the swarm stops its children).
    unsafe { libc::kill(launcher as libc::pid_t, libc::SIGTERM) };
    let _ = swarm.wait();
    let _ = relay.join();
    listeners.stop();
    let _ = std::fs::remove_dir_all(&dir);
    let (cpu_s, own_s, counts, wall_s, alive, pss_kb, launcher_cpu, plants) = result?;
    let per_vehicle = 100.0 * cpu_s / wall_s / f64::from(n);
    println!(
        "CPU: {:.2} % of one core per vehicle ({:.1} % of a core for all {n} and the launcher, \
         {wall_s:.1} s); the launcher used {launcher_cpu:.2} s since it started",
        per_vehicle,
        100.0 * cpu_s / wall_s
    );
    println!(
        "memory: {:.1} MB PSS per vehicle ({:.0} MB for all processes)",
        pss_kb as f64 / 1024.0 / f64::from(n),
        pss_kb as f64 / 1024.0
    );
    println!(
        "messages: {:.0} a second on 14550 (≤ {}), {:.0} a second on the API ports",
        counts[0] as f64 / wall_s,
        crate::swarm::plan::GCS_PORT_MSGS_PER_S,
        counts[1] as f64 / wall_s
    );
    println!(
        "the bench's listeners: {:.1} % of a core (not counted)",
        100.0 * own_s / wall_s
    );
    let lags = lags.lock().unwrap_or_else(|e| e.into_inner());
    let mut p99s: Vec<f64> = lags.values().map(|l| l.1).collect();
    p99s.sort_by(f64::total_cmp);
    let max = lags.values().map(|l| l.2).fold(0.0, f64::max);
    let frames: Vec<u64> = lags.values().map(|l| l.0).collect();
    let expected = wall_s * 250.0;
    if p99s.len() != plants {
        return Err(format!(
            "{} of {plants} plants reported their frame lags",
            p99s.len()
        ));
    }
    println!(
        "frame lag over the window, each plant's p99: median {:.1} ms, worst {:.1} ms \
         (target ≤ {LAG_P99_TARGET_MS} ms); longest lag {max:.1} ms; frames per plant \
         {}..{} (real time: ~{expected:.0} at 250 Hz)",
        p99s[p99s.len() / 2],
        p99s[p99s.len() - 1],
        frames.iter().min().unwrap_or(&0),
        frames.iter().max().unwrap_or(&0),
    );
    if alive != 2 * n as usize {
        return Err(format!(
            "{} of {} children were alive at the end",
            alive,
            2 * n
        ));
    }
    Ok(())
}

/// Reads the swarm's table from its stdout until every vehicle's row is there.
fn wait_for_table(stdout: std::process::ChildStdout, n: u16) -> Result<(), String> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut lines = BufReader::new(stdout).lines();
        let mut rows = 0;
        while let Some(Ok(line)) = lines.next() {
            rows += usize::from(line.trim_start().starts_with(|c: char| c.is_ascii_digit()));
            if rows == n as usize {
                let _ = tx.send(());
            }
        }
    });
    rx.recv_timeout(START_WAIT)
        .map_err(|_| format!("the swarm did not start within {} s", START_WAIT.as_secs()))
}

/// Each plant's "N frames paced; wall-clock lag p50 … ms, p99 … ms, max … ms" line: by
/// instance, (frames, p99 ms, max ms). Every line goes on to our stderr too.
fn collect_lags(stderr: std::process::ChildStderr, lags: &Mutex<HashMap<u16, (u64, f64, f64)>>) {
    let mut reader = BufReader::new(stderr);
    let mut text = String::new();
    loop {
        text.clear();
        match reader.read_line(&mut text) {
            Ok(0) | Err(_) => return,
            Ok(_) => {}
        }
        if let Some((instance, lag)) = parse_lag_line(&text) {
            lags.lock()
                .unwrap_or_else(|e| e.into_inner())
                .insert(instance, lag);
        } else if text.contains("error") || text.contains("exited") {
            eprint!("{text}");
        }
    }
}

fn parse_lag_line(line: &str) -> Option<(u16, (u64, f64, f64))> {
    let rest = line.strip_prefix("[plant ")?;
    let (instance, rest) = rest.split_once(']')?;
    let (frames, rest) = rest.split_once(" frames paced;")?;
    let frames = frames.rsplit(' ').next()?.parse().ok()?;
    let ms = |key: &str| -> Option<f64> {
        let after = rest.split_once(key)?.1.trim_start();
        after.split(' ').next()?.parse().ok()
    };
    Some((instance.parse().ok()?, (frames, ms("p99")?, ms("max")?)))
}

/// The children of `pid` (the swarm's plants and autopilots).
fn children_of(pid: u32) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|p| {
            std::fs::read_to_string(format!("/proc/{p}/stat"))
                .ok()
                .and_then(|s| {
                    let (_, rest) = s.rsplit_once(')')?;
                    rest.split_whitespace().nth(1)?.parse::<u32>().ok()
                })
                == Some(pid)
        })
        .collect()
}

/// `plant` or `autopilot`: the first argument of the process's command line.
fn role(pid: u32) -> Option<String> {
    let raw = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
    let arg = raw.split(|b| *b == 0).nth(1)?;
    Some(String::from_utf8_lossy(arg).into_owned())
}

fn cpu_of(pids: &[u32]) -> Result<f64, String> {
    pids.iter().map(|&p| cpu::process_cpu_s(p)).sum()
}

/// Proportional set size of `pid`, kB.
fn pss_kb(pid: u32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/smaps_rollup")).ok()?;
    let line = text.lines().find(|l| l.starts_with("Pss:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// UDP listeners that read and count every MAVLink message the swarm's systems send to
/// them: the GCS port (index 0) and the API ports (the rest), counted apart. Others may
/// stream to 14550 too (any vehicle on the machine): theirs are not counted.
struct Listeners {
    counts: Arc<[AtomicU64; 2]>,
    running: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Listeners {
    fn bind(ports: &[u16], systems: std::collections::HashSet<u8>) -> Result<Listeners, String> {
        let mut sockets = Vec::with_capacity(ports.len());
        for &port in ports {
            let s = UdpSocket::bind(("127.0.0.1", port))
                .map_err(|e| format!("cannot listen on UDP 127.0.0.1:{port}: {e}"))?;
            s.set_nonblocking(true).map_err(|e| e.to_string())?;
            sockets.push(s);
        }
        let counts = Arc::new([AtomicU64::new(0), AtomicU64::new(0)]);
        let running = Arc::new(AtomicBool::new(true));
        let thread = {
            let (counts, running) = (Arc::clone(&counts), Arc::clone(&running));
            std::thread::spawn(move || drain(&sockets, &systems, &counts, &running))
        };
        Ok(Listeners {
            counts,
            running,
            thread: Some(thread),
        })
    }

    fn counts(&self) -> [u64; 2] {
        [
            self.counts[0].load(Ordering::Relaxed),
            self.counts[1].load(Ordering::Relaxed),
        ]
    }

    fn stop(mut self) {
        self.running.store(false, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Reads every socket as datagrams arrive (poll(2) over all), counting messages.
fn drain(
    sockets: &[UdpSocket],
    systems: &std::collections::HashSet<u8>,
    counts: &[AtomicU64; 2],
    running: &AtomicBool,
) {
    let mut fds: Vec<libc::pollfd> = sockets
        .iter()
        .map(|s| libc::pollfd {
            fd: s.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        })
        .collect();
    let mut buf = vec![0u8; 65_536];
    while running.load(Ordering::Relaxed) {
        // SAFETY: `fds` is a valid array of pollfd of the length given.
        let ready = unsafe { libc::poll(fds.as_mut_ptr(), fds.len() as libc::nfds_t, 100) };
        if ready <= 0 {
            continue;
        }
        for (i, fd) in fds.iter_mut().enumerate() {
            if fd.revents == 0 {
                continue;
            }
            fd.revents = 0;
            while let Ok(len) = sockets[i].recv(&mut buf) {
                let ours = frames_in(&buf[..len], systems);
                counts[usize::from(i > 0)].fetch_add(ours, Ordering::Relaxed);
            }
        }
    }
}

/// MAVLink frames from `systems` in one datagram, counted from their headers (v2 0xFD,
/// v1 0xFE).
fn frames_in(datagram: &[u8], systems: &std::collections::HashSet<u8>) -> u64 {
    let (mut i, mut n) = (0usize, 0u64);
    while i + 8 <= datagram.len() {
        let len = usize::from(datagram[i + 1]);
        let (size, system) = match datagram[i] {
            0xFD => (
                12 + len + if datagram[i + 2] & 1 != 0 { 13 } else { 0 },
                datagram[i + 5],
            ),
            0xFE => (8 + len, datagram[i + 3]),
            _ => break,
        };
        n += u64::from(systems.contains(&system));
        i += size;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plants_lag_line_is_read_back() {
        let line = "[plant 170] plant: 15000 frames paced; wall-clock lag p50 0.3 ms, p99 4.5 ms, max 19.0 ms\n";
        assert_eq!(parse_lag_line(line), Some((170, (15000, 4.5, 19.0))));
        assert_eq!(
            parse_lag_line("[autopilot 3] autopilot: Home position set"),
            None
        );
    }

    #[test]
    fn frames_are_counted_from_their_headers() {
        // Two unsigned v2 frames of 9 and 3 payload bytes, one v1 frame of 2.
        let mut d = vec![0xFD, 9, 0, 0, 0, 1, 1, 0, 0, 0];
        d.extend([0; 9 + 2]);
        d.extend([0xFD, 3, 0, 0, 0, 1, 1, 30, 0, 0]);
        d.extend([0; 3 + 2]);
        d.extend([0xFE, 2, 0, 1, 1, 0, 0, 0, 0, 0]);
        assert_eq!(frames_in(&d, &[1].into()), 3);
        assert_eq!(frames_in(&d, &[2].into()), 0);
    }
}
