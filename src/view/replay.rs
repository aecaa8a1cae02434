//! `quadsitl view LOG… [--port P]`: the replay page of one or more logs (ULog or tlog, told
//! by their first bytes), each vehicle labelled with its system id; serves until Ctrl-C.
//! Exit codes: 0 stopped by SIGINT/SIGTERM, 2 bad input (a file that is not a log, a log
//! with nothing to replay, a port in use), one line naming it.

use std::net::SocketAddr;
use std::path::Path;
use std::time::Duration;

use flightlog::ulog::{Level, Value};
use viewer::{Content, Event, EventKind, Scene, ViewServer};
use workbench::plot::flight::Topics;

use crate::cli::ViewArgs;
use crate::plot_cmd::tlog_topics::TlogTopics;
use crate::plot_cmd::ulog_topics::UlogTopics;

/// One log read for the page.
struct Replayed {
    topics: Box<dyn Topics>,
    /// The airframe the log names (a ULog's `ver_hw_subtype`).
    airframe: Option<String>,
    system_id: Option<u8>,
    texts: Vec<Event>,
}

/// Runs the command; returns the exit code.
pub fn run(args: &ViewArgs) -> i32 {
    let scene = match scene_of(args) {
        Ok(s) => s,
        Err(e) => return refuse(e),
    };
    if let Err(e) = crate::signals::install() {
        return refuse(format!("cannot handle SIGINT/SIGTERM: {e}"));
    }
    let vehicles = scene.tracks.len();
    let addr = SocketAddr::new(args.bind, args.port);
    let server = match ViewServer::start(addr, Content::Replay(scene)) {
        Ok(s) => s,
        Err(e) => return refuse(e.to_string()),
    };
    tracing::info!(
        target: "quadsitl",
        "view: {} (replaying {} log{}, {vehicles} vehicle{}); Ctrl-C stops",
        server.url(),
        args.logs.len(),
        if args.logs.len() == 1 { "" } else { "s" },
        if vehicles == 1 { "" } else { "s" }
    );
    while crate::signals::requested().is_none() {
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(server);
    0
}

/// Every log's track (with its mission) and events; system ids made distinct (a second log of the
/// same vehicle gets the next free id, said on stderr).
fn scene_of(args: &ViewArgs) -> Result<Scene, String> {
    let mut scene = Scene::default();
    let mut taken = Vec::new();
    for (k, path) in args.logs.iter().enumerate() {
        let log = read(path)?;
        let airframe_name = args
            .airframe
            .clone()
            .or(log.airframe.clone())
            .unwrap_or_else(|| "quad-x".into());
        let airframe = airframe::resolve(&airframe_name)
            .or_else(|_| airframe::resolve("quad-x"))
            .map_err(|e| format!("{}: {e}", path.display()))?
            .airframe;
        let wanted = log.system_id.unwrap_or((k + 1) as u8);
        let system_id = (0..=255u8)
            .map(|d| wanted.wrapping_add(d))
            .find(|id| *id != 0 && !taken.contains(id))
            .ok_or_else(|| "too many logs".to_string())?;
        if system_id != wanted {
            eprintln!(
                "quadsitl view: {}: system id {wanted} is shown as {system_id} (another log has it)",
                path.display()
            );
        }
        taken.push(system_id);
        let model = super::vehicle_model(system_id, &airframe);
        let channels = super::rotor_channels(&airframe);
        let (track, events) = super::log_scene::track(log.topics.as_ref(), model, &channels)
            .ok_or_else(|| {
                format!(
                    "{}: no vehicle position and attitude in it, nothing to replay",
                    path.display()
                )
            })?;
        scene.tracks.push(track);
        scene.events.extend(events);
        scene.events.extend(log.texts.into_iter().map(|mut e| {
            e.system_id = system_id;
            e
        }));
    }
    scene.events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(scene)
}

fn read(path: &Path) -> Result<Replayed, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let named = |e: String| format!("{}: {e}", path.display());
    if bytes.starts_with(b"ULog") {
        let topics = UlogTopics::parse(&bytes).map_err(named)?;
        let log = topics.log();
        let airframe = match log.info.get("ver_hw_subtype") {
            Some(Value::Str(s)) => Some(s.clone()),
            _ => None,
        };
        let system_id = topics
            .column("vehicle_status", "system_id")
            .and_then(|c| c.values.first().copied())
            .filter(|v| (1.0..=255.0).contains(v))
            .map(|v| v as u8);
        // What a pilot is told (the STATUSTEXTs; not the debug strings).
        let texts = log
            .logged
            .iter()
            .filter(|l| l.level.is_some_and(|v| v <= Level::Info))
            .map(|l| Event {
                t_s: l.timestamp_us.saturating_sub(log.start_us) as f64 * 1e-6,
                system_id: 0,
                kind: if l.text.contains("fault") || l.text.contains("failure") {
                    EventKind::Fault
                } else {
                    EventKind::Text
                },
                text: l.text.clone(),
            })
            .collect();
        Ok(Replayed {
            topics: Box::new(topics),
            airframe,
            system_id,
            texts,
        })
    } else {
        let topics = TlogTopics::parse(&bytes).map_err(named)?;
        let system_id = topics.system_id();
        Ok(Replayed {
            topics: Box::new(topics),
            airframe: None,
            system_id,
            texts: Vec::new(),
        })
    }
}

fn refuse(message: String) -> i32 {
    eprintln!("quadsitl view: {message}");
    2
}
