//! `quadsitl swarm N`: N vehicles, each a `sitl`'s [`Pair`] on its own instance, supervised
//! by one launcher. The plants start first, each autopilot once its plant's HIL port is
//! open, and the table of where to connect is printed once every API port is open. All
//! children are in the launcher's process group, so one Ctrl-C reaches them all. With
//! `--view[=PORT]` the launcher serves one live page showing every vehicle (or, with
//! `--view-join PORT`, puts them all on another launcher's).
//!
//! A vehicle whose plant or autopilot dies is reported with its instance and the dead
//! child's last words, and its other child is stopped; the rest fly on, unless
//! `--all-or-nothing`. Exit codes: 0 when stopped by SIGINT or SIGTERM with every vehicle
//! alive, 1 when any died, 2 for bad input or a child that could not be started.

pub mod layout;
pub mod plan;

use std::collections::HashSet;
use std::time::{Duration, Instant};

use crate::cli::{SitlArgs, SwarmArgs};
use crate::sitl::child::{self, Child};
use crate::sitl::ready::{self, Transport};
use crate::sitl::{Pair, check_faults};
use crate::view::live::LiveView;
use crate::{ports, signals};

/// Wall-clock period of the supervision loop while vehicles start.
const START_POLL: Duration = Duration::from_millis(20);
/// Wall-clock period of the supervision loop once all run: a check of every child is
/// 2 N waitpid calls.
const RUN_POLL: Duration = Duration::from_millis(200);
/// How long the children may take to open their ports before the launcher goes on.
const READY_WAIT: Duration = Duration::from_secs(30);

/// One vehicle of the swarm.
struct Vehicle {
    args: SitlArgs,
    pair: Pair,
    started: bool,
    /// Reported dead (its children are stopped).
    dead: bool,
}

/// Runs the swarm until Ctrl-C, SIGTERM, or (with `--all-or-nothing`) a death; returns the
/// exit code.
pub fn run(args: &SwarmArgs) -> i32 {
    let mut plan = match plan::plan(args) {
        Ok(p) => p,
        Err(e) => return refuse(e),
    };
    // The page first: a port in use is refused before anything starts.
    let views = match start_views(args, &mut plan.vehicles) {
        Ok(v) => v,
        Err(e) => return refuse(e),
    };
    let view_url = views.first().map(|v| v.url().to_string());
    for v in &plan.vehicles {
        if let Err(e) = check_faults(&v.plant) {
            return refuse(e);
        }
    }
    let exe = match std::env::current_exe() {
        Ok(exe) => exe,
        Err(e) => return refuse(format!("cannot find this executable: {e}")),
    };
    if let Err(e) = signals::install() {
        return refuse(format!("cannot handle SIGINT/SIGTERM: {e}"));
    }
    let mut vehicles: Vec<Vehicle> = Vec::with_capacity(plan.vehicles.len());
    for v in plan.vehicles {
        match Pair::start_plant_in_swarm(&exe, &v) {
            Ok(pair) => vehicles.push(Vehicle {
                args: v,
                pair,
                started: false,
                dead: false,
            }),
            Err(e) => {
                stop_all(&mut vehicles);
                return refuse(format!("instance {}: {e}", v.plant.instance));
            }
        }
    }
    let since = Instant::now();
    let mut table_printed = false;
    let mut any_died = false;
    loop {
        if signals::requested().is_some() {
            tracing::info!(target: "quadsitl", "stopping {} vehicles", vehicles.len());
            stop_all(&mut vehicles);
            return i32::from(any_died);
        }
        let died = report_deaths(&mut vehicles);
        any_died |= died;
        if died && args.all_or_nothing {
            eprintln!("quadsitl: --all-or-nothing: stopping every vehicle");
            stop_all(&mut vehicles);
            return 1;
        }
        if vehicles.iter().all(|v| v.dead) {
            eprintln!("quadsitl: no vehicle is left");
            return 1;
        }
        let late = since.elapsed() >= READY_WAIT;
        if let Err(e) = start_autopilots(&mut vehicles, late) {
            stop_all(&mut vehicles);
            return refuse(e);
        }
        if !table_printed && all_ready(&vehicles, late) {
            print_table(&vehicles, args, view_url.as_deref());
            table_printed = true;
        }
        std::thread::sleep(if table_printed { RUN_POLL } else { START_POLL });
    }
}

/// One live page for the whole swarm (`--view[=PORT]`, PORT 8600 + the first instance by
/// default; or another launcher's, `--view-join PORT`), fed by a listener per vehicle whose
/// autopilot is pointed at it; nothing without either option. The views live as long as the
/// swarm.
fn start_views(args: &SwarmArgs, vehicles: &mut [SitlArgs]) -> Result<Vec<LiveView>, String> {
    let base = &args.sitl;
    let (port, join) = match (base.view, base.view_join) {
        (Some(port), _) => {
            let first = vehicles.first().map_or(0, |v| v.plant.instance);
            (port.unwrap_or(crate::view::BASE_PORT + first), false)
        }
        (None, Some(port)) => (port, true),
        (None, None) => return Ok(Vec::new()),
    };
    let airframe = airframe::resolve(&base.plant.airframe)
        .map_err(|e| e.to_string())?
        .airframe;
    let addr = std::net::SocketAddr::new(base.links.bind, port);
    // One frame for the page: every vehicle's truth measured from the first one's home (or,
    // joined, from the host page's), so the layout's spacing shows.
    let Some(home) = vehicles.first().map(|v| v.plant.home.0) else {
        return Ok(Vec::new());
    };
    let mut views: Vec<LiveView> = Vec::with_capacity(vehicles.len());
    for v in vehicles.iter_mut() {
        let instance = v.plant.instance;
        let view = match views.first() {
            _ if join => LiveView::join(addr, instance, &airframe),
            None => LiveView::start(addr, instance, &airframe, home),
            Some(host) => LiveView::beside(host, instance, &airframe, home),
        }
        .map_err(|e| format!("instance {instance}: {e}"))?;
        v.view_link = Some(view.link_addr());
        views.push(view);
    }
    Ok(views)
}

/// The ports bound now, or `None` when the kernel's tables cannot be read.
fn bound(transport: Transport) -> Option<HashSet<u16>> {
    ready::open_ports(transport)
}

/// Starts the autopilot of every vehicle whose plant has opened its HIL port (or all, once
/// `late`).
fn start_autopilots(vehicles: &mut [Vehicle], late: bool) -> Result<(), String> {
    if vehicles.iter().all(|v| v.started || v.dead) {
        return Ok(());
    }
    let (udp, tcp) = (bound(Transport::Udp), bound(Transport::Tcp));
    for v in vehicles.iter_mut().filter(|v| !v.started && !v.dead) {
        let (port, transport) = v.pair.hil_port();
        let open = match transport {
            Transport::Udp => &udp,
            Transport::Tcp => &tcp,
        };
        if late || open.as_ref().is_none_or(|o| o.contains(&port)) {
            v.pair
                .start_autopilot(&v.args)
                .map_err(|e| format!("instance {}: {e}", v.args.plant.instance))?;
            v.started = true;
        }
    }
    Ok(())
}

/// Whether every living vehicle's autopilot has opened its API port (or it is `late`).
fn all_ready(vehicles: &[Vehicle], late: bool) -> bool {
    if !vehicles.iter().all(|v| v.started || v.dead) {
        return false;
    }
    let udp = bound(Transport::Udp);
    let ready = vehicles.iter().filter(|v| !v.dead).all(|v| {
        let port = ports::api_local_port(v.args.plant.instance);
        udp.as_ref().is_none_or(|o| o.contains(&port))
    });
    if !ready && late {
        tracing::warn!(
            target: "quadsitl",
            "not every autopilot has opened its API port after {} s; going on",
            READY_WAIT.as_secs()
        );
    }
    ready || late
}

/// Reports each vehicle with a child that has exited since the last look, and stops its
/// other child; true if any has.
fn report_deaths(vehicles: &mut [Vehicle]) -> bool {
    let mut any = false;
    for v in vehicles.iter_mut().filter(|v| !v.dead) {
        let mut children = v.pair.children();
        let Some(dead) = children.iter_mut().position(|c| c.exited().is_some()) else {
            continue;
        };
        child::stop_all(&mut children);
        let instance = v.args.plant.instance;
        eprintln!("{}", death_report(instance, children.swap_remove(dead)));
        v.dead = true;
        any = true;
    }
    any
}

/// "vehicle 4 (instance 3): the plant exited (…); its last words:" and its last lines.
fn death_report(instance: u16, c: &mut Child) -> String {
    // The child's name is "plant I" or "autopilot I": the role is its first word.
    let role = c.name.split(' ').next().unwrap_or("child").to_string();
    format!(
        "quadsitl: vehicle {} (instance {instance}): {}",
        ports::system_id(instance),
        c.death_report(&role)
    )
}

/// SIGTERM to every child of every vehicle at once, the grace for all, then SIGKILL.
fn stop_all(vehicles: &mut [Vehicle]) {
    let mut children: Vec<&mut Child> = vehicles
        .iter_mut()
        .flat_map(|v| v.pair.children())
        .collect();
    child::stop_all(&mut children);
}

/// The table of where to connect, on stdout: one QGroundControl for all, and each vehicle's
/// API and HIL ports.
fn print_table(vehicles: &[Vehicle], args: &SwarmArgs, view_url: Option<&str>) {
    use std::io::Write;
    let living = vehicles.iter().filter(|v| !v.dead).count();
    let links = &args.sitl.links;
    let default_gcs = std::net::SocketAddr::from(([127, 0, 0, 1], ports::GCS_REMOTE_PORT));
    let gcs = if links.gcs == default_gcs {
        format!(
            "QGroundControl on UDP {} (autoconnect) sees them all",
            ports::GCS_REMOTE_PORT
        )
    } else {
        format!("their GCS streams go to {}", links.gcs)
    };
    let mut out = format!(
        "quadsitl swarm: {living} vehicles running; {gcs} (≤ {} messages/s in all); \
         scripts on each API port: MAVSDK udpin://0.0.0.0:PORT, pymavlink udpin:0.0.0.0:PORT\n\
         instance  sysid  API port  HIL       home\n",
        plan::GCS_PORT_MSGS_PER_S
    );
    if let Some(url) = view_url {
        out = out.replacen('\n', &format!("\n3-D view of them all: {url}\n"), 1);
    }
    let hil = if args.sitl.plant.tcp { "tcp" } else { "udp" };
    for v in vehicles.iter().filter(|v| !v.dead) {
        let (i, home) = (v.args.plant.instance, v.args.plant.home.0);
        out.push_str(&format!(
            "{i:>8}  {:>5}  {:>8}  {hil} {:<4}  {:.7},{:.7},{}\n",
            ports::system_id(i),
            ports::api_remote_port(i),
            ports::hil_port(i),
            home.lat_deg,
            home.lon_deg,
            home.alt_amsl_m
        ));
    }
    let mut stdout = std::io::stdout().lock();
    let _ = stdout.write_all(out.as_bytes());
    let _ = stdout.flush();
}

/// One line on stderr and exit code 2.
fn refuse(message: String) -> i32 {
    eprintln!("quadsitl: error: {message}");
    2
}
