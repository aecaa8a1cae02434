//! Messages and helpers the integration tests share.
#![allow(dead_code)]

use mavlink_io::Message;
use mavlink_io::mavlink::MavHeader;
use mavlink_io::mavlink::dialects::common::*;

/// A fixed-seed xorshift64*, so fuzz loops are reproducible without a rand dependency.
pub struct XorShift(pub u64);

impl XorShift {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    pub fn byte(&mut self) -> u8 {
        self.next_u64() as u8
    }
}

pub fn header(sequence: u8) -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: 1,
        sequence,
    }
}

pub fn heartbeat() -> Message {
    Message::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0x0403_0000,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        system_status: MavState::MAV_STATE_STANDBY,
        mavlink_version: 3,
    })
}

pub fn hil_sensor(time_usec: u64, id: u8) -> Message {
    Message::HIL_SENSOR(HIL_SENSOR_DATA {
        time_usec,
        xacc: 0.1,
        yacc: -0.2,
        zacc: -9.81,
        xgyro: 0.01,
        ygyro: -0.02,
        zgyro: 0.03,
        xmag: 0.21,
        ymag: 0.0,
        zmag: 0.43,
        abs_pressure: 955.3,
        diff_pressure: 0.0,
        pressure_alt: 488.0,
        temperature: 15.0,
        fields_updated: HilSensorUpdatedFlags::from_bits_retain(0x1A3F),
        id,
    })
}

pub fn actuators(time_usec: u64) -> Message {
    let mut controls = [0.0f32; 16];
    controls[..4].copy_from_slice(&[0.55, 0.56, 0.57, 0.58]);
    Message::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        controls,
        mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
    })
}

pub fn command_long() -> Message {
    Message::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: 1.0,
        param2: 21196.0,
        param3: 0.0,
        param4: 0.0,
        param5: f32::NAN,
        param6: -3.5,
        param7: 100.0,
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        target_system: 1,
        target_component: 1,
        confirmation: 0,
    })
}

/// Bitwise equality, so NaN parameters compare equal to themselves.
pub fn same(a: &Message, b: &Message) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Decodes one datagram into a Vec.
pub fn decode_all(bytes: &[u8], stats: &mut mavlink_io::RxStats) -> Vec<(MavHeader, Message)> {
    let mut got = Vec::new();
    mavlink_io::decode_datagram(bytes, stats, &mut |h, m| got.push((h, m)));
    got
}
