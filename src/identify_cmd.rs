//! `quadsitl identify LOG [--airframe NOMINAL] [--out FILE] [--json]`: the log's sensed and
//! commanded signals put in the airframe's rotor order for `workbench::ident`, the fit
//! printed, and the identified airframe file written.
//!
//! Exit codes: 0 identified and written, 2 bad input (not a ULog, a log without the signals
//! the fits need, a bad airframe) or a fit that failed — one line saying why.

use std::path::{Path, PathBuf};

use clap::Args;
use flightlog::ulog::{Dataset, Log};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use workbench::ident::{FlightSignals, Identified};

/// Height above the estimator's origin above which a frame counts as airborne, m: clear of
/// ground effect (one rotor diameter) and of the gear by a wide margin, and below PX4's
/// default takeoff height (MIS_TAKEOFF_ALT, 2.5 m).
const AIRBORNE_HEIGHT_M: f64 = 1.5;

/// Options of `quadsitl identify`.
#[derive(Debug, Args, Clone)]
pub struct IdentifyArgs {
    /// The ULog of an identification flight (`sitl --excite … --log DIR`, or `fly --excite`),
    /// or a `--log` directory: its latest `.ulg` (the names sort by date and time).
    pub log: PathBuf,
    /// The starting airframe: its mass, geometry and rotor inertia are taken as known, its
    /// other values as the fit's starting point: quad-x | hexa-x | FILE.
    #[arg(long, default_value = "quad-x")]
    pub airframe: String,
    /// Where the identified airframe TOML goes; default LOG with `-identified.toml`.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print the fit as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `quadsitl identify`; returns the exit code.
pub fn run(args: &IdentifyArgs) -> i32 {
    match identify(args) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("quadsitl identify: {e}");
            2
        }
    }
}

fn identify(args: &IdentifyArgs) -> Result<(), String> {
    let (nominal_toml, nominal) = nominal(&args.airframe)?;
    let log_path = latest_log(&args.log)?;
    let where_ = log_path.display();
    let bytes = std::fs::read(&log_path).map_err(|e| format!("{where_}: {e}"))?;
    if !bytes.starts_with(b"ULog") {
        return Err(format!("{where_}: not a ULog file"));
    }
    let log = Log::parse_lossy(&bytes).map_err(|e| format!("{where_}: {e}"))?;
    let signals = signals(&log, &nominal).map_err(|e| format!("{where_}: {e}"))?;
    let id =
        workbench::ident::identify(&signals, &nominal).map_err(|e| format!("{where_}: {e}"))?;
    let out = args.out.clone().unwrap_or_else(|| default_out(&log_path));
    let name = format!("{}-identified", nominal.name);
    let text = workbench::ident::output::identified_toml(&nominal_toml, &nominal, &id, &name)
        .map_err(|e| e.to_string())?;
    // The file must read back as a valid airframe before it is written.
    airframe::parse(&text, &out.display().to_string()).map_err(|e| e.to_string())?;
    std::fs::write(&out, text).map_err(|e| format!("{}: {e}", out.display()))?;
    if args.json {
        let json =
            serde_json::json!({ "identified": id, "airframe_file": out.display().to_string() });
        println!("{json:#}");
    } else {
        print!("{}", summary(&id));
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The starting airframe's TOML text and the airframe read from it.
fn nominal(name_or_path: &str) -> Result<(String, airframe::Airframe), String> {
    let airframe = crate::cli::load_airframe(name_or_path).map_err(|e| e.to_string())?;
    let text = match airframe::validate::BUILTIN
        .iter()
        .find(|(n, _)| *n == name_or_path)
    {
        Some((_, text)) => (*text).to_owned(),
        None => {
            std::fs::read_to_string(name_or_path).map_err(|e| format!("{name_or_path}: {e}"))?
        }
    };
    Ok((text, airframe))
}

/// `path` itself, or the latest `.ulg` in it when it is a directory.
fn latest_log(path: &Path) -> Result<PathBuf, String> {
    if !path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let entries = std::fs::read_dir(path).map_err(|e| format!("{}: {e}", path.display()))?;
    entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ulg"))
        .max()
        .ok_or_else(|| format!("{}: no .ulg file in the directory", path.display()))
}

fn default_out(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
    log.with_file_name(format!("{stem}-identified.toml"))
}

/// The fit as text: each value, its 95 % interval and the starting value.
pub fn summary(id: &Identified) -> String {
    let mut s = format!(
        "identified from {:.0} s of airborne flight, ρ/ρ₀ = {:.4} (kT and kQ at sea level)\n",
        id.duration_s, id.density_ratio
    );
    for e in id.all() {
        s += &format!(
            "  {:<26} {:>12.5e} ± {:.1e} {:<13} (start {:.4e}, {:+.1} %)\n",
            e.name,
            e.value,
            e.ci95,
            e.unit,
            e.nominal,
            100.0 * (e.value / e.nominal - 1.0)
        );
    }
    s
}

/// A topic the fits need, or which one is missing.
fn topic<'a>(log: &'a Log, name: &'static str) -> Result<&'a Dataset, String> {
    log.dataset(name, 0)
        .filter(|d| !d.is_empty())
        .ok_or_else(|| format!("the log has no {name}"))
}

fn column<'a>(d: &'a Dataset, field: &str) -> Result<&'a [f64], String> {
    d.column(field)
        .ok_or_else(|| format!("the log's {} has no field {field}", d.name()))
}

fn seconds(d: &Dataset) -> Vec<f64> {
    d.timestamps_us().iter().map(|&t| t as f64 * 1e-6).collect()
}

/// The log's signals on its IMU frames, in `a`'s physical rotor order.
fn signals(log: &Log, a: &airframe::Airframe) -> Result<FlightSignals, String> {
    let imu = topic(log, "sensor_combined")?;
    let motors = topic(log, "actuator_motors")?;
    let esc = topic(log, "esc_status")?;
    let battery = topic(log, "battery_status")?;
    let air = topic(log, "vehicle_air_data")?;
    let position = topic(log, "vehicle_local_position")?;
    let attitude = topic(log, "vehicle_attitude")?;

    let vec3 = |d: &Dataset, field: &str| -> Result<Vec<Vector3<f64>>, String> {
        let c: Vec<&[f64]> = (0..3)
            .map(|i| column(d, &format!("{field}[{i}]")))
            .collect::<Result<_, _>>()?;
        Ok((0..d.len())
            .map(|k| Vector3::new(c[0][k], c[1][k], c[2][k]))
            .collect())
    };
    let imu_t = seconds(imu);
    let gyro = vec3(imu, "gyro_rad")?;
    let accel = vec3(imu, "accelerometer_m_s2")?;

    // The motor commands of each IMU frame: logged on every frame only with --excite.
    let motor_us = motors.timestamps_us();
    let controls: Vec<&[f64]> = a
        .rotors
        .iter()
        .map(|r| column(motors, &format!("control[{}]", r.channel)))
        .collect::<Result<_, _>>()?;
    let mut s = FlightSignals::default();
    let mut j = 0;
    for (k, &t_us) in imu.timestamps_us().iter().enumerate() {
        while j < motor_us.len() && motor_us[j] < t_us {
            j += 1;
        }
        if j < motor_us.len() && motor_us[j] == t_us {
            s.t_s.push(imu_t[k]);
            s.gyro_radps.push(gyro[k]);
            s.accel_mps2.push(accel[k]);
            s.command.push(controls.iter().map(|c| c[j]).collect());
        }
    }
    if (s.t_s.len() as f64) < 0.95 * imu_t.len() as f64 {
        return Err(
            "the log has no motor command on every IMU sample (fly with --excite to log them)"
                .into(),
        );
    }

    let rpm: Vec<&[f64]> = a
        .rotors
        .iter()
        .map(|r| column(esc, &format!("esc[{}].esc_rpm", r.channel)))
        .collect::<Result<_, _>>()?;
    let to_radps = std::f64::consts::TAU / 60.0;
    s.esc = seconds(esc)
        .into_iter()
        .enumerate()
        .filter(|(k, _)| rpm.iter().all(|c| c[*k] >= 0.0))
        .map(|(k, t)| (t, rpm.iter().map(|c| c[k] * to_radps).collect()))
        .collect();
    let series = |d: &Dataset, field: &str| -> Result<Vec<(f64, f64)>, String> {
        Ok(seconds(d)
            .into_iter()
            .zip(column(d, field)?.iter().copied())
            .filter(|(_, v)| v.is_finite())
            .collect())
    };
    s.battery_v = series(battery, "voltage_v")?;
    s.pressure_pa = series(air, "baro_pressure_pa")?;

    // Velocity and attitude are estimated on the same frames: paired by timestamp.
    let vel = {
        let c: Vec<&[f64]> = ["vx", "vy", "vz"]
            .iter()
            .map(|f| column(position, f))
            .collect::<Result<_, _>>()?;
        (0..position.len())
            .map(|k| Vector3::new(c[0][k], c[1][k], c[2][k]))
            .collect::<Vec<_>>()
    };
    let z = column(position, "z")?;
    let q: Vec<&[f64]> = (0..4)
        .map(|i| column(attitude, &format!("q[{i}]")))
        .collect::<Result<_, _>>()?;
    let att_us = attitude.timestamps_us();
    for (k, t_us) in position.timestamps_us().iter().enumerate() {
        if let Ok(i) = att_us.binary_search(t_us) {
            let quat = Quaternion::new(q[0][i], q[1][i], q[2][i], q[3][i]);
            if vel[k].iter().all(|v| v.is_finite()) && quat.norm() > 0.5 {
                s.velocity.push((
                    *t_us as f64 * 1e-6,
                    vel[k],
                    UnitQuaternion::from_quaternion(quat),
                ));
            }
        }
    }
    // Airborne: the estimated height above its origin, as of the latest estimate.
    let pos_t = seconds(position);
    let mut i = 0;
    s.airborne = s
        .t_s
        .iter()
        .map(|&t| {
            while i + 1 < pos_t.len() && pos_t[i + 1] <= t {
                i += 1;
            }
            pos_t.get(i).is_some_and(|&pt| pt <= t) && -z[i] > AIRBORNE_HEIGHT_M
        })
        .collect();
    Ok(s)
}
