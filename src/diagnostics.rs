//! Diagnostics through `tracing`: every process's messages (a link warning, a failsafe, a
//! fault applied) are events with a level and a target (`plant`, `autopilot`,
//! `autopilot::notice`, `sitl`, …), printed on stderr as one line each
//! (`plant: paired with …`, `autopilot: warning: …`), and — once a flight log is attached —
//! also handed to it with the simulated time, so they sit beside the data.
//!
//! Which events pass: `--log-level` (a level, or a filter in `RUST_LOG`'s syntax such as
//! `info,autopilot::hil=debug`), else `RUST_LOG`, else `info`. A disabled event costs one
//! cached check at its call site; nothing is formatted.

use std::fmt::Write as _;
use std::io::Write as _;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

use tracing::field::{Field, Visit};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::EnvFilter;
use tracing_subscriber::layer::{Context, Layer, SubscriberExt};
use tracing_subscriber::util::SubscriberInitExt;

/// Where events go besides stderr: a flight log's logged strings.
pub trait EventSink: Send {
    /// One event at simulated time `time_us`.
    fn event(&mut self, level: Level, time_us: u64, text: &str);
}

/// The simulated time events are stamped with, µs: the process's edge sets it each frame.
static SIM_TIME_US: AtomicU64 = AtomicU64::new(0);
/// The attached flight log, if any.
static SINK: Mutex<Option<Box<dyn EventSink>>> = Mutex::new(None);
static INSTALLED: OnceLock<()> = OnceLock::new();

/// Sets the simulated time later events carry.
pub fn set_sim_time_us(time_us: u64) {
    SIM_TIME_US.store(time_us, Ordering::Relaxed);
}

/// Hands every later event to `sink` too (a flight log); `None` detaches it.
pub fn attach(sink: Option<Box<dyn EventSink>>) {
    *SINK.lock().unwrap_or_else(|e| e.into_inner()) = sink;
}

/// The filter the process runs with: `--log-level` when given, else `RUST_LOG`, else `info`.
/// A filter that does not parse is an error naming it.
pub fn filter(log_level: Option<&str>) -> Result<EnvFilter, String> {
    match log_level {
        Some(spec) => EnvFilter::try_new(spec).map_err(|e| format!("--log-level {spec:?}: {e}")),
        None => match std::env::var("RUST_LOG") {
            Ok(spec) if !spec.trim().is_empty() => {
                EnvFilter::try_new(&spec).map_err(|e| format!("RUST_LOG {spec:?}: {e}"))
            }
            _ => Ok(EnvFilter::new("info")),
        },
    }
}

/// Installs the process's subscriber (once; later calls do nothing).
pub fn install(filter: EnvFilter) {
    INSTALLED.get_or_init(|| {
        let _ = tracing_subscriber::registry()
            .with(OneLine.with_filter(filter))
            .try_init();
    });
}

/// The layer that prints each event as one line and hands it to the attached sink.
struct OneLine;

impl<S: Subscriber> Layer<S> for OneLine {
    fn on_event(&self, event: &Event<'_>, _ctx: Context<'_, S>) {
        let meta = event.metadata();
        let mut text = String::new();
        event.record(&mut Message(&mut text));
        let who = meta.target().split("::").next().unwrap_or("quadsitl");
        let level = *meta.level();
        let line = match level {
            Level::ERROR => format!("{who}: error: {text}"),
            Level::WARN => format!("{who}: warning: {text}"),
            Level::INFO => format!("{who}: {text}"),
            Level::DEBUG => format!("{who}: debug: {text}"),
            Level::TRACE => format!("{who}: trace: {text}"),
        };
        // One write per line, so lines of several threads never interleave.
        let _ = std::io::stderr()
            .lock()
            .write_all(format!("{line}\n").as_bytes());
        if let Some(sink) = SINK.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
            sink.event(level, SIM_TIME_US.load(Ordering::Relaxed), &text);
        }
    }
}

/// Collects an event's message, then its other fields as `name=value`.
struct Message<'a>(&'a mut String);

impl Visit for Message<'_> {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            let _ = write!(self.0, "{value:?}");
        } else {
            let _ = write!(self.0, " {}={value:?}", field.name());
        }
    }

    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.0.push_str(value);
        } else {
            let _ = write!(self.0, " {}={value}", field.name());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filter_that_does_not_parse_is_named() {
        let e = filter(Some("autopilot=loud")).unwrap_err();
        assert!(e.starts_with("--log-level \"autopilot=loud\""), "{e}");
        assert!(filter(Some("warn,autopilot::hil=debug")).is_ok());
    }
}
