//! One flight of the two-process SITL: `quadsitl plant --speed max` and `quadsitl autopilot`
//! started as `quadsitl sitl` starts them (its [`Pair`]: command lines, CPU, death signal),
//! flown by the bench's client, measured, and killed by PID.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Parser;

use super::client::{self, Endpoints, Flown, Processes};
use super::cpu;
use crate::cli::{BenchArgs, Cli, Command, SitlArgs};
use crate::sitl::Pair;

/// How long the plant may take to open its HIL port.
const PLANT_READY_WAIT: Duration = Duration::from_secs(10);
/// Wall-clock cap of one flight, on top of a tenth of the hold (a real-time factor of 10).
const FLIGHT_CAP: Duration = Duration::from_secs(120);

/// The figures of one two-process flight.
#[derive(Debug, Clone, Copy)]
pub struct Run {
    pub sim_s: f64,
    pub wall_s: f64,
    pub plant_cpu_s: f64,
    pub autopilot_cpu_s: f64,
    /// The bench's own process over the same window (its client, and the launcher of the
    /// two children), not counted in [`Run::cpu_s`].
    pub bench_cpu_s: f64,
    /// Messages received on the API and the GCS link.
    pub messages: [u64; 2],
}

impl Run {
    fn from_flown(f: &Flown) -> Run {
        let d = |i: usize| f.end.cpu_s[i] - f.start.cpu_s[i];
        Run {
            sim_s: f64::from(f.end.sim_ms.saturating_sub(f.start.sim_ms)) * 1e-3,
            wall_s: (f.end.wall - f.start.wall).as_secs_f64(),
            plant_cpu_s: d(0),
            autopilot_cpu_s: d(1),
            bench_cpu_s: f.end.bench_cpu_s - f.start.bench_cpu_s,
            messages: [
                f.end.messages[0] - f.start.messages[0],
                f.end.messages[1] - f.start.messages[1],
            ],
        }
    }

    /// CPU of both processes together.
    pub fn cpu_s(&self) -> f64 {
        self.plant_cpu_s + self.autopilot_cpu_s
    }
}

impl Processes for Pair {
    fn check_alive(&mut self) -> Result<(), String> {
        Pair::check_alive(self)
    }

    fn cpu_s(&self) -> Result<[f64; 2], String> {
        let autopilot = self
            .autopilot()
            .ok_or("internal: no autopilot to measure")?;
        Ok([
            cpu::process_cpu_s(self.plant().pid())?,
            cpu::process_cpu_s(autopilot.pid())?,
        ])
    }
}

/// What a flight runs with besides the SITL itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extra {
    None,
    /// `--log` into a temporary directory (removed after).
    Log,
    /// The live view served by the bench, as `sitl --view` serves it, with a page's
    /// WebSocket connected and read.
    View,
}

impl Extra {
    /// As the tables label it.
    pub fn label(self) -> &'static str {
        match self {
            Extra::None => "plain",
            Extra::Log => "--log",
            Extra::View => "--view",
        }
    }
}

/// Flies one flight of the bench's airframe on its instance with `exe` as the two children,
/// with `extra`.
pub fn fly_once(exe: &Path, bench: &BenchArgs, extra: Extra) -> Result<Run, String> {
    let params = params_path(bench.instance);
    let log_dir = (extra == Extra::Log).then(|| params.with_extension("logs"));
    // A parameter file left by an earlier run would change the vehicle.
    let _ = std::fs::remove_file(&params);
    let result = fly_with_params(
        exe,
        bench,
        &params,
        log_dir.as_deref(),
        extra == Extra::View,
    );
    let _ = std::fs::remove_file(&params);
    if let Some(dir) = &log_dir {
        let _ = std::fs::remove_dir_all(dir);
    }
    result
}

fn fly_with_params(
    exe: &Path,
    bench: &BenchArgs,
    params: &Path,
    log_dir: Option<&Path>,
    view: bool,
) -> Result<Run, String> {
    let hold_s = bench.hold_s;
    // Bound before the autopilot starts, so its first telemetry already arrives.
    let (mut ends, gcs_sink) = Endpoints::bind(bench.instance)?;
    let mut args = sitl_args(bench.instance, gcs_sink, params, &bench.airframe)?;
    args.links.stream_budget = bench.stream_budget;
    args.links.log = log_dir.map(Path::to_path_buf);
    // The view and its page live as long as the flight (dropped after the children).
    let view = match view {
        true => {
            let (view, page) = view_with_page(&args)?;
            args.view_link = Some(view.link_addr());
            Some((view, page))
        }
        false => None,
    };
    // As `quadsitl sitl --speed max` runs them: both children on one CPU.
    let mut pair = Pair::start_plant(exe, &args)?;
    // `pair` is killed on every way out of here (Child's Drop kills too); SIGKILL by PID:
    // the children hold no state worth a graceful stop.
    let result = (|| {
        pair.wait_plant_ready(PLANT_READY_WAIT)?;
        pair.start_autopilot(&args)?;
        let deadline = Instant::now() + FLIGHT_CAP + Duration::from_secs_f64(hold_s / 10.0);
        client::fly(&mut ends, &mut pair, hold_s, deadline)
    })();
    pair.kill();
    // A view whose page heard nothing measured nothing.
    if let Some((_, page)) = &view
        && result.is_ok()
        && page.received_bytes() == 0
    {
        return Err("the view's page received no update during the flight".into());
    }
    result.map(|f| Run::from_flown(&f))
}

/// The live view on an ephemeral port and a page's WebSocket reading it.
fn view_with_page(
    args: &SitlArgs,
) -> Result<(crate::view::live::LiveView, super::page::Page), String> {
    let airframe = airframe::resolve(&args.plant.airframe).map_err(|e| e.to_string())?;
    let any_port = SocketAddr::from(([127, 0, 0, 1], 0));
    let view = crate::view::live::LiveView::start(
        any_port,
        args.plant.instance,
        &airframe.airframe,
        args.plant.home.0,
    )?;
    let addr = view
        .addr()
        .ok_or("internal: the bench's view serves no page")?;
    // The page's reader keeps to the first CPU, as a browser's page would sit beside the
    // view's threads (see `spawning_on_the_first_cpu`).
    let page = crate::sitl::child::spawning_on_the_first_cpu(|| super::page::Page::connect(addr))?;
    Ok((view, page))
}

/// The options `quadsitl sitl --speed max --instance I --airframe A` runs with, the GCS
/// stream sent to the bench and parameters kept in a file of the bench's own.
fn sitl_args(
    instance: u16,
    gcs: SocketAddr,
    params: &Path,
    airframe: &str,
) -> Result<SitlArgs, String> {
    let argv = [
        "quadsitl".to_string(),
        "sitl".into(),
        format!("--instance={instance}"),
        "--speed=max".into(),
        format!("--gcs={gcs}"),
        format!("--airframe={airframe}"),
    ];
    let mut args = match Cli::try_parse_from(argv).map(|c| c.command) {
        Ok(Some(Command::Sitl(a))) => a,
        _ => return Err("internal: the bench's sitl options do not parse".into()),
    };
    args.links.params = Some(params.to_path_buf());
    Ok(args)
}

/// A parameter file no user has: in the temporary directory, named by PID and instance.
fn params_path(instance: u16) -> PathBuf {
    std::env::temp_dir().join(format!(
        "quadsitl-bench-{}-{instance}.toml",
        std::process::id()
    ))
}
