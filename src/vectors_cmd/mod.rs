//! `quadsitl export-vectors`: flies the vector flight in process with the recorder attached,
//! and writes the workbench's vector set (one CSV per loop and `vectors.json`). Any refusal
//! is one line and exit code 2.

pub mod flight;
pub mod record;

use std::collections::BTreeMap;
use std::path::PathBuf;

use airframe::Airframe;
use autopilot::flight::POSITION_PERIOD_US;
use autopilot::params::{ParamStore, control_param_names};
use clap::Args;
use serde_json::json;
use sim_plant::sensors::SensorPreset;
use workbench::vectors::{self, AllocationInfo, Header, Table};

use record::Recorder;

/// The HIL frame period the vectors are flown at, µs (SPEC §3's default 250 Hz).
const FRAME_PERIOD_US: u64 = 4000;

/// Options of `quadsitl export-vectors`.
#[derive(Debug, Args, Clone)]
pub struct VectorArgs {
    /// The directory to write (created if missing): rate.csv, attitude.csv, velocity.csv,
    /// allocation.csv and vectors.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// quad-x | hexa-x | FILE: the plant's airframe and the autopilot's model of it.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// ideal | default | noisy.
    #[arg(long, default_value = "default")]
    pub sensors: SensorPreset,
    /// Seed of every random source.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// One JSON document on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A vector set, recorded and described.
pub struct Recording {
    pub header: Header,
    pub tables: Vec<Table>,
}

/// Exit code: 0 written, 2 bad input or a flight that could not be recorded.
pub fn run(args: &VectorArgs) -> i32 {
    match export(args) {
        Ok(out) => {
            print!("{out}");
            0
        }
        Err(e) => {
            eprintln!("quadsitl: error: export-vectors: {e}");
            2
        }
    }
}

fn export(args: &VectorArgs) -> Result<String, String> {
    let airframe = crate::cli::load_airframe(&args.airframe).map_err(|e| e.to_string())?;
    // Refuse an output directory that cannot be made before flying, not after.
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("output directory {}: {e}", args.out.display()))?;
    let recording = record(&airframe, &args.airframe, args.seed, args.sensors)?;
    vectors::write(&args.out, &recording.header, &recording.tables).map_err(|e| e.to_string())?;
    Ok(summary(args, &recording))
}

/// Flies the vector flight on `airframe` (called `airframe_name` in the header) and records
/// every loop.
pub fn record(
    airframe: &Airframe,
    airframe_name: &str,
    seed: u64,
    sensors: SensorPreset,
) -> Result<Recording, String> {
    let store = ParamStore::for_airframe(airframe).map_err(|e| e.to_string())?;
    let channels: Vec<usize> = airframe.rotors.iter().map(|r| r.channel).collect();
    let frame_hz = 1e6 / FRAME_PERIOD_US as f64;
    let position_hz = 1e6 / POSITION_PERIOD_US as f64;
    let mut recorder = Recorder::new(&channels, frame_hz, position_hz);
    let sim = flight::fly(
        airframe,
        store.params().flight.clone(),
        seed,
        sensors,
        &mut recorder,
    )?;
    if let Some(why) = recorder.broken.take() {
        return Err(format!("the recording broke off: {why}"));
    }
    let effectiveness = sim.core().allocator().effectiveness();
    let n = effectiveness.rotor_count;
    let allocation = AllocationInfo {
        rotor_count: n,
        channels,
        effectiveness: (0..4)
            .map(|r| (0..n).map(|c| effectiveness.matrix[(r, c)]).collect())
            .collect(),
        mix: (0..n)
            .map(|r| (0..4).map(|c| effectiveness.mix[(r, c)]).collect())
            .collect(),
        full_scale: effectiveness.full_scale.into(),
        omega_min_radps: airframe.rotor.omega_min_radps,
        omega_max_radps: airframe.rotor.omega_max_radps,
    };
    let (mut parameters, mut parameter_units) = (BTreeMap::new(), BTreeMap::new());
    for name in control_param_names() {
        let index = store.index_of(name);
        let (Some(info), Some(value)) = (
            index.and_then(|i| store.info(i)),
            index.and_then(|i| store.get(i)),
        ) else {
            continue;
        };
        parameters.insert(name.to_owned(), value);
        parameter_units.insert(name.to_owned(), info.unit.to_owned());
    }
    let tables = recorder.into_tables();
    let header = Header {
        format: vectors::FORMAT.to_owned(),
        airframe: airframe_name.to_owned(),
        seed,
        sensors: format!("{sensors:?}").to_lowercase(),
        flight: flight::DESCRIPTION.to_owned(),
        rates_hz: tables.iter().map(|t| (t.name.clone(), t.rate_hz)).collect(),
        parameters,
        parameter_units,
        allocation,
        tables: Vec::new(),
    };
    Ok(Recording { header, tables })
}

fn summary(args: &VectorArgs, r: &Recording) -> String {
    if args.json {
        let tables: Vec<_> = r
            .tables
            .iter()
            .map(|t| {
                json!({
                    "name": t.name,
                    "file": args.out.join(t.file_name()),
                    "rate_hz": t.rate_hz,
                    "rows": t.rows.len(),
                    "columns": t.columns.len(),
                })
            })
            .collect();
        let doc = json!({
            "header": args.out.join(vectors::HEADER_FILE),
            "airframe": r.header.airframe,
            "seed": r.header.seed,
            "tables": tables,
        });
        return format!("{doc:#}\n");
    }
    let mut out = format!(
        "test vectors of {} (seed {}, {} sensors) in {}\n",
        r.header.airframe,
        r.header.seed,
        r.header.sensors,
        args.out.display()
    );
    for t in &r.tables {
        out += &format!(
            "  {:<16} {:>6} steps at {:>5} Hz, {} columns\n",
            t.file_name(),
            t.rows.len(),
            t.rate_hz,
            t.columns.len()
        );
    }
    out += &format!("  {}  units, rates and parameters\n", vectors::HEADER_FILE);
    out
}
