//! `quadsitl fly FILE`: a mission flight with a verdict, for a user's CI. The plan is read
//! and checked, the SITL started (both processes, or the whole vehicle in this process with
//! `--in-process`), the plan uploaded and flown until the vehicle has landed and disarmed or
//! the simulated time limit passes. One JSON report goes to stdout, a summary to stderr.
//!
//! Exit codes: 0 the mission completed and the vehicle landed intact; 1 it did not (refused,
//! failsafe, time limit, crash); 2 bad file or arguments; 3 the SITL did not start.

pub mod in_process;
pub mod path;
pub mod report;
mod two_process;

use airframe::Airframe;
use airframe::frames::Geodetic;
use autopilot::params::VehicleParams;
use missions::{Altitude, GlobalPosition, MissionItem, Plan};
use nalgebra::UnitQuaternion;

use crate::cli::{FlyArgs, Home, PlantArgs};
use path::PlannedPoint;
use report::Report;

/// Exit codes a script can branch on.
pub const EXIT_COMPLETED: i32 = 0;
pub const EXIT_NOT_COMPLETED: i32 = 1;
pub const EXIT_BAD_INPUT: i32 = 2;
pub const EXIT_NO_SITL: i32 = 3;

/// Both flights arm at this simulated time by default (or once the vehicle is ready, if
/// later), so a seed flies the same sensor noise in process and over MAVLink, s.
pub const ARM_AT_S: f64 = 5.0;

/// Everything a flight needs, from the command line and the plan.
#[derive(Debug, Clone)]
pub struct Flight {
    pub file: String,
    pub plan: Plan,
    pub return_added: bool,
    pub home: Geodetic,
    pub autopilot_airframe: Airframe,
    pub params: VehicleParams,
    pub planned: Vec<PlannedPoint>,
    pub seed: u64,
    pub time_limit_s: f64,
    /// `--arm-at S`.
    pub arm_at_s: f64,
    /// `--log DIR`.
    pub log: Option<std::path::PathBuf>,
    pub instance: u16,
    /// `--controller` and `--lqr-gain`, and the gain they give (checked).
    pub controller: crate::lqr_gain::ControllerArgs,
    pub lqr_gain: Option<autopilot::control::LqrGain>,
    /// `--excite`: the identification manoeuvre flown on top of the mission's holds.
    pub excite: crate::excite_args::ExciteArgs,
}

/// The thrust axis's angle from vertical, deg.
pub fn tilt_deg(attitude: &UnitQuaternion<f64>) -> f64 {
    let z = attitude * nalgebra::Vector3::z();
    z.z.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Where the flight starts: `--home`, else the plan's planned home, else the default home.
fn home_of(args: &FlyArgs, plan: &Plan) -> Geodetic {
    if let Some(Home(h)) = args.home {
        return h;
    }
    match plan.planned_home {
        Some(GlobalPosition {
            lat_deg,
            lon_deg,
            alt,
        }) => Geodetic {
            lat_deg,
            lon_deg,
            alt_amsl_m: match alt {
                Altitude::Amsl(a) => a,
                // A home "above home" says nothing of the ground: the default's altitude.
                Altitude::AboveHome(_) => airframe::frames::DEFAULT_HOME.alt_amsl_m,
            },
        },
        None => airframe::frames::DEFAULT_HOME,
    }
}

/// The flight `args` and `plan` describe, or why not (a bad-input error).
pub fn prepare(args: &FlyArgs, mut plan: Plan) -> Result<Flight, String> {
    let autopilot_airframe =
        crate::cli::load_airframe(&args.airframe).map_err(|e| e.to_string())?;
    let params = VehicleParams::for_airframe(&autopilot_airframe).map_err(|e| e.to_string())?;
    if plan.mission.items.is_empty() {
        return Err(format!("{}: the mission has no items", args.file.display()));
    }
    let return_added = !path::ends_in_landing(&plan.mission);
    if return_added {
        plan.mission.items.push(MissionItem::ReturnToLaunch);
    }
    let home = home_of(args, &plan);
    let planned = path::planned_points(&plan.mission, &home);
    let needed_s = path::time_needed_s(&plan.mission, &home, &params.navigator);
    let lqr_gain = args.controller.gain(
        &autopilot_airframe,
        Some(f64::from(crate::cli::PlantArgs::defaults().rate)),
    )?;
    Ok(Flight {
        file: args.file.display().to_string(),
        plan,
        return_added,
        home,
        autopilot_airframe,
        params,
        planned,
        seed: args.seed,
        time_limit_s: args.time_limit_s.unwrap_or(needed_s),
        arm_at_s: args.arm_at_s,
        log: args.log.clone(),
        instance: args.instance,
        controller: args.controller.clone(),
        lqr_gain,
        excite: args.excite.clone(),
    })
}

/// The plant's command line for a flight: `plant`'s defaults, with the flight's options.
pub fn plant_args(args: &FlyArgs, home: Geodetic) -> PlantArgs {
    let mut p = PlantArgs::defaults();
    p.instance = args.instance;
    p.speed = args.speed;
    p.airframe = args
        .plant_airframe
        .as_ref()
        .unwrap_or(&args.airframe)
        .clone();
    p.sensors = args.sensors;
    p.seed = args.seed;
    p.home = Home(home);
    p.wind = args.wind;
    p.gusts = args.gusts;
    p.faults = args.faults.clone();
    // A mission flight drains the pack as it flies: the low-battery failsafes are part of
    // the verdict.
    p.battery_min = 0.0;
    p
}

/// The live view of the flight on `port` (default 8600+I), the plan drawn.
fn start_view(flight: &Flight, port: Option<u16>) -> Result<crate::view::live::LiveView, String> {
    let port = port.unwrap_or(crate::view::BASE_PORT + flight.instance);
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
    let view = crate::view::live::LiveView::start(
        addr,
        flight.instance,
        &flight.autopilot_airframe,
        flight.home,
    )?;
    let plan = &flight.plan;
    view.set_mission(crate::view::plan::drawn(
        &plan.mission,
        &plan.fence,
        &plan.rally,
        &flight.home,
    ));
    tracing::info!(target: "quadsitl", "view: {}", view.url());
    Ok(view)
}

/// The plan in `path`, checked (its warnings printed), or the located error.
fn load_plan(path: &std::path::Path) -> Result<Plan, String> {
    let (plan, warnings) = missions::read_file(path).map_err(|e| e.to_string())?;
    for w in warnings {
        eprintln!("quadsitl fly: warning: {w}");
    }
    Ok(plan)
}

/// Flies `plan` as `args` say: the report, or the exit code and why there is none.
pub fn fly_plan(args: &FlyArgs, plan: Plan) -> Result<Report, (i32, String)> {
    let flight = prepare(args, plan).map_err(|e| (EXIT_BAD_INPUT, e))?;
    let plant_args = plant_args(args, flight.home);
    if args.in_process {
        if args.view.is_some() {
            return Err((
                EXIT_BAD_INPUT,
                "--view shows the two-process flight: leave out --in-process".into(),
            ));
        }
        let (plant, opts) =
            crate::plant_cmd::build(&plant_args).map_err(|e| (EXIT_BAD_INPUT, e))?;
        return Ok(in_process::fly(&flight, plant, opts.frame_period_us));
    }
    // The view first: a port in use is refused before anything starts.
    let view = match args.view {
        Some(port) => Some(start_view(&flight, port).map_err(|e| (EXIT_BAD_INPUT, e))?),
        None => None,
    };
    let view_link = view.as_ref().map(crate::view::live::LiveView::link_addr);
    two_process::fly(&flight, plant_args, view_link).map_err(|f| match f {
        two_process::Failed::NoSitl(e) => (EXIT_NO_SITL, format!("the SITL did not start: {e}")),
        two_process::Failed::Flight(e) => (EXIT_NOT_COMPLETED, e),
    })
}

/// Runs `quadsitl fly`; returns the exit code.
pub fn run(args: &FlyArgs) -> i32 {
    let report = match load_plan(&args.file).map_err(|e| (EXIT_BAD_INPUT, e)) {
        Ok(plan) => fly_plan(args, plan),
        Err(e) => Err(e),
    };
    let report = match report {
        Ok(r) => r,
        Err((code, e)) => {
            eprintln!("quadsitl fly: {e}");
            return code;
        }
    };
    match serde_json::to_string_pretty(&report) {
        Ok(json) => println!("{json}"),
        Err(e) => {
            eprintln!("quadsitl fly: cannot write the report: {e}");
            return EXIT_NOT_COMPLETED;
        }
    }
    eprintln!("{}", report.summary());
    if report.completed {
        EXIT_COMPLETED
    } else {
        EXIT_NOT_COMPLETED
    }
}
