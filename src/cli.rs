//! The command line: one executable, `quadsitl`, with the subcommands of SPEC §2. Every value
//! is parsed and checked here, at the edge; a bad one is one line and exit code 2.

use std::path::PathBuf;
use std::str::FromStr;

use clap::{Args, Parser, Subcommand};
use sim_plant::environment::Gusts;
use sim_plant::sensors::SensorPreset;

use crate::init::InitOverrides;

/// quadsitl — a software-in-the-loop quadcopter: autopilot and 6-DOF plant over MAVLink HIL.
#[derive(Debug, Parser)]
#[command(name = "quadsitl", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Diagnostics shown: error | warn | info | debug | trace, or a filter in `RUST_LOG`'s
    /// syntax (`info,autopilot::hil=debug`); default `RUST_LOG`, else info. The SITL's
    /// children inherit it.
    #[arg(long, global = true, value_name = "FILTER")]
    pub log_level: Option<String>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole SITL (what `cargo run --release` runs): the plant and the autopilot as two
    /// processes spawned from this executable.
    Sitl(SitlArgs),
    /// N vehicles at once, each a `sitl` on its own instance, all streaming to the one GCS
    /// port (thinned to 10,000 messages a second in all); one Ctrl-C stops them all. Exit 0
    /// when stopped by Ctrl-C or SIGTERM with every vehicle alive, 1 when one died, 2 for bad
    /// input or a child that could not be started.
    Swarm(SwarmArgs),
    /// The physics plant alone, serving the HIL link (or `plant replay` for open-loop replay).
    Plant(PlantCommand),
    /// The autopilot alone: the HIL link to a plant, the GCS and API links to ground stations.
    Autopilot(AutopilotArgs),
    /// Real-time factor and CPU cost of a takeoff → hold → land flight: the two-process SITL
    /// at `--speed max` flown by a MAVLink client, and the same flight in process.
    Bench(BenchArgs),
    /// A mission flight with a verdict: start the SITL, upload a `.plan` or `QGC WPL 110`
    /// file, fly it, land; one JSON report on stdout, a summary on stderr; exit 0 when the
    /// mission completed and the vehicle landed intact, 1 when not, 2 for a bad file or
    /// argument, 3 when the SITL did not start.
    Fly(FlyArgs),
    /// A Monte Carlo campaign: N in-process trials of a scenario on dispersed plants, on all
    /// cores, written to `--out` (trials.jsonl, shard.json, summary.json, hist_*.png); exit 0
    /// when every trial passed, 1 when some failed, 2 for bad input. `montecarlo merge DIR…`
    /// joins the shards of one campaign.
    Montecarlo(MontecarloCommand),
    /// Mission, fence and rally files to and from a MAVLink vehicle: `validate FILE`,
    /// `upload FILE`, `download FILE`, `clear`; exit 0 done, 1 the vehicle refused, 2 bad
    /// file or argument, 3 no vehicle answered within the timeout.
    Mission(MissionCommand),
    /// PNG plots of a flight from a ULog or a `.tlog`: the 12 states, the 3-D path, each
    /// loop's setpoint against its response, the motors, the estimator's error against truth;
    /// beside each PNG the CSV of the series it drew. Exit 0 written, 2 bad file.
    Plot(PlotArgs),
    /// The control engineer's workbench: `trim`, `linearize`, `lqr`, `discretize` on the
    /// plant's own equations of motion; text, or `--json`. Exit 0 done, 2 bad input or no
    /// solution (one line saying why).
    Analyze(crate::analyze_cmd::AnalyzeCommand),
    /// Parameter identification from an identification flight's ULog (`--excite`): kT, kQ,
    /// Ixx, Iyy, Izz, the horizontal drag and the motor time constant, each with its 95 %
    /// interval, written as an airframe TOML. Exit 0 done, 2 bad input or no fit.
    Identify(crate::identify_cmd::IdentifyArgs),
    /// Test vectors for firmware: each control loop's inputs, state and outputs, step by
    /// step, from an in-process flight, as CSV with round-trip decimals and a JSON header
    /// (units, rates, parameters) in `--out`. Exit 0 written, 2 bad input.
    ExportVectors(crate::vectors_cmd::VectorArgs),
    /// The 3-D replay of flight logs in the browser: one page with play, pause, speed,
    /// scrub and jump to an event, each vehicle labelled with its system id; serves until
    /// Ctrl-C. Exit 0 stopped, 2 bad input (not a log, nothing to replay, port in use).
    View(ViewArgs),
}

/// Options of `quadsitl view`.
#[derive(Debug, Args, Clone)]
pub struct ViewArgs {
    /// The logs: ULogs (`--log`'s `.ulg`, or PX4's) or `.tlog`s, shown together.
    #[arg(required = true, value_name = "LOG")]
    pub logs: Vec<PathBuf>,
    /// The page's port.
    #[arg(long, default_value_t = crate::view::BASE_PORT)]
    pub port: u16,
    /// The address the page binds (127.0.0.1 unless opened to a network on purpose).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// The airframe drawn: quad-x | hexa-x | FILE; default the one the log names.
    #[arg(long)]
    pub airframe: Option<String>,
}

/// Options of `quadsitl plot`.
#[derive(Debug, Args, Clone)]
pub struct PlotArgs {
    /// The log: a ULog (`--log`'s `.ulg`, or PX4's) or a `.tlog`.
    pub log: PathBuf,
    /// Where the PNGs and CSVs go (created if missing); default `LOG_plots/` beside the log.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// `quadsitl mission` and its actions.
#[derive(Debug, Args, Clone)]
pub struct MissionCommand {
    #[command(subcommand)]
    pub action: MissionAction,
}

/// What `quadsitl mission` does.
#[derive(Debug, Subcommand, Clone)]
pub enum MissionAction {
    /// Reads and checks a `.plan` or `QGC WPL 110` file: its first error, or each warning,
    /// on a line saying where; exit 0 when it can be flown (warnings allowed), 2 when not.
    Validate {
        /// The plan file.
        file: PathBuf,
    },
    /// Uploads the file's fence, rally points and mission, in that order.
    Upload {
        /// The plan file.
        file: PathBuf,
        #[command(flatten)]
        link: VehicleLinkArgs,
    },
    /// Downloads mission, fence and rally points into FILE: `QGC WPL 110` when its name ends
    /// in `.waypoints` or `.txt` (the mission only), a `.plan` otherwise.
    Download {
        /// The file written.
        file: PathBuf,
        #[command(flatten)]
        link: VehicleLinkArgs,
    },
    /// Clears the vehicle's mission, fence and rally points.
    Clear {
        #[command(flatten)]
        link: VehicleLinkArgs,
    },
}

/// How `quadsitl mission` reaches a vehicle.
#[derive(Debug, Args, Clone)]
pub struct VehicleLinkArgs {
    /// `udpin:HOST:PORT` (listen there; the vehicle writes first), `udpout:HOST:PORT` (speak
    /// first to it), `tcp:HOST:PORT` (a TCP client), as pymavlink writes them; the default is
    /// this SITL's API port.
    #[arg(long, default_value = "udpin:0.0.0.0:14540")]
    pub connect: ConnectUrl,
    /// Seconds to wait for the vehicle, and for each transfer (0 < s ≤ 3600).
    #[arg(long, default_value_t = 10.0, value_parser = parse_timeout_s)]
    pub timeout: f64,
    /// The vehicle's system id, where several share the link; without it, the only
    /// vehicle heard.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=255))]
    pub target_system: Option<u8>,
}

/// A vehicle link as pymavlink writes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConnectUrl {
    /// Bind this address and answer whoever writes.
    UdpIn(std::net::SocketAddr),
    /// Bind an ephemeral port and speak first to this address.
    UdpOut(std::net::SocketAddr),
    /// A TCP client of this server.
    Tcp(std::net::SocketAddr),
}

impl FromStr for ConnectUrl {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (scheme, rest) = s.split_once(':').ok_or_else(|| {
            format!("{s:?}: expected udpin:HOST:PORT, udpout:HOST:PORT or tcp:HOST:PORT")
        })?;
        // pymavlink accepts `udpin://HOST:PORT` too.
        let rest = rest.strip_prefix("//").unwrap_or(rest);
        let addr = || {
            rest.parse::<std::net::SocketAddr>()
                .map_err(|_| format!("{s:?}: {rest:?} is not HOST:PORT (an IP address and a port)"))
        };
        match scheme {
            "udpin" => Ok(ConnectUrl::UdpIn(addr()?)),
            "udpout" => Ok(ConnectUrl::UdpOut(addr()?)),
            "tcp" => Ok(ConnectUrl::Tcp(addr()?)),
            _ => Err(format!(
                "{s:?}: unknown link {scheme:?} (udpin:HOST:PORT, udpout:HOST:PORT or tcp:HOST:PORT)"
            )),
        }
    }
}

fn parse_timeout_s(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 3600.0 => Ok(v),
        _ => Err(format!("{s:?}: expected seconds, 0 < s <= 3600")),
    }
}

/// Options of `quadsitl fly`.
#[derive(Debug, Args, Clone)]
pub struct FlyArgs {
    /// The plan: a QGroundControl `.plan` or a `QGC WPL 110` file.
    pub file: PathBuf,
    /// The whole vehicle and the plant in this process instead of two processes over MAVLink.
    #[arg(long)]
    pub in_process: bool,
    /// N × real time (N > 0), or `max`: lockstep as fast as the CPU allows (in process the
    /// flight always runs as fast as it can).
    #[arg(long, default_value = "max")]
    pub speed: Speed,
    /// Home LAT,LON,ALT (degrees, degrees, m AMSL); default: the plan's planned home.
    #[arg(long, allow_hyphen_values = true)]
    pub home: Option<Home>,
    /// quad-x | hexa-x | FILE: the plant's airframe and the autopilot's model of it.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// ideal | default | noisy.
    #[arg(long, default_value = "default")]
    pub sensors: SensorPreset,
    /// Mean wind N,E,D: the air's velocity in NED, m/s (toward).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    pub wind: Triple,
    /// Dryden turbulence: none | light | moderate | severe.
    #[arg(long, default_value = "none")]
    pub gusts: Gusts,
    /// A fault on the timeline, as on `sitl` (repeatable), e.g. motor1-off@20.
    #[arg(long = "fault", value_name = "SPEC", allow_hyphen_values = true)]
    pub faults: Vec<String>,
    /// Seed of every random source.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulated seconds the flight may take; default: what the plan needs at cruise speed,
    /// stretched by half, plus two minutes.
    #[arg(long = "time-limit", value_name = "S", value_parser = parse_time_limit)]
    pub time_limit_s: Option<f64>,
    /// Instance of the two-process SITL (its ports per SPEC §2).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=199))]
    pub instance: u16,
    /// Simulated second to arm at (or once the vehicle is ready, if later): a flight over
    /// two processes arms when its client hears that time, a little later at `--speed max`;
    /// an in-process flight given that time flies the same sensor noise.
    #[arg(long = "arm-at", value_name = "S", default_value_t = crate::fly::ARM_AT_S,
          value_parser = parse_arm_at)]
    pub arm_at_s: f64,
    /// Write the flight's ULog (and, over MAVLink, the links' `.tlog`s) into DIR, as
    /// `sitl --log` does.
    #[arg(long, value_name = "DIR")]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub controller: crate::lqr_gain::ControllerArgs,
    /// Serve the live 3-D view of the flight, with the plan's path, as `sitl --view` does:
    /// `--view` on port 8600+I, `--view=PORT` on PORT (two processes only).
    #[arg(long, value_name = "PORT", num_args = 0..=1, require_equals = true)]
    pub view: Option<Option<u16>>,
    /// The plant's airframe when it differs from the autopilot's model (`--airframe`):
    /// quad-x | hexa-x | FILE, e.g. a dispersed copy to identify or to test a model against.
    #[arg(long, value_name = "AIRFRAME")]
    pub plant_airframe: Option<String>,
    #[command(flatten)]
    pub excite: crate::excite_args::ExciteArgs,
}

/// `quadsitl montecarlo [merge]`.
#[derive(Debug, Args, Clone)]
#[command(args_conflicts_with_subcommands = true)]
pub struct MontecarloCommand {
    #[command(subcommand)]
    pub action: Option<MontecarloAction>,
    #[command(flatten)]
    pub run: MontecarloArgs,
}

/// What `quadsitl montecarlo` does besides running a campaign.
#[derive(Debug, Subcommand, Clone)]
pub enum MontecarloAction {
    /// Joins the shard directories of one campaign into the unsharded run's output; refuses
    /// (exit 2, naming it) a shard missing, twice, or of another campaign.
    Merge(MergeArgs),
}

/// Options of `quadsitl montecarlo merge`.
#[derive(Debug, Args, Clone)]
pub struct MergeArgs {
    /// The shards' directories.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where the merged campaign goes (default `montecarlo-<scenario>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Options of a `quadsitl montecarlo` campaign.
#[derive(Debug, Args, Clone)]
pub struct MontecarloArgs {
    /// N, the trials of the whole campaign (every shard gives the same N).
    #[arg(long)]
    pub trials: Option<u64>,
    /// hover | step | attitude-recovery | mission:FILE | motor-failure | gps-loss | wind.
    #[arg(long)]
    pub scenario: Option<String>,
    /// Simulated seconds per trial (the scenario's own length when absent).
    #[arg(long = "duration", value_name = "S")]
    pub duration_s: Option<f64>,
    /// What is dispersed: NAME=σ,… (mass, ixx, iyy, izz, kt, kq, tau_motor relative;
    /// gyro_bias rad/s, accel_bias m/s²) or `none`; default mass=0.15, ixx/iyy/izz=0.25,
    /// kt=0.2.
    #[arg(long, value_name = "NAME=σ,…")]
    pub disperse: Option<String>,
    /// ideal | default | noisy.
    #[arg(long, default_value = "default")]
    pub sensors: SensorPreset,
    /// Mean wind N,E,D: the air's velocity in NED, m/s (toward); default calm (`wind`:
    /// 0,5,0).
    #[arg(long, allow_hyphen_values = true)]
    pub wind: Option<Triple>,
    /// Dryden turbulence: none | light | moderate | severe (default none; `wind`: moderate).
    #[arg(long)]
    pub gusts: Option<Gusts>,
    /// A fault on every trial's timeline, as on `sitl` (repeatable); replaces the
    /// scenario's own (motor-failure: motor1-off@10, gps-loss: gps-off@25).
    #[arg(long = "fault", value_name = "SPEC", allow_hyphen_values = true)]
    pub faults: Vec<String>,
    /// quad-x | hexa-x | FILE: the autopilot's model, and the plant's before dispersion.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// The campaign seed every trial's seed derives from.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Fly shard i of n (0-based; trials k with k mod n = i); absent: the one the Slurm
    /// array or Kubernetes Indexed Job environment names, else the whole campaign.
    #[arg(long, value_name = "i/n")]
    pub shard: Option<String>,
    /// n, the shard count, for a Kubernetes Indexed Job (its completions), whose
    /// environment gives only the index.
    #[arg(long, value_name = "n")]
    pub shards: Option<u64>,
    /// The output directory (default `montecarlo-<scenario>`); with `--replay`, the
    /// campaign's.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Fly trial K of the campaign in `--out` again and print its outcome as JSON.
    #[arg(long, value_name = "K")]
    pub replay: Option<u64>,
    /// With `--replay`: write the trial's ULog into DIR.
    #[arg(long, value_name = "DIR")]
    pub log: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub controller: crate::lqr_gain::ControllerArgs,
}

/// Options of `quadsitl bench`.
#[derive(Debug, Args, Clone)]
pub struct BenchArgs {
    /// Flights of each kind; the figures reported are their medians.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub runs: u32,
    /// Instance of the two-process SITL (its ports per SPEC §2), away from a user's own.
    #[arg(long, default_value_t = 190, value_parser = clap::value_parser!(u16).range(0..=199))]
    pub instance: u16,
    /// Simulated seconds to hold in the air between takeoff and landing (0 < s ≤ 3600).
    #[arg(long, default_value_t = 30.0, value_parser = parse_hold_s)]
    pub hold_s: f64,
    /// The autopilot's `--stream-budget` for the flights (0: every default stream at its
    /// full rate per simulated second).
    #[arg(long, default_value_t = crate::gcs::budget::STREAM_MSGS_PER_WALL_S, value_parser = parse_budget)]
    pub stream_budget: f64,
    /// The airframe flown, by the plant and the autopilot alike: quad-x | hexa-x | FILE
    /// (e.g. one with `imu_count = 3`).
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// Also fly each two-process flight with `--log` (into a temporary directory), the two
    /// kinds alternately, and report what logging costs.
    #[arg(long)]
    pub log: bool,
    /// Also fly each two-process flight with the live view served (as `sitl --view` serves
    /// it) and a page's WebSocket connected, the two kinds alternately, and report what the
    /// view costs.
    #[arg(long, conflicts_with = "log")]
    pub view: bool,
    /// Instead of the flights: the Monte Carlo hover campaign (20 s trials started in the
    /// air, default sensors and dispersion, all cores), `--runs` times; wall time, CPU per
    /// simulated second and parallel efficiency.
    #[arg(long)]
    pub campaign: bool,
    /// Instead of the flights: N vehicles of `quadsitl swarm` at `--speed 1` (1 ≤ N ≤ 200):
    /// CPU per vehicle (every process counted, the launcher too), each frame's wall-clock
    /// lag, PSS memory per vehicle, messages a second on 14550.
    #[arg(long, value_name = "N", value_parser = parse_vehicle_count)]
    pub swarm: Option<u16>,
    /// With `--swarm`: wall seconds measured, after the warm-up (1 ≤ s ≤ 3600).
    #[arg(long, default_value_t = 60.0, value_parser = parse_hold_s)]
    pub window_s: f64,
    /// With `--swarm`: wall seconds between every vehicle being up and the window.
    #[arg(long, default_value_t = 10.0, value_parser = parse_hold_s)]
    pub warmup_s: f64,
    /// With `--campaign`: the campaign's trials.
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub trials: u64,
}

/// Options of `quadsitl swarm`: which instances, where their homes are, and `sitl`'s own
/// (its `--instance` excepted; a `--fault` may name one vehicle as `K:SPEC`).
#[derive(Debug, Args, Clone)]
pub struct SwarmArgs {
    /// N, the vehicles: instances 0..N−1 unless `--instances` says which (1 ≤ N ≤ 200, the
    /// instances SPEC §2 allows).
    #[arg(value_parser = parse_vehicle_count)]
    pub count: Option<u16>,
    /// The instances, A..=B inclusive, within 0..=199 (with N too, they must agree).
    #[arg(long, value_name = "A..=B")]
    pub instances: Option<InstanceRange>,
    /// Where the homes are around `--home` (the first vehicle's): `grid:SPACINGm` (rows
    /// north, columns east), `ring:SPACINGm` (neighbours SPACING apart), or `file:PATH`
    /// (one LAT,LON,ALT a line, one line per vehicle in instance order; `#` comments).
    #[arg(long, default_value = "grid:10m")]
    pub layout: crate::swarm::layout::Layout,
    /// When one vehicle dies, stop them all (otherwise the others fly on).
    #[arg(long)]
    pub all_or_nothing: bool,
    #[command(flatten)]
    pub sitl: SitlArgs,
}

/// Instances A..=B, inclusive, within SPEC §2's 0..=199.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InstanceRange {
    pub first: u16,
    pub last: u16,
}

impl InstanceRange {
    /// How many instances the range holds.
    pub fn len(&self) -> u16 {
        self.last - self.first + 1
    }

    /// Never true: a range holds at least one instance.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The instances in order.
    pub fn iter(&self) -> std::ops::RangeInclusive<u16> {
        self.first..=self.last
    }
}

impl std::fmt::Display for InstanceRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..={}", self.first, self.last)
    }
}

impl FromStr for InstanceRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s
            .split_once("..=")
            .ok_or_else(|| format!("{s:?}: expected A..=B (inclusive), e.g. 0..=19"))?;
        let bound = |t: &str| {
            t.trim()
                .parse::<u16>()
                .ok()
                .filter(|&i| i <= crate::ports::MAX_INSTANCE)
                .ok_or_else(|| {
                    format!(
                        "{s:?}: {t:?} is not an instance 0..={}",
                        crate::ports::MAX_INSTANCE
                    )
                })
        };
        let (first, last) = (bound(a)?, bound(b)?);
        if first > last {
            return Err(format!("{s:?}: the range is empty ({first} > {last})"));
        }
        Ok(InstanceRange { first, last })
    }
}

fn parse_vehicle_count(s: &str) -> Result<u16, String> {
    let max = crate::ports::MAX_INSTANCE + 1;
    match s.trim().parse::<u16>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(format!(
            "{s:?}: N is 1..={max} vehicles (SPEC §2's instances 0..={})",
            max - 1
        )),
    }
}

/// Options of `quadsitl sitl`: the plant's, and the autopilot's that are not the plant's too.
#[derive(Debug, Args, Clone)]
pub struct SitlArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub links: LinkArgs,
    /// Serve the live 3-D view: `--view` on port 8600+I, `--view=PORT` on PORT (the `=` is
    /// needed, so a file name after `--view` is never taken for a port). It binds `--bind`.
    #[arg(long, value_name = "PORT", num_args = 0..=1, require_equals = true)]
    pub view: Option<Option<u16>>,
    /// Show this vehicle on the live view another `sitl --view` serves on PORT (one page for
    /// several instances, each labelled with its system id).
    #[arg(long, value_name = "PORT", conflicts_with = "view")]
    pub view_join: Option<u16>,
    /// Where the autopilot's view telemetry goes: set by the launcher when it serves a view.
    #[arg(skip)]
    pub view_link: Option<std::net::SocketAddr>,
    /// The plant's airframe when it differs from the autopilot's model (`--airframe`):
    /// quad-x | hexa-x | FILE, e.g. a dispersed copy to identify or to test a model against.
    #[arg(long, value_name = "AIRFRAME")]
    pub plant_airframe: Option<String>,
}

/// Options of `quadsitl autopilot`.
#[derive(Debug, Args, Clone)]
pub struct AutopilotArgs {
    /// Instance 0..=199: system id I+1, HIL port 4560+I, API 14540+I (15000+I above 9),
    /// local ports 14580+I (API) and 18570+I (GCS).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=199))]
    pub instance: u16,
    /// The HIL link: `udp` (the plant on 127.0.0.1:4560+I), `udp:HOST:PORT`, or
    /// `tcp:HOST:PORT` (a TCP client, for PX4-compatible simulators).
    #[arg(long, default_value = "udp")]
    pub hil: HilTarget,
    /// The autopilot's model of the vehicle: quad-x | hexa-x | FILE.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    #[command(flatten)]
    pub links: LinkArgs,
    /// An extra telemetry output, for a view: the vehicle's streams (HEARTBEAT,
    /// SERVO_OUTPUT_RAW, STATUSTEXT, mission progress…) sent to HOST:PORT from a port of its own.
    #[arg(long, value_name = "HOST:PORT")]
    pub view_link: Option<std::net::SocketAddr>,
}

/// What the autopilot's GCS/API links and parameters are set up with (shared by `sitl`).
#[derive(Debug, Args, Clone)]
pub struct LinkArgs {
    /// Parameter file: read at start, written on every change (default
    /// `quadsitl-params-I.toml` in the working directory).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// A parameter for this run, NAME=VALUE (repeatable; not persisted).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub param_overrides: Vec<ParamOverride>,
    #[command(flatten)]
    pub controller: crate::lqr_gain::ControllerArgs,
    /// MAVLink 2 signing key, 64 hex digits: unsigned messages other than HEARTBEAT and
    /// RADIO_STATUS are then dropped.
    #[arg(long)]
    pub signing_key: Option<String>,
    /// Address the GCS and API ports bind (127.0.0.1 unless opened to a network on purpose).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// Where the GCS stream goes before a GCS writes back.
    #[arg(long, default_value = "127.0.0.1:14550")]
    pub gcs: std::net::SocketAddr,
    /// Default-stream messages per wall-clock second each GCS/API link may carry before the
    /// streams are thinned (as PX4's MAV_x_RATE); 0: no limit, every stream at its rate per
    /// simulated second whatever the speed.
    #[arg(long, default_value_t = crate::gcs::budget::STREAM_MSGS_PER_WALL_S, value_parser = parse_budget)]
    pub stream_budget: f64,
    /// The GCS link's own budget, in the same terms (default: `--stream-budget`);
    /// `quadsitl swarm` gives each vehicle its share of the one GCS port's.
    #[arg(long, value_parser = parse_budget)]
    pub gcs_stream_budget: Option<f64>,
    /// Write the flight's logs into DIR (created if missing): the autopilot's ULog (PX4's
    /// format and topics, with the plant's truth) and a `.tlog` of each GCS/API link, named
    /// by date, time and instance.
    #[arg(long, value_name = "DIR")]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub excite: crate::excite_args::ExciteArgs,
}

/// A `NAME=VALUE` parameter given on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamOverride {
    pub name: String,
    pub value: f64,
}

impl FromStr for ParamOverride {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("{s:?}: expected NAME=VALUE"))?;
        let value = value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{s:?}: {value:?} is not a finite number"))?;
        Ok(ParamOverride {
            name: name.trim().to_string(),
            value,
        })
    }
}

/// Where the autopilot's HIL link goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HilTarget {
    /// UDP to the plant's port; `None`: 127.0.0.1:4560+instance.
    Udp(Option<std::net::SocketAddr>),
    /// A TCP client to a simulator serving HIL.
    Tcp(std::net::SocketAddr),
}

impl FromStr for HilTarget {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let addr = |a: &str| {
            a.parse::<std::net::SocketAddr>()
                .map_err(|_| format!("{a:?} is not HOST:PORT (an IP address and a port)"))
        };
        match s.split_once(':') {
            None if s == "udp" => Ok(HilTarget::Udp(None)),
            Some(("udp", rest)) => Ok(HilTarget::Udp(Some(addr(rest)?))),
            Some(("tcp", rest)) => Ok(HilTarget::Tcp(addr(rest)?)),
            _ => Err(format!(
                "{s:?}: expected udp, udp:HOST:PORT or tcp:HOST:PORT"
            )),
        }
    }
}

/// `quadsitl plant [replay]`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct PlantCommand {
    #[command(subcommand)]
    pub action: Option<PlantAction>,
    #[command(flatten)]
    pub serve: PlantArgs,
}

/// `quadsitl plant replay`.
#[derive(Debug, Subcommand)]
pub enum PlantAction {
    /// Replay rotor-speed commands open loop through the dynamics and write the state.
    Replay(ReplayArgs),
}

/// Options of `quadsitl plant` (and, for now, `quadsitl sitl`).
#[derive(Debug, Args, Clone)]
pub struct PlantArgs {
    /// Instance 0..=199: HIL port 4560+I.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=199))]
    pub instance: u16,
    /// Serve the HIL link as a TCP server (what PX4 connects to) instead of UDP.
    #[arg(long)]
    pub tcp: bool,
    /// N × real time (N > 0), or `max`: lockstep as fast as the CPU allows.
    #[arg(long, default_value = "1")]
    pub speed: Speed,
    /// quad-x | hexa-x | FILE.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// ideal | default | noisy.
    #[arg(long, default_value = "default")]
    pub sensors: SensorPreset,
    /// Seed of every random source.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Home LAT,LON,ALT (degrees, degrees, m AMSL); the ground is at ALT.
    #[arg(
        long,
        default_value = "47.397742,8.545594,488",
        allow_hyphen_values = true
    )]
    pub home: Home,
    /// Mean wind N,E,D: the air's velocity in NED, m/s (toward).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    pub wind: Triple,
    /// Dryden turbulence: none | light | moderate | severe.
    #[arg(long, default_value = "none")]
    pub gusts: Gusts,
    /// HIL_SENSOR rate, Hz: 250 | 500 | 1000.
    #[arg(long, default_value_t = 250, value_parser = parse_rate)]
    pub rate: u32,
    /// Initial-state overrides, e.g. `pd=-10,phi=0.1` (starts in the air, rotors at hover).
    #[arg(long, default_value = "", allow_hyphen_values = true)]
    pub init: InitOverrides,
    /// Effects to switch off: battery, ground-effect, rotor-drag, density, ground-contact.
    #[arg(long, value_delimiter = ',', value_parser = parse_effect)]
    pub disable: Vec<Effect>,
    /// The charge the simulated pack never drains below, % (PX4 SITL's SIM_BAT_MIN_PCT;
    /// 0 lets a long flight reach the low-battery failsafes).
    #[arg(long, default_value_t = 50.0, value_parser = parse_percent)]
    pub battery_min: f64,
    /// Earth field at home: DECLINATION_DEG,INCLINATION_DEG,GAUSS.
    #[arg(long, default_value = "3.0,63.3,0.48", allow_hyphen_values = true)]
    pub mag_field: Triple,
    /// A fault on the timeline, KIND[K]-WHAT[:ARG]@T[..T2] in simulated seconds
    /// (repeatable), e.g. motor1-off@20, gps-jump:50,0@12..17, wind-gust:0,8,0@10..14.
    /// Checked against the airframe before anything starts.
    #[arg(long = "fault", value_name = "SPEC", allow_hyphen_values = true)]
    pub faults: Vec<String>,
    /// Frames a motor command waits on the ESC link before the motors see it (seed §10:
    /// one or two control periods of latency on real hardware).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=100))]
    pub esc_delay_frames: u32,
    /// Quantize motor commands to DShot's 2000 throttle steps (values 48–2047).
    #[arg(long)]
    pub dshot: bool,
}

impl PlantArgs {
    /// `quadsitl plant`'s options when none are given.
    pub fn defaults() -> PlantArgs {
        match Cli::try_parse_from(["quadsitl", "plant"]).map(|c| c.command) {
            Ok(Some(Command::Plant(PlantCommand { serve, .. }))) => serve,
            _ => unreachable!("`quadsitl plant` parses without options"),
        }
    }
}

/// Options of `quadsitl plant replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// quad-x | hexa-x | FILE.
    #[arg(long)]
    pub airframe: String,
    /// Input CSV: header `t,w1,…,wn`, rotor-speed commands in rad/s (physical order).
    #[arg(long)]
    pub inputs: PathBuf,
    /// RK4 step and output interval, s.
    #[arg(long)]
    pub dt: f64,
    /// Output CSV: `t,pn,pe,pd,u,v,w,phi,theta,psi,p,q,r,w1,…,wn`.
    #[arg(long)]
    pub out: PathBuf,
    /// Initial-state overrides, e.g. `pd=-20,phi=0.1`.
    #[arg(long, default_value = "", allow_hyphen_values = true)]
    pub init: InitOverrides,
    /// Ground altitude, m AMSL (also sets the air density).
    #[arg(long, default_value_t = 488.0, allow_hyphen_values = true)]
    pub home_alt: f64,
    /// The core model only: no ground, ground effect, rotor drag, density scaling or battery.
    #[arg(long)]
    pub core: bool,
}

/// Simulation pacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    Factor(f64),
    Max,
}

impl FromStr for Speed {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "max" {
            return Ok(Speed::Max);
        }
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(Speed::Factor(v)),
            _ => Err(format!("{s:?} is not a positive number or `max`")),
        }
    }
}

/// Three comma-separated finite numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triple(pub [f64; 3]);

impl FromStr for Triple {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(format!("{s:?}: expected three comma-separated numbers"));
        }
        let mut v = [0.0; 3];
        for (slot, p) in v.iter_mut().zip(&parts) {
            *slot = p
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{p:?} is not a finite number"))?;
        }
        Ok(Triple(v))
    }
}

/// A home position: latitude and longitude in degrees, altitude in m AMSL.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Home(pub airframe::frames::Geodetic);

impl FromStr for Home {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let Triple([lat, lon, alt]) = s.parse()?;
        Home::checked(lat, lon, alt)
    }
}

impl Home {
    /// Latitude and longitude in degrees and altitude in metres AMSL, each in its range.
    pub fn checked(lat: f64, lon: f64, alt: f64) -> Result<Home, String> {
        if !(-90.0..=90.0).contains(&lat) {
            return Err(format!("latitude {lat} is outside −90..90"));
        }
        if !(-180.0..=180.0).contains(&lon) {
            return Err(format!("longitude {lon} is outside −180..180"));
        }
        if !(-500.0..=10_000.0).contains(&alt) {
            return Err(format!("altitude {alt} m is outside −500..10000"));
        }
        Ok(Home(airframe::frames::Geodetic {
            lat_deg: lat,
            lon_deg: lon,
            alt_amsl_m: alt,
        }))
    }
}

/// An effect beyond the core model (named as on the command line).
#[allow(clippy::enum_variant_names)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effect {
    Battery,
    GroundEffect,
    RotorDrag,
    Density,
    GroundContact,
    RotationalDrag,
}

fn parse_effect(s: &str) -> Result<Effect, String> {
    Ok(match s.trim() {
        "battery" => Effect::Battery,
        "ground-effect" => Effect::GroundEffect,
        "rotor-drag" => Effect::RotorDrag,
        "density" => Effect::Density,
        "ground-contact" => Effect::GroundContact,
        "rotational-drag" => Effect::RotationalDrag,
        other => {
            return Err(format!(
                "{other:?} is not an effect (battery, ground-effect, rotor-drag, density, ground-contact, rotational-drag)"
            ));
        }
    })
}

fn parse_hold_s(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 3600.0 => Ok(v),
        _ => Err(format!(
            "{s:?}: the hold is a number of seconds in 0 < s ≤ 3600"
        )),
    }
}

/// Simulated seconds up to a day: above zero (`zero_allowed` false) or from zero.
fn parse_sim_seconds(s: &str, what: &str, zero_allowed: bool) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (v > 0.0 || (zero_allowed && v == 0.0)) && v <= 86_400.0 => Ok(v),
        _ => Err(format!(
            "{s:?}: the {what} is a number of simulated seconds in 0 {} s ≤ 86400",
            if zero_allowed { "≤" } else { "<" }
        )),
    }
}

fn parse_time_limit(s: &str) -> Result<f64, String> {
    parse_sim_seconds(s, "time limit", false)
}

fn parse_arm_at(s: &str) -> Result<f64, String> {
    parse_sim_seconds(s, "arming time", true)
}

fn parse_budget(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a message rate ≥ 0")),
    }
}

fn parse_percent(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=100.0).contains(&v) => Ok(v),
        _ => Err(format!("{s:?} is not a percentage 0..100")),
    }
}

fn parse_rate(s: &str) -> Result<u32, String> {
    match s {
        "250" => Ok(250),
        "500" => Ok(500),
        "1000" => Ok(1000),
        _ => Err(format!("{s:?}: the sensor rate is 250, 500 or 1000 Hz")),
    }
}

/// A built-in airframe or a file, warnings printed, or a refusal naming file, field and reason
/// (the caller maps it to one line and exit code 2 at the edge).
pub fn load_airframe(name_or_path: &str) -> Result<airframe::Airframe, airframe::AirframeError> {
    let loaded = airframe::resolve(name_or_path)?;
    for w in &loaded.warnings {
        eprintln!("quadsitl: warning: {w}");
    }
    Ok(loaded.airframe)
}

impl PlantArgs {
    /// The airframe's effects with `--disable` applied.
    pub fn effects(&self, base: airframe::Effects) -> airframe::Effects {
        let mut e = base;
        for d in &self.disable {
            match d {
                Effect::Battery => e.battery = false,
                Effect::GroundEffect => e.ground_effect = false,
                Effect::RotorDrag => e.rotor_drag = false,
                Effect::Density => e.density_scaling = false,
                Effect::GroundContact => e.ground_contact = false,
                Effect::RotationalDrag => e.rotational_drag = false,
            }
        }
        e
    }
}

/// Refuse: one line on stderr and exit code 2 (clap's own errors exit 2 too).
pub fn fail(message: impl std::fmt::Display) -> ! {
    eprintln!("quadsitl: error: {message}");
    std::process::exit(2)
}

#[cfg(test)]
mod tests {
    use super::load_airframe;

    #[test]
    fn an_airframe_that_cannot_be_loaded_is_an_error_naming_it() {
        let path = "/nonexistent/quadsitl-airframe.toml";
        let e = load_airframe(path).expect_err("no such file").to_string();
        assert!(
            e.contains(path) && e.contains("no such built-in airframe or file"),
            "{e}"
        );
        let hexa = load_airframe("hexa-x").expect("built in");
        assert_eq!(hexa.rotors.len(), 6);
    }
}
