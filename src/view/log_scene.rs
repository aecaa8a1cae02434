//! A flight log (ULog or tlog, read as uORB topics) as the replay page's track and events:
//! the plant's truth where the log has it (a `--log` ULog does), the estimate otherwise,
//! positions from home, at most [`SAMPLE_RATE_HZ`] samples a second.

use airframe::frames::Geodetic;
use autopilot::commander::Mode;
use nalgebra::Vector3;
use viewer::{Event, EventKind, Mission, Sample, Track};
use workbench::plot::flight::{Column, Topics};

use crate::flight_log::topics::nav_state;

/// What the page animates: plenty for the eye, a small page for a long flight.
pub const SAMPLE_RATE_HZ: f64 = 25.0;

/// A column read at increasing times: the latest value at or before each.
struct Cursor {
    column: Column,
    next: usize,
}

impl Cursor {
    fn new(column: Column) -> Cursor {
        Cursor { column, next: 0 }
    }

    fn at(&mut self, t_s: f64) -> Option<f64> {
        while self.next < self.column.t_s.len() && self.column.t_s[self.next] <= t_s {
            self.next += 1;
        }
        self.next.checked_sub(1).map(|i| self.column.values[i])
    }
}

/// Columns `fields` of the first of `topics` that has them all.
fn first_of<const N: usize>(
    log: &dyn Topics,
    topics: &[&str],
    fields: [&str; N],
) -> Option<[Column; N]> {
    topics.iter().find_map(|topic| {
        let cols: Vec<Column> = fields
            .iter()
            .map(|f| log.column(topic, f))
            .collect::<Option<_>>()?;
        cols.try_into().ok()
    })
}

fn mode_name(state: f64) -> String {
    Mode::ALL
        .into_iter()
        .find(|&m| f64::from(nav_state(m)) == state)
        .map_or_else(String::new, |m| m.name().to_string())
}

/// The log's flight (positions and attitudes; the mode, arming and failsafe changes and
/// the mission items reached as events) as vehicle `system_id` flying with rotors on
/// `channels` (the page's rotor order), with its mission, and its events; None when it has
/// no position and attitude.
pub fn track(
    log: &dyn Topics,
    vehicle: viewer::VehicleModel,
    channels: &[usize],
) -> Option<(Track, Vec<Event>)> {
    let system_id = vehicle.system_id;
    let [pn, pe, pd] = first_of(
        log,
        &[
            "vehicle_local_position_groundtruth",
            "vehicle_local_position",
        ],
        ["x", "y", "z"],
    )?;
    let [qw, qx, qy, qz] = first_of(
        log,
        &["vehicle_attitude_groundtruth", "vehicle_attitude"],
        ["q[0]", "q[1]", "q[2]", "q[3]"],
    )?;
    let home = first_of(log, &["home_position"], ["x", "y", "z"])
        .and_then(|[x, y, z]| {
            Some(Vector3::new(
                *x.values.first()?,
                *y.values.first()?,
                *z.values.first()?,
            ))
        })
        .unwrap_or_else(Vector3::zeros);
    let mut attitude = [qw, qx, qy, qz].map(Cursor::new);
    let column = |topic: &str, field: &str| log.column(topic, field).map(Cursor::new);
    let mut motors: Vec<Option<Cursor>> = channels
        .iter()
        .map(|c| column("actuator_motors", &format!("control[{c}]")))
        .collect();
    let mut rpm: Vec<Option<Cursor>> = channels
        .iter()
        .map(|c| column("esc_status", &format!("esc[{c}].esc_rpm")))
        .collect();
    let mut nav = column("vehicle_status", "nav_state");
    let mut arming = column("vehicle_status", "arming_state");
    let mut failsafe = column("vehicle_status", "failsafe");

    let mut samples = Vec::new();
    let mut events = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    // The mode, arming and failsafe the events have told so far.
    let mut said: (String, bool, bool) = (String::new(), false, false);
    let (pn, pe, pd) = (&pn, &pe, &pd);
    for i in 0..pn.t_s.len().min(pe.values.len()).min(pd.values.len()) {
        let t_s = pn.t_s[i];
        if t_s < last_t + 1.0 / SAMPLE_RATE_HZ && i + 1 != pn.t_s.len() {
            continue;
        }
        let q = attitude.each_mut().map(|c| c.at(t_s));
        let (Some(w), Some(x), Some(y), Some(z)) = (q[0], q[1], q[2], q[3]) else {
            continue;
        };
        let position = Vector3::new(pn.values[i], pe.values[i], pd.values[i]) - home;
        if !(position.iter().all(|v| v.is_finite()) && [w, x, y, z].iter().all(|v| v.is_finite())) {
            continue;
        }
        last_t = t_s;
        let mode = nav
            .as_mut()
            .and_then(|c| c.at(t_s))
            .map(mode_name)
            .unwrap_or_default();
        let armed = arming.as_mut().and_then(|c| c.at(t_s)) == Some(2.0);
        let fs = failsafe
            .as_mut()
            .and_then(|c| c.at(t_s))
            .is_some_and(|v| v != 0.0);
        let motor_u: Vec<f64> = motors
            .iter_mut()
            .map(|c| {
                c.as_mut()
                    .and_then(|c| c.at(t_s))
                    .filter(|u| u.is_finite())
                    .unwrap_or(0.0)
            })
            .collect();
        let rotor_failed = rpm
            .iter_mut()
            .map(|c| armed && c.as_mut().and_then(|c| c.at(t_s)) == Some(0.0))
            .collect();
        let mut event = |kind, text: String| {
            events.push(Event {
                t_s,
                system_id,
                kind,
                text,
            })
        };
        if mode != said.0 && !mode.is_empty() {
            event(EventKind::Mode, format!("mode {mode}"));
        }
        if armed != said.1 && i > 0 {
            event(
                EventKind::Arming,
                if armed { "armed" } else { "disarmed" }.into(),
            );
        }
        if fs && !said.2 {
            event(EventKind::Failsafe, "failsafe".into());
        }
        said = (mode.clone(), armed, fs);
        samples.push(Sample {
            t_s,
            system_id,
            position_ned_m: position.into(),
            attitude: [w, x, y, z],
            motors: motor_u,
            rotor_failed,
            mode,
            armed,
            failsafe: fs,
        });
    }
    if samples.is_empty() {
        return None;
    }
    // Each item reached, as PX4's `mission_result` logs it.
    if let Some(reached) = log.column("mission_result", "seq_reached") {
        for (&t_s, &seq) in reached.t_s.iter().zip(&reached.values) {
            if seq >= 0.0 {
                events.push(Event {
                    t_s,
                    system_id,
                    kind: EventKind::ItemReached,
                    text: format!("mission item {} reached", seq as u32),
                });
            }
        }
    }
    let mission = Mission {
        waypoints_ned_m: waypoints(log, &home),
        ..Mission::default()
    };
    Some((
        Track {
            vehicle,
            samples,
            mission,
        },
        events,
    ))
}

/// The mission's items as the navigator logged them (`navigator_mission_item`, PX4's topic
/// holding each item's position), from home, where the log says where its local frame's
/// origin is.
fn waypoints(log: &dyn Topics, home: &Vector3<f64>) -> Vec<[f64; 3]> {
    let origin = first_of(
        log,
        &["vehicle_local_position"],
        ["ref_lat", "ref_lon", "ref_alt"],
    )
    .and_then(|[a, b, c]| {
        // The estimator has no origin until its first fix: the first one it had.
        let i = a.values.iter().position(|v| v.is_finite())?;
        Some(Geodetic {
            lat_deg: a.values[i],
            lon_deg: *b.values.get(i)?,
            alt_amsl_m: *c.values.get(i)?,
        })
    });
    let (Some(origin), Some([lat, lon, alt])) = (
        origin,
        first_of(
            log,
            &["navigator_mission_item"],
            ["latitude", "longitude", "altitude"],
        ),
    ) else {
        return Vec::new();
    };
    let mut points: Vec<[f64; 3]> = Vec::new();
    for i in 0..lat.values.len().min(lon.values.len()).min(alt.values.len()) {
        let p = Geodetic {
            lat_deg: lat.values[i],
            lon_deg: lon.values[i],
            alt_amsl_m: alt.values[i],
        };
        let ned: [f64; 3] = (origin.ned_to(&p) - home).into();
        if ned.iter().all(|v| v.is_finite()) && points.last() != Some(&ned) {
            points.push(ned);
        }
    }
    points
}
