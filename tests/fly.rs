//! `quadsitl fly` in process, on plans built here: the verdict, the report's figures, the
//! return added to a plan that stops in the air, and repeatability.

mod common;

use clap::Parser;
use missions::{Altitude, Mission, MissionItem, Plan};
use quadsitl::cli::FlyArgs;
use quadsitl::fly::{self, report::Report};

#[derive(Parser)]
struct Args {
    #[command(flatten)]
    fly: FlyArgs,
}

fn args(extra: &[&str]) -> FlyArgs {
    let mut argv = vec!["fly", "plan.plan", "--in-process"];
    argv.extend(extra);
    Args::parse_from(argv).fly
}

/// A waypoint `north_m`, `east_m` from the default home, `up_m` above it.
fn wp(north_m: f64, east_m: f64, up_m: f64) -> MissionItem {
    common::flight::waypoint(&airframe::frames::DEFAULT_HOME, north_m, east_m, up_m)
}

/// Take off to 10 m, a 40 m square, then `last` (or nothing).
fn square(last: Option<MissionItem>) -> Plan {
    let mut items = vec![
        MissionItem::Takeoff {
            alt: Altitude::AboveHome(10.0),
            lat_lon_deg: None,
            yaw_deg: None,
        },
        wp(40.0, 0.0, 10.0),
        wp(40.0, 40.0, 10.0),
        wp(0.0, 40.0, 10.0),
        wp(0.0, 0.0, 10.0),
    ];
    items.extend(last);
    Plan {
        mission: Mission { items },
        ..Plan::default()
    }
}

fn fly(extra: &[&str], plan: Plan) -> Report {
    let report = fly::fly_plan(&args(extra), plan).expect("a report");
    eprintln!("{}", report.summary());
    report
}

#[test]
fn a_square_ending_in_a_return_completes_with_its_figures() {
    // Ideal sensors, so the figures are the flight's own, without the GPS's wander.
    let r = fly(
        &["--sensors", "ideal"],
        square(Some(MissionItem::ReturnToLaunch)),
    );
    assert!(r.completed, "{:?}", r.failure);
    assert!(!r.return_added);
    let seqs: Vec<u16> = r.items_reached.iter().map(|i| i.seq).collect();
    assert_eq!(seqs, [0, 1, 2, 3, 4, 5], "every item, in order");
    let path = r.path_error.expect("the path was judged");
    // The corners cut within NAV_ACC_RAD (0.41 m measured).
    assert!(path.max_m < 0.6 && path.rms_m < 0.2, "{path:?}");
    // 160 m of square, 10 m up and down; the return starts over home, so it lands there.
    assert!(
        (178.0..185.0).contains(&r.distance_flown_m),
        "{}",
        r.distance_flown_m
    );
    assert!(r.energy_used_wh > 0.5 && r.energy_used_wh < 10.0);
    let td = r.touchdown.expect("it landed");
    assert!(td.speed_mps < 1.0 && td.from_home_m < 0.3, "{td:?}");
    assert!(r.failsafes.is_empty());
    assert!(r.modes.iter().any(|m| m.text == "AUTO.MISSION"));
    assert!(r.modes.iter().any(|m| m.text == "AUTO.RTL"));
    assert!(r.sim_time_s < r.time_limit_s);
}

#[test]
fn a_plan_that_stops_in_the_air_is_ended_with_a_return_and_still_completes() {
    let r = fly(&[], square(None));
    assert!(r.completed, "{:?}", r.failure);
    assert!(r.return_added);
    assert_eq!(r.items, 6, "the added return is an item");
    // Default sensors: home and the landing both where the GPS says, each off by its wander.
    let td = r.touchdown.expect("it landed");
    assert!(td.from_home_m < 5.0, "{td:?}");
}

#[test]
fn the_same_seed_flies_the_same_report() {
    let plan = square(Some(MissionItem::ReturnToLaunch));
    let mut a = fly(&["--seed", "7"], plan.clone());
    let mut b = fly(&["--seed", "7"], plan.clone());
    a.wall_time_s = 0.0;
    b.wall_time_s = 0.0;
    assert_eq!(a, b, "bit for bit");
    let c = fly(&["--seed", "8"], plan);
    assert_ne!(a.distance_flown_m, c.distance_flown_m);
}

#[test]
fn a_lost_motor_is_no_completed_mission() {
    let r = fly(
        &["--fault", "motor1-off@30"],
        square(Some(MissionItem::ReturnToLaunch)),
    );
    assert!(!r.completed);
    let why = r.failure.clone().unwrap();
    assert!(why.contains("failsafe"), "{why}");
    assert!(
        r.failsafes.iter().any(|f| f.text.contains("motor")),
        "{:?}",
        r.failsafes
    );
    // It came down on three rotors, intact.
    let td = r.touchdown.expect("it landed");
    assert!(td.speed_mps < 3.0 && td.resting_tilt_deg < 60.0, "{td:?}");
}

#[test]
fn a_time_limit_too_short_ends_the_flight() {
    let r = fly(
        &["--time-limit", "20"],
        square(Some(MissionItem::ReturnToLaunch)),
    );
    assert!(!r.completed);
    assert!(r.failure.unwrap().contains("time limit"));
    assert!(r.sim_time_s <= 20.1);
}
