//! The telemetry a GCS reads, built from one [`VehicleStatus`] snapshot: HEARTBEAT and
//! every streamed message of SPEC §4 but MISSION_CURRENT (the mission transfer's).
//! MAVLink's scaled integers (1e7 deg, mm, cm/s, cdeg, mV, cA) are made here, with
//! [`mavlink_io::units`]; "unknown" uses each field's own sentinel. Every `time_boot_ms` is
//! simulated time (SPEC §4).
//!
//! Every field is set explicitly: the generated `Default` of a bitflag field is its first
//! flag (HEARTBEAT.base_mode would read SAFETY_ARMED), not the empty set.

use airframe::frames::Euler;
use autopilot::commander::BatteryLevel;
use autopilot::status::{LandedState, SystemState, VehicleStatus};
use mavlink_io::Message;
use mavlink_io::mavlink::dialects::common::{
    ALTITUDE_DATA, ATTITUDE_DATA, ATTITUDE_QUATERNION_DATA, BATTERY_STATUS_DATA,
    ESTIMATOR_STATUS_DATA, EXTENDED_SYS_STATE_DATA, EstimatorStatusFlags, GLOBAL_POSITION_INT_DATA,
    GPS_RAW_INT_DATA, GpsFixType, HEARTBEAT_DATA, HOME_POSITION_DATA, LOCAL_POSITION_NED_DATA,
    MavAutopilot, MavBatteryChargeState, MavBatteryFault, MavBatteryFunction, MavBatteryMode,
    MavBatteryType, MavLandedState, MavState, MavSysStatusSensor, MavSysStatusSensorExtended,
    MavType, MavVtolState, SERVO_OUTPUT_RAW_DATA, SYS_STATUS_DATA, SYSTEM_TIME_DATA, VFR_HUD_DATA,
};
use mavlink_io::units::{
    capped_u16, cm_i16, cm_u16, deg_e7, heading_cdeg, heading_deg, mm, mm_u32,
};
use nalgebra::{UnitQuaternion, Vector3};

use super::px4_mode;

/// Simulated time since boot, ms (wraps after 49 days, as the field does).
fn time_boot_ms(s: &VehicleStatus) -> u32 {
    (s.time_us / 1000) as u32
}

/// A vector's components as MAVLink's float fields.
fn f32x3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A quaternion as MAVLink's float array, w-x-y-z.
fn wxyz(q: &UnitQuaternion<f64>) -> [f32; 4] {
    let q = q.quaternion();
    [q.w as f32, q.i as f32, q.j as f32, q.k as f32]
}

/// Body → NED attitude as ZYX Euler angles.
fn euler(s: &VehicleStatus) -> Euler {
    Euler::from_quaternion(&s.estimate.attitude)
}

/// Estimated altitude AMSL: from the origin when there is one, else the baro's.
fn alt_amsl_m(s: &VehicleStatus) -> Option<f64> {
    s.estimate
        .global_position()
        .map(|g| g.alt_amsl_m)
        .or(s.baro_alt_amsl_m)
}

/// HEARTBEAT: a PX4 multicopter in PX4's mode encoding, with an honest system status
/// (MAV_STATE_BOOT until the estimator aligns).
pub fn heartbeat(s: &VehicleStatus) -> Message {
    let mavtype = match s.motor_count {
        6 => MavType::MAV_TYPE_HEXAROTOR,
        8 => MavType::MAV_TYPE_OCTOROTOR,
        _ => MavType::MAV_TYPE_QUADROTOR,
    };
    let system_status = match s.system_state {
        SystemState::Boot => MavState::MAV_STATE_BOOT,
        SystemState::Standby => MavState::MAV_STATE_STANDBY,
        SystemState::Active => MavState::MAV_STATE_ACTIVE,
        SystemState::Critical => MavState::MAV_STATE_CRITICAL,
        SystemState::Emergency => MavState::MAV_STATE_EMERGENCY,
    };
    Message::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: px4_mode::custom_mode(s.mode),
        mavtype,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: px4_mode::base_mode(s.mode, s.armed),
        system_status,
        mavlink_version: 3,
    })
}

/// SYS_STATUS: sensors present, enabled and healthy, and the battery.
///
/// What MAVSDK reads from it (SPEC §4): GPS present+enabled+healthy means "global position
/// ok", so the GPS health bit is set only while the GPS is healthy *and* the estimator's
/// global position is valid; PREARM_CHECK healthy means armable (always while armed, as the
/// bit is defined). AHRS health is the attitude estimate's validity. The IMU bits are PX4's
/// per instance: 3D_GYRO and 3D_ACCEL for IMU 1, their 2 variants for IMU 2 when there is one
/// (MAVLink has none for a third). `load` is not measured (0).
pub fn sys_status(s: &VehicleStatus) -> Message {
    type S = MavSysStatusSensor;
    let h = &s.health;
    let mut present = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | S::MAV_SYS_STATUS_SENSOR_3D_MAG
        | S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        | S::MAV_SYS_STATUS_AHRS
        | S::MAV_SYS_STATUS_PREARM_CHECK;
    present.set(S::MAV_SYS_STATUS_SENSOR_GPS, s.gps.is_some() || h.gps);
    present.set(S::MAV_SYS_STATUS_SENSOR_BATTERY, s.battery.is_some());
    present.set(S::MAV_SYS_STATUS_SENSOR_3D_GYRO2, h.gyro2.is_some());
    present.set(S::MAV_SYS_STATUS_SENSOR_3D_ACCEL2, h.accel2.is_some());
    let mut health = S::empty();
    health.set(S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS, h.motors);
    health.set(S::MAV_SYS_STATUS_SENSOR_3D_GYRO, h.gyro);
    health.set(S::MAV_SYS_STATUS_SENSOR_3D_ACCEL, h.accel);
    health.set(S::MAV_SYS_STATUS_SENSOR_3D_GYRO2, h.gyro2 == Some(true));
    health.set(S::MAV_SYS_STATUS_SENSOR_3D_ACCEL2, h.accel2 == Some(true));
    health.set(S::MAV_SYS_STATUS_SENSOR_3D_MAG, h.mag);
    health.set(S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE, h.baro);
    health.set(S::MAV_SYS_STATUS_SENSOR_GPS, h.gps && h.global_position);
    health.set(S::MAV_SYS_STATUS_AHRS, h.attitude);
    health.set(S::MAV_SYS_STATUS_PREARM_CHECK, h.prearm || s.armed);
    health.set(
        S::MAV_SYS_STATUS_SENSOR_BATTERY,
        s.battery.is_some_and(|b| b.voltage_v.is_finite()),
    );
    let b = s.battery;
    Message::SYS_STATUS(SYS_STATUS_DATA {
        onboard_control_sensors_present: present,
        onboard_control_sensors_enabled: present,
        onboard_control_sensors_health: health & present,
        load: 0,
        voltage_battery: b.map_or(u16::MAX, |b| capped_u16(b.voltage_v * 1e3)),
        current_battery: b.map_or(-1, |b| cm_i16(b.current_a)),
        drop_rate_comm: 0,
        errors_comm: 0,
        errors_count1: 0,
        errors_count2: 0,
        errors_count3: 0,
        errors_count4: 0,
        battery_remaining: b.map_or(-1, |b| battery_percent(b.remaining)),
        onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
    })
}

/// Remaining charge 0..1 as a percentage 0..=100.
fn battery_percent(remaining: f64) -> i8 {
    (remaining * 100.0).round().clamp(0.0, 100.0) as i8
}

/// ATTITUDE: ZYX Euler angles and body rates.
pub fn attitude(s: &VehicleStatus) -> Message {
    let e = euler(s);
    let [rollspeed, pitchspeed, yawspeed] = f32x3(&s.estimate.rate_body_radps);
    Message::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: time_boot_ms(s),
        roll: e.roll_rad as f32,
        pitch: e.pitch_rad as f32,
        yaw: e.yaw_rad as f32,
        rollspeed,
        pitchspeed,
        yawspeed,
    })
}

/// ATTITUDE_QUATERNION: body → NED, w-x-y-z; the representation offset is the identity.
pub fn attitude_quaternion(s: &VehicleStatus) -> Message {
    let [q1, q2, q3, q4] = wxyz(&s.estimate.attitude);
    let [rollspeed, pitchspeed, yawspeed] = f32x3(&s.estimate.rate_body_radps);
    Message::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
        time_boot_ms: time_boot_ms(s),
        q1,
        q2,
        q3,
        q4,
        rollspeed,
        pitchspeed,
        yawspeed,
        repr_offset_q: [1.0, 0.0, 0.0, 0.0],
    })
}

/// LOCAL_POSITION_NED: the estimate in the local frame, m and m/s.
pub fn local_position_ned(s: &VehicleStatus) -> Message {
    let [x, y, z] = f32x3(&s.estimate.pos_ned_m);
    let [vx, vy, vz] = f32x3(&s.estimate.vel_ned_mps);
    Message::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms: time_boot_ms(s),
        x,
        y,
        z,
        vx,
        vy,
        vz,
    })
}

/// GLOBAL_POSITION_INT: the estimate on the globe (`None` until the estimator has an
/// origin, as PX4 sends none without a global position); relative_alt above home.
pub fn global_position_int(s: &VehicleStatus) -> Option<Message> {
    let g = s.estimate.global_position()?;
    let v = s.estimate.vel_ned_mps;
    Some(Message::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
        time_boot_ms: time_boot_ms(s),
        lat: deg_e7(g.lat_deg),
        lon: deg_e7(g.lon_deg),
        alt: mm(g.alt_amsl_m),
        relative_alt: mm(s.height_above_home_m()),
        vx: cm_i16(v.x),
        vy: cm_i16(v.y),
        vz: cm_i16(v.z),
        hdg: heading_cdeg(euler(s).yaw_rad),
    }))
}

/// Horizontal speed and course over ground of a NED velocity.
fn speed_course(v: &Vector3<f64>) -> (f64, f64) {
    (v.x.hypot(v.y), v.y.atan2(v.x))
}

/// GPS_RAW_INT: the latest fix as received (NO_GPS while none ever came). eph/epv carry
/// the accuracies ×100 (cm), as HIL_GPS brings them: there is no DOP to send.
pub fn gps_raw_int(s: &VehicleStatus) -> Message {
    let Some(g) = s.gps else {
        return Message::GPS_RAW_INT(GPS_RAW_INT_DATA {
            time_usec: s.time_us,
            lat: 0,
            lon: 0,
            alt: 0,
            eph: u16::MAX,
            epv: u16::MAX,
            vel: u16::MAX,
            cog: u16::MAX,
            fix_type: GpsFixType::GPS_FIX_TYPE_NO_GPS,
            satellites_visible: u8::MAX,
            alt_ellipsoid: 0,
            h_acc: 0,
            v_acc: 0,
            vel_acc: 0,
            hdg_acc: 0,
            yaw: 0,
        });
    };
    let fix_type = match g.fix_type {
        0 | 1 => GpsFixType::GPS_FIX_TYPE_NO_FIX,
        2 => GpsFixType::GPS_FIX_TYPE_2D_FIX,
        3 => GpsFixType::GPS_FIX_TYPE_3D_FIX,
        4 => GpsFixType::GPS_FIX_TYPE_DGPS,
        5 => GpsFixType::GPS_FIX_TYPE_RTK_FLOAT,
        6 => GpsFixType::GPS_FIX_TYPE_RTK_FIXED,
        7 => GpsFixType::GPS_FIX_TYPE_STATIC,
        _ => GpsFixType::GPS_FIX_TYPE_PPP,
    };
    let (speed, course) = speed_course(&g.vel_ned_mps);
    Message::GPS_RAW_INT(GPS_RAW_INT_DATA {
        time_usec: g.time_us,
        lat: deg_e7(g.lat_deg),
        lon: deg_e7(g.lon_deg),
        alt: mm(g.alt_amsl_m),
        eph: cm_u16(g.eph_m),
        epv: cm_u16(g.epv_m),
        vel: cm_u16(speed),
        cog: heading_cdeg(course),
        fix_type,
        satellites_visible: g.satellites,
        // The geoid is taken as the ellipsoid (airframe::frames::Geodetic).
        alt_ellipsoid: mm(g.alt_amsl_m),
        // mm; NaN becomes 0, "unknown" there.
        h_acc: mm_u32(g.eph_m),
        v_acc: mm_u32(g.epv_m),
        vel_acc: 0,
        hdg_acc: 0,
        yaw: 0,
    })
}

/// VFR_HUD: speeds, heading, throttle %, altitude AMSL, climb rate. Without an airspeed
/// sensor the airspeed is the ground speed (as PX4 reports a multicopter's).
pub fn vfr_hud(s: &VehicleStatus) -> Message {
    let v = s.estimate.vel_ned_mps;
    let (speed, _) = speed_course(&v);
    let throttle = if s.armed {
        (s.thrust_norm * 100.0).round().clamp(0.0, 100.0) as u16
    } else {
        0
    };
    Message::VFR_HUD(VFR_HUD_DATA {
        airspeed: speed as f32,
        groundspeed: speed as f32,
        alt: alt_amsl_m(s).map_or(f32::NAN, |a| a as f32),
        climb: -v.z as f32,
        heading: heading_deg(euler(s).yaw_rad).round() as i16 % 360,
        throttle,
    })
}

/// ALTITUDE: baro (monotonic), AMSL, local, above home; no terrain or clearance (NaN).
pub fn altitude(s: &VehicleStatus) -> Message {
    let amsl = alt_amsl_m(s);
    Message::ALTITUDE(ALTITUDE_DATA {
        time_usec: s.time_us,
        altitude_monotonic: s.baro_alt_amsl_m.or(amsl).map_or(f32::NAN, |a| a as f32),
        altitude_amsl: amsl.map_or(f32::NAN, |a| a as f32),
        altitude_local: -s.estimate.pos_ned_m.z as f32,
        altitude_relative: s.height_above_home_m() as f32,
        altitude_terrain: f32::NAN,
        bottom_clearance: f32::NAN,
    })
}

/// HOME_POSITION (`None` while there is no home): the ground is taken as level, so the
/// quaternion is the home heading alone; the approach vector is zero, as PX4 sends it.
pub fn home_position(s: &VehicleStatus) -> Option<Message> {
    let home = s.home?;
    let q = Euler {
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: home.yaw_rad,
    }
    .to_quaternion();
    let [x, y, z] = f32x3(&home.local_ned_m);
    Some(Message::HOME_POSITION(HOME_POSITION_DATA {
        latitude: deg_e7(home.position.lat_deg),
        longitude: deg_e7(home.position.lon_deg),
        altitude: mm(home.position.alt_amsl_m),
        x,
        y,
        z,
        q: wxyz(&q),
        approach_x: 0.0,
        approach_y: 0.0,
        approach_z: 0.0,
        time_usec: s.time_us,
    }))
}

/// EXTENDED_SYS_STATE: the landed state (MAVSDK's in-air flag); not a VTOL.
pub fn extended_sys_state(s: &VehicleStatus) -> Message {
    Message::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
        vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
        landed_state: match s.landed {
            LandedState::OnGround => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
            LandedState::Takeoff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
            LandedState::InAir => MavLandedState::MAV_LANDED_STATE_IN_AIR,
            LandedState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
        },
    })
}

/// BATTERY_STATUS (`None` without a battery measurement): the pack voltage in cell 0 (no
/// per-cell voltages), current, charge used and left. The charge state is the commander's
/// level under the BAT_LOW_THR / BAT_CRIT_THR / BAT_EMERGEN_THR in force.
pub fn battery_status(s: &VehicleStatus) -> Option<Message> {
    let b = s.battery?;
    let mut voltages = [u16::MAX; 10];
    // Above 65.534 V the rest goes in cell 1, as the field's definition asks.
    let mv = (b.voltage_v * 1e3).round().max(0.0);
    voltages[0] = capped_u16(mv);
    if mv > f64::from(u16::MAX - 1) {
        voltages[1] = capped_u16(mv - f64::from(u16::MAX - 1));
    }
    let charge_state = match s.battery_level {
        BatteryLevel::Ok => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
        BatteryLevel::Low => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_LOW,
        BatteryLevel::Critical => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_CRITICAL,
        BatteryLevel::Emergency => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_EMERGENCY,
    };
    Some(Message::BATTERY_STATUS(BATTERY_STATUS_DATA {
        current_consumed: b.consumed_mah.round() as i32,
        energy_consumed: -1,
        temperature: i16::MAX,
        voltages,
        current_battery: cm_i16(b.current_a),
        id: 0,
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
        battery_remaining: battery_percent(b.remaining),
        time_remaining: 0,
        charge_state,
        voltages_ext: [0; 4],
        mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
        fault_bitmask: MavBatteryFault::empty(),
    }))
}

/// ESTIMATOR_STATUS: which outputs are valid, and for test ratios each 1 σ over the bound
/// it is judged valid against (the EKF has no single innovation ratio per group; below 1
/// is good, as for PX4's ratios), with the bounds in force.
pub fn estimator_status(s: &VehicleStatus) -> Message {
    type F = EstimatorStatusFlags;
    let e = &s.estimate;
    let f = e.flags;
    let mut flags = F::empty();
    flags.set(F::ESTIMATOR_ATTITUDE, f.attitude_valid);
    flags.set(F::ESTIMATOR_VELOCITY_HORIZ, f.velocity_valid);
    flags.set(F::ESTIMATOR_VELOCITY_VERT, f.alt_valid);
    flags.set(
        F::ESTIMATOR_POS_HORIZ_REL
            | F::ESTIMATOR_POS_HORIZ_ABS
            | F::ESTIMATOR_PRED_POS_HORIZ_REL
            | F::ESTIMATOR_PRED_POS_HORIZ_ABS,
        f.horiz_pos_valid,
    );
    flags.set(F::ESTIMATOR_POS_VERT_ABS, f.alt_valid);
    // Without horizontal aiding the EKF holds its position constant.
    flags.set(F::ESTIMATOR_CONST_POS_MODE, !f.horiz_pos_valid);
    let r = e.ratios;
    Message::ESTIMATOR_STATUS(ESTIMATOR_STATUS_DATA {
        time_usec: e.time_us,
        vel_ratio: r.vel as f32,
        pos_horiz_ratio: r.pos_horiz as f32,
        pos_vert_ratio: r.pos_vert as f32,
        mag_ratio: r.heading as f32,
        hagl_ratio: 0.0,
        tas_ratio: 0.0,
        pos_horiz_accuracy: e.pos_sigma_m.x.hypot(e.pos_sigma_m.y) as f32,
        pos_vert_accuracy: e.pos_sigma_m.z as f32,
        flags,
    })
}

/// SERVO_OUTPUT_RAW: motor commands 0..1 as 1000..2000 µs on the airframe's channels, 0 on
/// the others; `time_usec` is simulated µs since boot (wrapping, as the u32 field does).
pub fn servo_output_raw(s: &VehicleStatus) -> Message {
    let mut pwm = [0u16; 16];
    for (out, &u) in pwm.iter_mut().zip(&s.controls).take(s.motor_count) {
        let u = if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.0
        };
        *out = 1000 + (u * 1000.0).round() as u16;
    }
    Message::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
        time_usec: s.time_us as u32,
        servo1_raw: pwm[0],
        servo2_raw: pwm[1],
        servo3_raw: pwm[2],
        servo4_raw: pwm[3],
        servo5_raw: pwm[4],
        servo6_raw: pwm[5],
        servo7_raw: pwm[6],
        servo8_raw: pwm[7],
        port: 0,
        servo9_raw: pwm[8],
        servo10_raw: pwm[9],
        servo11_raw: pwm[10],
        servo12_raw: pwm[11],
        servo13_raw: pwm[12],
        servo14_raw: pwm[13],
        servo15_raw: pwm[14],
        servo16_raw: pwm[15],
    })
}

/// SERVO_OUTPUT_RAW's first eight channels read back as motor commands 0..1 (what
/// [`servo_output_raw`] wrote); None for a channel not in use (0 µs).
pub fn motor_commands(o: &SERVO_OUTPUT_RAW_DATA) -> [Option<f64>; 8] {
    [
        o.servo1_raw,
        o.servo2_raw,
        o.servo3_raw,
        o.servo4_raw,
        o.servo5_raw,
        o.servo6_raw,
        o.servo7_raw,
        o.servo8_raw,
    ]
    .map(|pwm| (pwm != 0).then(|| (f64::from(pwm) - 1000.0) / 1000.0))
}

/// SYSTEM_TIME: the wall clock the edge read (`unix_us`, 0 when unknown) and simulated time
/// since boot.
pub fn system_time(s: &VehicleStatus, unix_us: u64) -> Message {
    Message::SYSTEM_TIME(SYSTEM_TIME_DATA {
        time_unix_usec: unix_us,
        time_boot_ms: time_boot_ms(s),
    })
}

#[cfg(test)]
#[path = "messages_tests.rs"]
mod tests;
