//! `quadsitl fly --in-process`: the whole vehicle and the plant in this process
//! ([`Sim::with_plant`]), the plan handed to the vehicle as the mission protocol would, the
//! truth read from the plant every frame.

use std::time::Instant;

use autopilot::commander::{Command, CommandResult};
use autopilot::navigator::NavEvent;
use autopilot::status::MissionState;
use sim_plant::Plant;

use super::Flight;
use super::report::{Recorder, Report, ReportHead, TruthSample};
use crate::flight_log::files::{self, LogFiles};
use crate::flight_log::{FlightLog, LogStart};
use crate::sim::Sim;

/// Flies `flight` on `plant` (built from the command line, at home on the ground).
pub fn fly(flight: &Flight, plant: Plant, frame_period_us: u64) -> Report {
    let start = Instant::now();
    let mut sim = Sim::with_plant(
        plant,
        &flight.autopilot_airframe,
        flight.params.clone(),
        frame_period_us,
    );
    if let Some(gain) = &flight.lqr_gain {
        sim.fly_lqr(gain.clone());
    }
    let mut rec = Recorder::new(flight.planned.clone(), flight.params.navigator.nav_acc_rad);
    let vehicle = sim
        .vehicle_mut()
        .expect("with_plant flies the whole vehicle");
    vehicle.set_excitation(flight.excite.excitation());
    // As `fly` uploads them over MAVLink: the fence first (the mission is judged against
    // it), then the rally points, then the mission.
    if !flight.plan.fence.is_empty() {
        if let Err(e) = vehicle.check_fence(&flight.plan.fence) {
            return refused(flight, start, format!("the vehicle refused the fence: {e}"));
        }
        vehicle.set_fence(flight.plan.fence.clone());
    }
    vehicle.set_rally(flight.plan.rally.clone());
    vehicle.set_mission(flight.plan.mission.clone());
    let mut log = match &flight.log {
        Some(dir) => match open_log(dir, flight, &sim) {
            Ok(log) => Some(log),
            Err(e) => return refused(flight, start, e),
        },
        None => None,
    };
    let mut phase = Phase::WaitReady;
    let mut last_touchdown = None;
    let stopped = loop {
        // The plant's own touchdown is exact and looked at every frame; the rest at 50 Hz,
        // the rate the two-process flight hears the truth at.
        for _ in 0..FRAMES_PER_LOOK {
            match &mut log {
                Some(log) => sim.step_with(log),
                None => sim.step(),
            }
            let td = sim.plant_mut().last_touchdown();
            if td != last_touchdown {
                last_touchdown = td;
                if let Some(td) = td {
                    rec.plant_touchdown(td.time_us as f64 * 1e-6, td.vel_ned_mps.z);
                }
            }
        }
        let t_s = sim.time_s();
        // The state and the pack alone: `Sim::truth` would also evaluate the forces and the
        // geodetic position, which the report does not use.
        let state = sim.true_state();
        let sample = TruthSample {
            t_s,
            pos_ned_m: state.pos_ned_m,
            vel_ned_mps: state.vel_ned_mps(),
            tilt_deg: crate::fly::tilt_deg(&state.attitude()),
        };
        rec.truth(sample);
        let battery = sim.true_battery();
        rec.power(t_s, battery.voltage_v, battery.current_a);
        let v = sim.vehicle_mut().expect("the whole vehicle");
        for n in v.take_notices() {
            if let Some(log) = &mut log {
                log.notice(micros(t_s), &n);
            }
            rec.message(t_s, &n.text);
        }
        let events = v.take_nav_events();
        if let Some(log) = &mut log {
            log.nav_events(micros(t_s), &events, &v.mission_status());
        }
        for e in events {
            if let NavEvent::ItemReached(seq) = e {
                rec.item_reached(seq, t_s);
            }
        }
        // Complete once its last item is done (a closing return hands over to RTL mode),
        // as MISSION_CURRENT says it to a ground station.
        if v.mission_status().state == MissionState::Complete {
            rec.mission_done();
        }
        rec.mode(t_s, v.mode().name());
        rec.armed(t_s, v.armed());
        let now_us = (t_s * 1e6) as u64;
        match phase {
            Phase::WaitReady if t_s >= flight.arm_at_s && v.status().health.prearm => {
                phase = Phase::Arm
            }
            Phase::WaitReady => {}
            Phase::Arm => match v.command(Command::Arm { force: false }, now_us) {
                CommandResult::Accepted => phase = Phase::Start,
                CommandResult::TemporarilyRejected(_) => {}
                other => break Some(format!("arming was refused: {other:?}")),
            },
            Phase::Start => match v.command(Command::MissionStart { first: None }, now_us) {
                CommandResult::Accepted => phase = Phase::Flying,
                CommandResult::TemporarilyRejected(_) => {}
                other => break Some(format!("the mission start was refused: {other:?}")),
            },
            _ => {}
        }
        if rec.finished() {
            break None;
        }
        if t_s > flight.time_limit_s {
            break Some(format!(
                "the time limit of {:.0} simulated s passed",
                flight.time_limit_s
            ));
        }
    };
    if let Some(log) = log {
        let path = log.path().display().to_string();
        if let Err(e) = log.close() {
            return rec.report(head(flight, start), Some(format!("the log {path}: {e}")));
        }
    }
    rec.report(head(flight, start), stopped)
}

fn micros(t_s: f64) -> u64 {
    (t_s * 1e6).round() as u64
}

/// `--log DIR`'s ULog for this flight (no ground-station links in process: no `.tlog`).
fn open_log(dir: &std::path::Path, flight: &Flight, sim: &Sim) -> Result<FlightLog, String> {
    let unix_s = files::unix_now_s();
    let file = LogFiles::create_in(dir, flight.instance, unix_s)?.ulog;
    let store = autopilot::params::ParamStore::new(flight.params.clone());
    let mut log = FlightLog::create(
        &file,
        &LogStart {
            system_id: crate::ports::system_id(flight.instance),
            airframe_name: &flight.autopilot_airframe.name,
            rotor_count: flight.autopilot_airframe.rotors.len(),
            params: &store,
            unix_us: unix_s * 1_000_000,
            start_us: (sim.time_s() * 1e6) as u64,
        },
    )?;
    if flight.excite.excite.is_some() {
        log.log_for_identification();
    }
    Ok(log)
}

fn head(flight: &Flight, start: Instant) -> ReportHead {
    ReportHead {
        file: flight.file.clone(),
        path: "in-process",
        seed: flight.seed,
        return_added: flight.return_added,
        items: flight.plan.mission.items.len(),
        time_limit_s: flight.time_limit_s,
        wall_time_s: start.elapsed().as_secs_f64(),
    }
}

/// The report of a flight the vehicle refused before it began.
fn refused(flight: &Flight, start: Instant, why: String) -> Report {
    Recorder::new(flight.planned.clone(), flight.params.navigator.nav_acc_rad)
        .report(head(flight, start), Some(why))
}

/// Frames between looks at the flight: 50 Hz at 250 Hz frames.
const FRAMES_PER_LOOK: usize = 5;

/// Where the flight is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    WaitReady,
    Arm,
    Start,
    Flying,
}
