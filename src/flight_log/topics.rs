//! The topics a flight log holds, in PX4's uORB names and field names (a subset of each
//! message's fields: what this autopilot has), and the rows built from the cores' types.
//! Each topic is written at most once per its interval of simulated time, as PX4's logger
//! profile limits its topics.

use autopilot::commander::Mode;
use autopilot::estimator::Estimate;
use autopilot::flight::FlightTrace;
use autopilot::sensors::SensorInput;
use autopilot::status::{Home, LandedState, MissionStatus, SystemState, VehicleStatus};
use flightlog::ulog::{Format, Row, Type};
use nalgebra::{UnitQuaternion, Vector3};

use airframe::frames::{Geodetic, TangentPlane, yaw_rad};

/// Channels `actuator_motors` carries (PX4's).
pub const MOTOR_CHANNELS: usize = 12;
/// ESC reports `esc_status` carries (PX4's).
pub const ESC_REPORTS: usize = 8;

/// A topic the log holds, by its PX4 name ([`Topic::name`]); its index in [`TOPICS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    SensorCombined,
    VehicleAttitude,
    VehicleAngularVelocity,
    VehicleRatesSetpoint,
    VehicleAttitudeSetpoint,
    TrajectorySetpoint,
    ActuatorMotors,
    VehicleLocalPosition,
    VehicleGlobalPosition,
    VehicleGpsPosition,
    VehicleAirData,
    VehicleMagnetometer,
    BatteryStatus,
    VehicleStatus,
    VehicleLandDetected,
    EstimatorStatus,
    EscStatus,
    HomePosition,
    NavigatorMissionItem,
    MissionResult,
    VehicleLocalPositionGroundtruth,
    VehicleAttitudeGroundtruth,
    VehicleGlobalPositionGroundtruth,
}

impl Topic {
    /// Whether the plant's truth brings its rows (when it comes), not the vehicle's frames.
    pub fn from_truth(self) -> bool {
        matches!(
            self,
            Topic::VehicleLocalPositionGroundtruth
                | Topic::VehicleAttitudeGroundtruth
                | Topic::VehicleGlobalPositionGroundtruth
        )
    }

    /// PX4's uORB name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::SensorCombined => "sensor_combined",
            Topic::VehicleAttitude => "vehicle_attitude",
            Topic::VehicleAngularVelocity => "vehicle_angular_velocity",
            Topic::VehicleRatesSetpoint => "vehicle_rates_setpoint",
            Topic::VehicleAttitudeSetpoint => "vehicle_attitude_setpoint",
            Topic::TrajectorySetpoint => "trajectory_setpoint",
            Topic::ActuatorMotors => "actuator_motors",
            Topic::VehicleLocalPosition => "vehicle_local_position",
            Topic::VehicleGlobalPosition => "vehicle_global_position",
            Topic::VehicleGpsPosition => "vehicle_gps_position",
            Topic::VehicleAirData => "vehicle_air_data",
            Topic::VehicleMagnetometer => "vehicle_magnetometer",
            Topic::BatteryStatus => "battery_status",
            Topic::VehicleStatus => "vehicle_status",
            Topic::VehicleLandDetected => "vehicle_land_detected",
            Topic::EstimatorStatus => "estimator_status",
            Topic::EscStatus => "esc_status",
            Topic::HomePosition => "home_position",
            Topic::NavigatorMissionItem => "navigator_mission_item",
            Topic::MissionResult => "mission_result",
            Topic::VehicleLocalPositionGroundtruth => "vehicle_local_position_groundtruth",
            Topic::VehicleAttitudeGroundtruth => "vehicle_attitude_groundtruth",
            Topic::VehicleGlobalPositionGroundtruth => "vehicle_global_position_groundtruth",
        }
    }
}

/// Every topic, in [`Topic`]'s order, with its logging interval (µs of simulated time; 0:
/// every sample).
pub const TOPICS: &[(Topic, u64)] = &[
    (Topic::SensorCombined, 10_000),
    (Topic::VehicleAttitude, 20_000),
    (Topic::VehicleAngularVelocity, 20_000),
    (Topic::VehicleRatesSetpoint, 20_000),
    (Topic::VehicleAttitudeSetpoint, 20_000),
    (Topic::TrajectorySetpoint, 20_000),
    (Topic::ActuatorMotors, 20_000),
    (Topic::VehicleLocalPosition, 20_000),
    (Topic::VehicleGlobalPosition, 100_000),
    (Topic::VehicleGpsPosition, 0),
    (Topic::VehicleAirData, 50_000),
    (Topic::VehicleMagnetometer, 50_000),
    (Topic::BatteryStatus, 200_000),
    (Topic::VehicleStatus, 200_000),
    (Topic::VehicleLandDetected, 200_000),
    (Topic::EstimatorStatus, 200_000),
    (Topic::EscStatus, 50_000),
    (Topic::HomePosition, 0),
    (Topic::NavigatorMissionItem, 0),
    (Topic::MissionResult, 0),
    (Topic::VehicleLocalPositionGroundtruth, 20_000),
    (Topic::VehicleAttitudeGroundtruth, 20_000),
    (Topic::VehicleGlobalPositionGroundtruth, 100_000),
];
/// The format of each topic in [`TOPICS`], and `esc_report`, which `esc_status` nests.
pub fn formats() -> Vec<Format> {
    use Type::*;
    let local_position = |name: &str| {
        Format::new(name)
            .field(U64, "timestamp_sample")
            .field(Bool, "xy_valid")
            .field(Bool, "z_valid")
            .field(Bool, "v_xy_valid")
            .field(Bool, "v_z_valid")
            .field(F32, "x")
            .field(F32, "y")
            .field(F32, "z")
            .field(F32, "vx")
            .field(F32, "vy")
            .field(F32, "vz")
            .field(F32, "heading")
            .field(Bool, "xy_global")
            .field(Bool, "z_global")
            .field(F64, "ref_lat")
            .field(F64, "ref_lon")
            .field(F32, "ref_alt")
            .field(F32, "eph")
            .field(F32, "epv")
            .field(F32, "evh")
            .field(F32, "evv")
            .field(Bool, "dead_reckoning")
    };
    let attitude = |name: &str| {
        Format::new(name)
            .field(U64, "timestamp_sample")
            .array(F32, 4, "q")
            .field(U8, "quat_reset_counter")
    };
    let global_position = |name: &str| {
        Format::new(name)
            .field(U64, "timestamp_sample")
            .field(F64, "lat")
            .field(F64, "lon")
            .field(F32, "alt")
            .field(F32, "eph")
            .field(F32, "epv")
            .field(Bool, "dead_reckoning")
    };
    let esc_report = Format::new("esc_report")
        .field(I32, "esc_rpm")
        .field(F32, "esc_voltage")
        .field(F32, "esc_current");
    vec![
        Format::new("sensor_combined")
            .array(F32, 3, "gyro_rad")
            .field(U32, "gyro_integral_dt")
            .field(I32, "accelerometer_timestamp_relative")
            .array(F32, 3, "accelerometer_m_s2")
            .field(U32, "accelerometer_integral_dt"),
        attitude("vehicle_attitude"),
        Format::new("vehicle_angular_velocity")
            .field(U64, "timestamp_sample")
            .array(F32, 3, "xyz"),
        Format::new("vehicle_rates_setpoint")
            .field(F32, "roll")
            .field(F32, "pitch")
            .field(F32, "yaw")
            .array(F32, 3, "thrust_body"),
        Format::new("vehicle_attitude_setpoint")
            .array(F32, 4, "q_d")
            .array(F32, 3, "thrust_body")
            .field(F32, "yaw_sp_move_rate"),
        Format::new("trajectory_setpoint")
            .array(F32, 3, "position")
            .array(F32, 3, "velocity")
            .array(F32, 3, "acceleration")
            .field(F32, "yaw")
            .field(F32, "yawspeed"),
        Format::new("actuator_motors")
            .field(U64, "timestamp_sample")
            .field(U16, "reversible_flags")
            .array(F32, MOTOR_CHANNELS, "control"),
        local_position("vehicle_local_position"),
        global_position("vehicle_global_position"),
        Format::new("vehicle_gps_position")
            .field(U64, "timestamp_sample")
            .field(F64, "latitude_deg")
            .field(F64, "longitude_deg")
            .field(F64, "altitude_msl_m")
            .field(F32, "eph")
            .field(F32, "epv")
            .field(F32, "vel_m_s")
            .field(F32, "vel_n_m_s")
            .field(F32, "vel_e_m_s")
            .field(F32, "vel_d_m_s")
            .field(Bool, "vel_ned_valid")
            .field(U8, "fix_type")
            .field(U8, "satellites_used"),
        Format::new("vehicle_air_data")
            .field(U64, "timestamp_sample")
            .field(F32, "baro_alt_meter")
            .field(F32, "baro_temp_celcius")
            .field(F32, "baro_pressure_pa"),
        Format::new("vehicle_magnetometer")
            .field(U64, "timestamp_sample")
            .array(F32, 3, "magnetometer_ga"),
        Format::new("battery_status")
            .field(Bool, "connected")
            .field(F32, "voltage_v")
            .field(F32, "current_a")
            .field(F32, "discharged_mah")
            .field(F32, "remaining")
            .field(U8, "warning"),
        Format::new("vehicle_status")
            .field(U64, "armed_time")
            .field(U8, "nav_state")
            .field(U8, "arming_state")
            .field(Bool, "failsafe")
            .field(U8, "system_type")
            .field(U8, "system_id")
            .field(U8, "component_id")
            .field(Bool, "pre_flight_checks_pass"),
        Format::new("vehicle_land_detected")
            .field(Bool, "landed")
            .field(Bool, "maybe_landed")
            .field(Bool, "ground_contact"),
        Format::new("estimator_status")
            .field(U64, "timestamp_sample")
            .field(F32, "pos_horiz_accuracy")
            .field(F32, "pos_vert_accuracy")
            .field(F32, "hdg_test_ratio")
            .field(F32, "vel_test_ratio")
            .field(F32, "pos_test_ratio")
            .field(F32, "hgt_test_ratio")
            .field(U8, "reset_count_vel_ne")
            .field(U8, "reset_count_pos_ne")
            .field(U8, "reset_count_quat"),
        esc_report.clone(),
        Format::new("esc_status")
            .field(U8, "esc_count")
            .field(U8, "esc_online_flags")
            .nested(&esc_report, ESC_REPORTS, "esc"),
        Format::new("home_position")
            .field(F64, "lat")
            .field(F64, "lon")
            .field(F32, "alt")
            .field(F32, "x")
            .field(F32, "y")
            .field(F32, "z")
            .field(F32, "yaw")
            .field(Bool, "valid_alt")
            .field(Bool, "valid_hpos")
            .field(Bool, "valid_lpos"),
        Format::new("navigator_mission_item")
            .field(U16, "instance_count")
            .field(U16, "sequence_current")
            .field(U16, "nav_cmd")
            .field(F64, "latitude")
            .field(F64, "longitude")
            .field(F32, "altitude"),
        Format::new("mission_result")
            .field(I32, "seq_reached")
            .field(U16, "seq_current")
            .field(U16, "seq_total"),
        local_position("vehicle_local_position_groundtruth"),
        attitude("vehicle_attitude_groundtruth"),
        global_position("vehicle_global_position_groundtruth"),
    ]
}

fn f(x: f64) -> f32 {
    x as f32
}

fn quat(row: &mut Row, q: &UnitQuaternion<f64>) {
    row.push_f32s(&[f(q.w), f(q.i), f(q.j), f(q.k)]);
}

fn vec3(row: &mut Row, v: &Vector3<f64>) {
    row.push_f32s(&[f(v.x), f(v.y), f(v.z)]);
}

/// `sensor_combined` from the IMU sample flown on (NaN for a missing part).
pub fn sensor_combined(input: &SensorInput, frame_dt_us: u32) -> Row {
    let imu = &input.imu;
    let nan = Vector3::repeat(f64::NAN);
    let mut row = Row::new(imu.time_us);
    vec3(&mut row, &imu.gyro_radps.unwrap_or(nan));
    row.push_u32(frame_dt_us).push_i32(0);
    vec3(&mut row, &imu.accel_mps2.unwrap_or(nan));
    row.push_u32(frame_dt_us);
    row
}

/// `vehicle_attitude` (or its ground truth).
pub fn attitude(time_us: u64, q: &UnitQuaternion<f64>, resets: u32) -> Row {
    let mut row = Row::new(time_us);
    row.push_u64(time_us);
    quat(&mut row, q);
    row.push_u8(resets as u8);
    row
}

pub fn angular_velocity(e: &Estimate) -> Row {
    let mut row = Row::new(e.time_us);
    row.push_u64(e.time_us);
    vec3(&mut row, &e.rate_body_radps);
    row
}

/// PX4's body thrust vector: the collective along −z.
fn thrust_body(thrust_norm: f64) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -thrust_norm)
}

pub fn rates_setpoint(t: &FlightTrace) -> Row {
    let mut row = Row::new(t.time_us);
    vec3(&mut row, &t.rate_sp_radps);
    vec3(&mut row, &thrust_body(t.thrust_norm));
    row
}

/// `vehicle_attitude_setpoint`; NaN while no attitude is commanded.
pub fn attitude_setpoint(t: &FlightTrace) -> Row {
    let mut row = Row::new(t.time_us);
    match &t.attitude {
        Some(a) => {
            quat(&mut row, &a.q_sp);
            vec3(&mut row, &thrust_body(a.thrust_norm));
            row.push_f32(f(a.yaw_rate_ff_radps));
        }
        None => {
            row.push_f32s(&[f32::NAN; 4]);
            vec3(&mut row, &thrust_body(t.thrust_norm));
            row.push_f32(f32::NAN);
        }
    }
    row
}

/// `trajectory_setpoint`; NaN where unused, as PX4's.
pub fn trajectory_setpoint(t: &FlightTrace) -> Row {
    let mut row = Row::new(t.time_us);
    let nan = Vector3::repeat(f64::NAN);
    match &t.trajectory {
        Some(s) => {
            vec3(&mut row, &s.pos_ned_m);
            vec3(&mut row, &s.vel_ned_mps);
            vec3(&mut row, &s.acc_ned_mps2);
            row.push_f32(f(s.yaw_rad)).push_f32(f(s.yaw_rate_radps));
        }
        None => {
            for _ in 0..3 {
                vec3(&mut row, &nan);
            }
            row.push_f32(f32::NAN).push_f32(f32::NAN);
        }
    }
    row
}

/// `actuator_motors`: the motor commands sent, by HIL channel; NaN past the motors.
pub fn actuator_motors(time_us: u64, controls: &[f64; 16], motors: usize) -> Row {
    let mut row = Row::new(time_us);
    row.push_u64(time_us).push_u16(0);
    for (i, c) in controls.iter().take(MOTOR_CHANNELS).enumerate() {
        row.push_f32(if i < motors { f(*c) } else { f32::NAN });
    }
    row
}

/// Horizontal and vertical 1 σ of a NED triple of σs.
fn horiz_vert(sigma: &Vector3<f64>) -> (f32, f32) {
    (f(sigma.xy().norm()), f(sigma.z))
}

/// `vehicle_local_position` from the estimate.
pub fn local_position(e: &Estimate) -> Row {
    let mut row = Row::new(e.time_us);
    row.push_u64(e.time_us)
        .push_bool(e.flags.horiz_pos_valid)
        .push_bool(e.flags.alt_valid)
        .push_bool(e.flags.velocity_valid)
        .push_bool(e.flags.velocity_valid);
    vec3(&mut row, &e.pos_ned_m);
    vec3(&mut row, &e.vel_ned_mps);
    row.push_f32(f(yaw_rad(&e.attitude)));
    let origin = e.origin;
    row.push_bool(origin.is_some()).push_bool(origin.is_some());
    let o = origin.unwrap_or(Geodetic {
        lat_deg: f64::NAN,
        lon_deg: f64::NAN,
        alt_amsl_m: f64::NAN,
    });
    row.push_f64(o.lat_deg)
        .push_f64(o.lon_deg)
        .push_f32(f(o.alt_amsl_m));
    let (eph, epv) = horiz_vert(&e.pos_sigma_m);
    let (evh, evv) = horiz_vert(&e.vel_sigma_mps);
    row.push_f32(eph).push_f32(epv).push_f32(evh).push_f32(evv);
    row.push_bool(!e.gps_aided);
    row
}

/// `vehicle_global_position` from the estimate (nothing before an origin).
pub fn global_position(e: &Estimate) -> Option<Row> {
    let p = e.global_position()?;
    let mut row = Row::new(e.time_us);
    let (eph, epv) = horiz_vert(&e.pos_sigma_m);
    row.push_u64(e.time_us)
        .push_f64(p.lat_deg)
        .push_f64(p.lon_deg)
        .push_f32(f(p.alt_amsl_m))
        .push_f32(eph)
        .push_f32(epv)
        .push_bool(!e.gps_aided);
    Some(row)
}

pub fn gps_position(g: &autopilot::sensors::GpsSample) -> Row {
    let mut row = Row::new(g.time_us);
    row.push_u64(g.time_us)
        .push_f64(g.lat_deg)
        .push_f64(g.lon_deg)
        .push_f64(g.alt_amsl_m)
        .push_f32(f(g.eph_m))
        .push_f32(f(g.epv_m))
        .push_f32(f(g.vel_ned_mps.norm()));
    vec3(&mut row, &g.vel_ned_mps);
    row.push_bool(true)
        .push_u8(g.fix_type)
        .push_u8(g.satellites);
    row
}

pub fn air_data(b: &autopilot::sensors::BaroSample) -> Row {
    let mut row = Row::new(b.time_us);
    row.push_u64(b.time_us)
        .push_f32(f(b.pressure_alt_m))
        .push_f32(f(b.temperature_c))
        .push_f32(f(b.pressure_pa));
    row
}

pub fn magnetometer(m: &autopilot::sensors::MagSample) -> Row {
    let mut row = Row::new(m.time_us);
    row.push_u64(m.time_us);
    vec3(&mut row, &m.field_gauss);
    row
}

pub fn battery_status(s: &VehicleStatus) -> Option<Row> {
    use autopilot::commander::BatteryLevel;
    let b = s.battery?;
    let mut row = Row::new(s.time_us);
    // PX4's battery_status warning: 0 none, 1 low, 2 critical, 3 emergency.
    let warning = match s.battery_level {
        BatteryLevel::Ok => 0,
        BatteryLevel::Low => 1,
        BatteryLevel::Critical => 2,
        BatteryLevel::Emergency => 3,
    };
    row.push_bool(true)
        .push_f32(f(b.voltage_v))
        .push_f32(f(b.current_a))
        .push_f32(f(b.consumed_mah))
        .push_f32(f(b.remaining))
        .push_u8(warning);
    Some(row)
}

/// PX4's `vehicle_status.nav_state` of a mode.
pub fn nav_state(mode: Mode) -> u8 {
    match mode {
        Mode::AltCtl => 1,
        Mode::PosCtl => 2,
        Mode::Mission => 3,
        Mode::Loiter => 4,
        Mode::Rtl => 5,
        Mode::Offboard => 14,
        Mode::Takeoff => 17,
        Mode::Land => 18,
    }
}

pub fn vehicle_status(s: &VehicleStatus, armed_time_us: u64, system_id: u8) -> Row {
    let mut row = Row::new(s.time_us);
    let failsafe = matches!(
        s.system_state,
        SystemState::Critical | SystemState::Emergency
    );
    // PX4's arming_state: 1 disarmed, 2 armed; system_type MAV_TYPE (2 quadrotor, 13
    // hexarotor).
    let system_type = if s.motor_count == 6 { 13 } else { 2 };
    row.push_u64(armed_time_us)
        .push_u8(nav_state(s.mode))
        .push_u8(if s.armed { 2 } else { 1 })
        .push_bool(failsafe)
        .push_u8(system_type)
        .push_u8(system_id)
        .push_u8(1)
        .push_bool(s.health.prearm);
    row
}

pub fn land_detected(s: &VehicleStatus) -> Row {
    let mut row = Row::new(s.time_us);
    let landed = s.landed == LandedState::OnGround;
    row.push_bool(landed)
        .push_bool(landed || s.landed == LandedState::Landing)
        .push_bool(landed);
    row
}

pub fn estimator_status(e: &Estimate) -> Row {
    let mut row = Row::new(e.time_us);
    let (eph, epv) = horiz_vert(&e.pos_sigma_m);
    row.push_u64(e.time_us)
        .push_f32(eph)
        .push_f32(epv)
        .push_f32(f(e.ratios.heading))
        .push_f32(f(e.ratios.vel))
        .push_f32(f(e.ratios.pos_horiz))
        .push_f32(f(e.ratios.pos_vert))
        .push_u8(e.resets.vel_count as u8)
        .push_u8(e.resets.pos_count as u8)
        .push_u8(e.resets.yaw_count as u8);
    row
}

/// `esc_status` from the ESCs' report: rpm by HIL channel (−1 where none reported).
pub fn esc_status(time_us: u64, speed_radps: &[Option<f64>], motors: usize) -> Row {
    let mut row = Row::new(time_us);
    let online = speed_radps
        .iter()
        .take(ESC_REPORTS)
        .enumerate()
        .filter(|(_, s)| s.is_some())
        .fold(0u8, |bits, (i, _)| bits | (1 << i));
    row.push_u8(motors.min(ESC_REPORTS) as u8).push_u8(online);
    for k in 0..ESC_REPORTS {
        let rpm = speed_radps
            .get(k)
            .copied()
            .flatten()
            .map_or(-1, mavlink_io::units::rpm);
        row.push_u64(time_us)
            .push_i32(rpm)
            .push_f32(f32::NAN)
            .push_f32(f32::NAN);
    }
    row
}

pub fn home_position(time_us: u64, h: &Home) -> Row {
    let mut row = Row::new(time_us);
    row.push_f64(h.position.lat_deg)
        .push_f64(h.position.lon_deg)
        .push_f32(f(h.position.alt_amsl_m));
    vec3(&mut row, &h.local_ned_m);
    row.push_f32(f(h.yaw_rad))
        .push_bool(true)
        .push_bool(true)
        .push_bool(true);
    row
}

/// One `navigator_mission_item` row: the item `seq` of `count`, where it goes.
pub fn mission_item(time_us: u64, seq: u16, count: u16, nav_cmd: u16, at: &Geodetic) -> Row {
    let mut row = Row::new(time_us);
    row.push_u16(count)
        .push_u16(seq)
        .push_u16(nav_cmd)
        .push_f64(at.lat_deg)
        .push_f64(at.lon_deg)
        .push_f32(f(at.alt_amsl_m));
    row
}

/// One `mission_result` row, as PX4 publishes it when an item is reached: that item, the
/// one flown now, and how many there are.
pub fn mission_result(time_us: u64, seq_reached: u16, m: &MissionStatus) -> Row {
    let mut row = Row::new(time_us);
    row.push_i32(i32::from(seq_reached))
        .push_u16(m.current)
        .push_u16(m.count);
    row
}

/// The plant's truth as the log holds it: attitude, body rates, NED velocity and position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSample {
    pub time_us: u64,
    pub attitude: UnitQuaternion<f64>,
    pub vel_ned_mps: Vector3<f64>,
    pub position: Geodetic,
}

/// `vehicle_local_position_groundtruth`: the truth in the frame of `reference` (the
/// estimator's origin once it has one, so truth and estimate compare in one frame).
pub fn local_position_truth(t: &TruthSample, reference: &TangentPlane) -> Row {
    let mut row = Row::new(t.time_us);
    row.push_u64(t.time_us)
        .push_bool(true)
        .push_bool(true)
        .push_bool(true)
        .push_bool(true);
    vec3(&mut row, &reference.ned_to(&t.position));
    vec3(&mut row, &t.vel_ned_mps);
    row.push_f32(f(yaw_rad(&t.attitude)))
        .push_bool(true)
        .push_bool(true);
    let o = reference.origin();
    row.push_f64(o.lat_deg)
        .push_f64(o.lon_deg)
        .push_f32(f(o.alt_amsl_m));
    row.push_f32s(&[0.0; 4]).push_bool(false);
    row
}

pub fn global_position_truth(t: &TruthSample) -> Row {
    let mut row = Row::new(t.time_us);
    row.push_u64(t.time_us)
        .push_f64(t.position.lat_deg)
        .push_f64(t.position.lon_deg)
        .push_f32(f(t.position.alt_amsl_m))
        .push_f32(0.0)
        .push_f32(0.0)
        .push_bool(false);
    row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_sits_at_its_index_and_has_a_format() {
        let formats = formats();
        for (i, (t, _)) in TOPICS.iter().enumerate() {
            assert_eq!(*t as usize, i, "{}", t.name());
            assert!(formats.iter().any(|f| f.name() == t.name()), "{}", t.name());
        }
    }
}
