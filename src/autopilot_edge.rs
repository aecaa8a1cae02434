//! The autopilot's edge on the HIL link: a frame's HIL_SENSOR, HIL_GPS and BATTERY_STATUS
//! into the autopilot's own sensor types (SPEC §3). MAVLink's scaled integers and units
//! (1e7 deg, mm, cm/s, hPa) are undone here and nowhere else; a frame's groups count only
//! where `fields_updated` says so.

use airframe::MAX_IMUS;
use autopilot::sensors::{BaroSample, EscReport, GpsSample, ImuSample, MagSample, SensorInput};
use autopilot::status::BatterySample;
use mavlink_io::hil::SensorGroup;
use mavlink_io::mavlink::dialects::common::{
    BATTERY_STATUS_DATA, ESC_STATUS_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA,
    HIL_SENSOR_DATA, HilActuatorControlsFlags, MavModeFlag,
};
use mavlink_io::{Message, units};
use nalgebra::Vector3;

/// Everything one HIL frame brought, in the autopilot's types.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HilFrame {
    /// The sensor samples (the IMU's time is the frame's).
    pub input: SensorInput,
    /// The power module's measurement, when the frame carried one.
    pub battery: Option<BatterySample>,
    /// The ESCs' report, when the frame carried one.
    pub esc: Option<EscReport>,
}

impl HilFrame {
    /// The frame's simulated time, µs.
    pub fn time_us(&self) -> u64 {
        self.input.imu.time_us
    }
}

/// The autopilot's side of the HIL frame, one definition for the autopilot process and the
/// in-process loop: the messages of a frame arrive one by one, the GPS fix, the battery and
/// the other IMUs' HIL_SENSORs (id 1, 2, …) ahead of IMU 0's, and the frame is complete with
/// HIL_SENSOR id 0. Another IMU's sample counts only with the id-0 message of its own
/// `time_usec` (a simulator that sends id 0 first is flown on IMU 0 alone).
#[derive(Debug, Clone, Default)]
pub struct FrameAssembler {
    gps: Option<HIL_GPS_DATA>,
    battery: Option<BATTERY_STATUS_DATA>,
    esc: Option<EscReport>,
    more_imus: [Option<ImuSample>; MAX_IMUS - 1],
}

impl FrameAssembler {
    /// Take one message of the HIL link; the frame when `msg` completes one. Messages that
    /// are not part of a frame are left to the caller.
    pub fn push(&mut self, msg: &Message) -> Option<HilFrame> {
        match msg {
            Message::HIL_GPS(g) => self.gps = Some(g.clone()),
            Message::BATTERY_STATUS(b) => self.battery = Some(b.clone()),
            Message::ESC_STATUS(e) => self.add_esc(e),
            Message::HIL_SENSOR(m) if m.id > 0 => {
                if let Some(slot) = self.more_imus.get_mut(m.id as usize - 1) {
                    *slot = Some(imu_sample(m));
                }
            }
            Message::HIL_SENSOR(m) => {
                let mut input = sensor_input(m, self.gps.take().as_ref());
                for (to, from) in input.more_imus.iter_mut().zip(&mut self.more_imus) {
                    *to = from.take().filter(|s| s.time_us == m.time_usec);
                }
                let battery = self
                    .battery
                    .take()
                    .and_then(|b| battery_sample(&b, m.time_usec));
                let esc = self.esc.take();
                return Some(HilFrame {
                    input,
                    battery,
                    esc,
                });
            }
            _ => {}
        }
        None
    }

    /// One ESC_STATUS (four ESCs from `index`) into the frame's report; rpm to rad/s, a
    /// negative or absurd value dropped.
    fn add_esc(&mut self, e: &ESC_STATUS_DATA) {
        let report = self.esc.get_or_insert(EscReport {
            time_us: e.time_usec,
            speed_radps: [None; airframe::MAX_CHANNELS],
        });
        for (k, &rpm) in e.rpm.iter().enumerate() {
            let channel = e.index as usize + k;
            if let Some(slot) = report.speed_radps.get_mut(channel)
                && (0..1_000_000).contains(&rpm)
            {
                *slot = Some(mavlink_io::units::radps_from_rpm(rpm));
            }
        }
    }

    /// Take a frame's messages in order; the frame they complete (the last one, should they
    /// complete several). Messages that are not part of a frame are passed over.
    pub fn assemble(&mut self, messages: &[Message]) -> Option<HilFrame> {
        let mut frame = None;
        for m in messages {
            if let Some(done) = self.push(m) {
                frame = Some(done);
            }
        }
        frame
    }
}

/// A finite vector, or nothing (a garbage sample never reaches the estimator as NaN).
fn finite3(x: f32, y: f32, z: f32) -> Option<Vector3<f64>> {
    (x.is_finite() && y.is_finite() && z.is_finite())
        .then(|| Vector3::new(x as f64, y as f64, z as f64))
}

/// The IMU sample one HIL_SENSOR carries.
fn imu_sample(m: &HIL_SENSOR_DATA) -> ImuSample {
    let has = |g: SensorGroup| g.updated_in(m.fields_updated);
    ImuSample {
        time_us: m.time_usec,
        accel_mps2: if has(SensorGroup::Accel) {
            finite3(m.xacc, m.yacc, m.zacc)
        } else {
            None
        },
        gyro_radps: if has(SensorGroup::Gyro) {
            finite3(m.xgyro, m.ygyro, m.zgyro)
        } else {
            None
        },
    }
}

/// The sensor input one HIL_SENSOR id 0 carries, with the latest HIL_GPS since the last
/// frame (if any); the other IMUs are the assembler's to add.
fn sensor_input(m: &HIL_SENSOR_DATA, gps: Option<&HIL_GPS_DATA>) -> SensorInput {
    let has = |g: SensorGroup| g.updated_in(m.fields_updated);
    let time_us = m.time_usec;
    let imu = imu_sample(m);
    let mag = if has(SensorGroup::Mag) {
        finite3(m.xmag, m.ymag, m.zmag).map(|field_gauss| MagSample {
            time_us,
            field_gauss,
        })
    } else {
        None
    };
    let baro_ok = has(SensorGroup::Baro)
        && m.abs_pressure.is_finite()
        && m.pressure_alt.is_finite()
        && m.temperature.is_finite();
    let baro = baro_ok.then_some(BaroSample {
        time_us,
        pressure_pa: m.abs_pressure as f64 * 100.0,
        pressure_alt_m: m.pressure_alt as f64,
        temperature_c: m.temperature as f64,
    });
    SensorInput {
        imu,
        more_imus: [None; MAX_IMUS - 1],
        baro,
        mag,
        gps: gps.and_then(gps_sample),
    }
}

/// A HIL_GPS fix in the autopilot's units; `None` when it carries no usable position.
fn gps_sample(g: &HIL_GPS_DATA) -> Option<GpsSample> {
    let lat_deg = units::deg_from_e7(g.lat);
    let lon_deg = units::deg_from_e7(g.lon);
    if !(-90.0..=90.0).contains(&lat_deg) || !(-180.0..=180.0).contains(&lon_deg) {
        return None;
    }
    // UINT16_MAX means "unknown" for the accuracies.
    let accuracy = |cm: u16, fallback_m: f64| {
        if cm == u16::MAX {
            fallback_m
        } else {
            cm as f64 * 0.01
        }
    };
    Some(GpsSample {
        time_us: g.time_usec,
        lat_deg,
        lon_deg,
        alt_amsl_m: units::m_from_mm(g.alt),
        vel_ned_mps: Vector3::new(g.vn as f64, g.ve as f64, g.vd as f64) * 0.01,
        fix_type: g.fix_type,
        satellites: g.satellites_visible,
        eph_m: accuracy(g.eph, 99.0),
        epv_m: accuracy(g.epv, 99.0),
    })
}

/// HIL_ACTUATOR_CONTROLS answering the sensor frame stamped `time_us`: per-channel commands
/// 0..1, `mode` CUSTOM_MODE_ENABLED | SAFETY_ARMED while armed, `flags` lockstep (SPEC §3).
pub fn actuator_controls(
    time_us: u64,
    armed: bool,
    controls: &[f64; 16],
) -> HIL_ACTUATOR_CONTROLS_DATA {
    let mut c = [0.0f32; 16];
    for (out, u) in c.iter_mut().zip(controls) {
        *out = if u.is_finite() {
            u.clamp(0.0, 1.0) as f32
        } else {
            0.0
        };
    }
    // The generated Default of a bitflag field is its first flag, not empty: set both.
    let mode = if armed {
        MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
    } else {
        MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    };
    HIL_ACTUATOR_CONTROLS_DATA {
        time_usec: time_us,
        controls: c,
        mode,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
    }
}

/// A BATTERY_STATUS from the plant as the vehicle's battery measurement.
fn battery_sample(b: &BATTERY_STATUS_DATA, time_us: u64) -> Option<BatterySample> {
    let cells = b.voltages.iter().take_while(|&&v| v != u16::MAX);
    let voltage_v = cells.map(|&v| v as f64 * 1e-3).sum::<f64>();
    if voltage_v <= 0.0 || !(0..=100).contains(&b.battery_remaining) {
        return None;
    }
    Some(BatterySample {
        time_us,
        voltage_v,
        current_a: if b.current_battery < 0 {
            0.0
        } else {
            b.current_battery as f64 * 0.01
        },
        remaining: b.battery_remaining as f64 / 100.0,
        consumed_mah: b.current_consumed.max(0) as f64,
    })
}
