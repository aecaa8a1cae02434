//! `quadsitl sitl`: the plant and the autopilot as two supervised child processes.
//!
//! Both are this executable (`quadsitl plant …`, then `quadsitl autopilot …`, see
//! [`command_lines`]), launched as a [`Pair`] (the bench launches them the same way), in
//! the launcher's process group so a terminal's Ctrl-C reaches all three. The children die
//! with the launcher even when it is SIGKILLed (PR_SET_PDEATHSIG).
//! The autopilot starts once the plant has opened its HIL port, and the connection line is
//! printed once the autopilot has opened its API port.
//!
//! Exit codes: 0 when stopped by SIGINT (Ctrl-C) or SIGTERM — a stop the user asked for is
//! a normal end, whichever way it was asked; 1 when a child exits by itself (its last stderr
//! lines are printed); 2 when a child cannot be started.

pub(crate) mod child;
pub(crate) mod command_lines;
pub(crate) mod pair;
pub(crate) mod ready;

use std::time::{Duration, Instant};

pub(crate) use pair::Pair;
use ready::Transport;

use crate::cli::SitlArgs;
use crate::view::live::LiveView;
use crate::{ports, signals};

/// Wall-clock period of the supervision loop.
const POLL: Duration = Duration::from_millis(50);
/// How long a child may take to open its port before the launcher goes on without seeing it.
const READY_WAIT: Duration = Duration::from_secs(10);

/// Where the start-up is.
enum Phase {
    /// The plant runs; the autopilot starts once the plant's HIL port is open.
    PlantStarting(Instant),
    /// Both run; the connection line is printed once the autopilot's API port is open.
    AutopilotStarting(Instant),
    Running,
}

/// Runs the SITL until Ctrl-C or a child dies; returns the exit code.
pub fn run(args: &SitlArgs) -> i32 {
    let exe = match std::env::current_exe() {
        Ok(exe) => exe,
        Err(e) => {
            return refuse(format!(
                "cannot find this executable to start the plant: {e}"
            ));
        }
    };
    if let Err(e) = check_faults(&args.plant) {
        return refuse(e);
    }
    if let Err(e) = check_controller(args) {
        return refuse(e);
    }
    if let Err(e) = signals::install() {
        return refuse(format!("cannot handle SIGINT/SIGTERM: {e}"));
    }
    let instance = args.plant.instance;
    // The view first: a port in use is refused before anything starts.
    let view = match start_view(args) {
        Ok(v) => v,
        Err(e) => return refuse(e),
    };
    let mut args = args.clone();
    args.view_link = view.as_ref().map(LiveView::link_addr);
    let args = &args;
    let mut pair = match Pair::start_plant(&exe, args) {
        Ok(p) => p,
        Err(e) => return refuse(e),
    };
    let mut phase = Phase::PlantStarting(Instant::now());
    loop {
        if let Some(signal) = signals::requested() {
            let name = if signal == libc::SIGINT {
                "SIGINT"
            } else {
                "SIGTERM"
            };
            tracing::info!(target: "quadsitl", "stopping ({name})");
            pair.stop();
            return 0;
        }
        if let Some(code) = report_if_dead(&mut pair) {
            return code;
        }
        match phase {
            Phase::PlantStarting(since) => {
                let (port, transport) = pair.hil_port();
                if !is_open_or_late(port, transport, since, "plant", "HIL") {
                    std::thread::sleep(POLL);
                    continue;
                }
                if let Err(e) = pair.start_autopilot(args) {
                    // Only the plant runs yet.
                    pair.stop();
                    return refuse(e);
                }
                phase = Phase::AutopilotStarting(Instant::now());
            }
            Phase::AutopilotStarting(since) => {
                let port = ports::api_local_port(instance);
                if is_open_or_late(port, Transport::Udp, since, "autopilot", "API") {
                    tracing::info!(target: "quadsitl", "{}", where_to_connect(args));
                    if let Some(view) = &view {
                        tracing::info!(target: "quadsitl", "view: {}", view.url());
                    }
                    phase = Phase::Running;
                }
            }
            Phase::Running => {}
        }
        std::thread::sleep(POLL);
    }
}

/// The live view `--view` asks for (serving before the children start), or the one
/// `--view-join` joins.
fn start_view(args: &SitlArgs) -> Result<Option<LiveView>, String> {
    let p = &args.plant;
    let (port, join) = match (args.view, args.view_join) {
        (Some(port), _) => (port.unwrap_or(crate::view::BASE_PORT + p.instance), false),
        (None, Some(port)) => (port, true),
        (None, None) => return Ok(None),
    };
    let airframe = airframe::resolve(&p.airframe).map_err(|e| e.to_string())?;
    let addr = std::net::SocketAddr::new(args.links.bind, port);
    let view = if join {
        LiveView::join(addr, p.instance, &airframe.airframe)
    } else {
        LiveView::start(addr, p.instance, &airframe.airframe, p.home.0)
    };
    view.map(Some)
}

/// A gain file that does not fit the vehicle (its airframe, or the plant's frame rate) is
/// refused before anything starts.
fn check_controller(args: &SitlArgs) -> Result<(), String> {
    let c = &args.links.controller;
    if c.controller == crate::lqr_gain::ControllerName::Cascade && c.lqr_gain.is_none() {
        // Nothing to check: the airframe is not opened here (see `check_faults`).
        return Ok(());
    }
    let airframe = crate::cli::load_airframe(&args.plant.airframe).map_err(|e| e.to_string())?;
    args.links
        .controller
        .gain(&airframe, Some(f64::from(args.plant.rate)))
        .map(|_| ())
}

/// Refuses a bad `--fault` before the plant starts (the plant would refuse it too, but as a
/// child's last words). Only with faults given is the airframe read here: without them the
/// launcher never opens it, so an airframe that blocks (a FIFO) holds only the plant.
pub(crate) fn check_faults(p: &crate::cli::PlantArgs) -> Result<(), String> {
    if p.faults.is_empty() {
        return Ok(());
    }
    // The plant prints the airframe's warnings; the launcher only needs the airframe.
    let airframe = airframe::resolve(&p.airframe).map_err(|e| e.to_string())?;
    crate::plant_cmd::fault_schedule(&p.faults, &airframe.airframe).map(|_| ())
}

/// If a child has exited: stops the other, prints the dead one's last words, and returns 1.
fn report_if_dead(pair: &mut Pair) -> Option<i32> {
    let mut all = pair.children();
    let dead = all.iter_mut().position(|c| c.exited().is_some())?;
    child::stop_all(&mut all);
    let c = &mut all[dead];
    let role = c.name.clone();
    let report = format!("quadsitl: {}", c.death_report(&role));
    eprintln!("{report}");
    Some(1)
}

/// Whether the child has opened `port`, or has had `READY_WAIT` to do so (said once, and
/// then the launcher goes on: the check is a courtesy, not a condition).
fn is_open_or_late(port: u16, transport: Transport, since: Instant, who: &str, what: &str) -> bool {
    match ready::port_is_open(port, transport) {
        Some(true) | None => true,
        Some(false) if since.elapsed() < READY_WAIT => false,
        Some(false) => {
            tracing::warn!(
                target: "quadsitl",
                "the {who} has not opened its {what} port {port} after {} s; going on",
                READY_WAIT.as_secs()
            );
            true
        }
    }
}

/// The line that tells a user where to point a ground station or a script.
fn where_to_connect(args: &SitlArgs) -> String {
    let i = args.plant.instance;
    let api = ports::api_remote_port(i);
    let default_gcs = std::net::SocketAddr::from(([127, 0, 0, 1], ports::GCS_REMOTE_PORT));
    let gcs = if args.links.gcs == default_gcs {
        format!(
            "QGroundControl on UDP {} (autoconnect)",
            ports::GCS_REMOTE_PORT
        )
    } else {
        format!("GCS stream to {}", args.links.gcs)
    };
    let hil = if args.plant.tcp { "tcp" } else { "udp" };
    format!(
        "vehicle {} (instance {i}): {gcs}; MAVSDK udpin://0.0.0.0:{api}; \
         pymavlink udpin:0.0.0.0:{api}; HIL on {hil} 127.0.0.1:{}",
        ports::system_id(i),
        ports::hil_port(i)
    )
}

/// One line on stderr and exit code 2.
fn refuse(message: String) -> i32 {
    eprintln!("quadsitl: error: {message}");
    2
}
