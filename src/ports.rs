//! SPEC §2's instance rule, written once: system id and every port follow from `--instance`.

/// Instances 0..=199.
pub const MAX_INSTANCE: u16 = 199;
/// The GCS stream's remote port for every instance (one QGC sees all vehicles).
pub const GCS_REMOTE_PORT: u16 = 14550;

/// MAVLink system id of instance `i` (the plant's HIL messages carry it too).
pub fn system_id(i: u16) -> u8 {
    (i + 1) as u8
}

/// The plant's HIL port.
pub fn hil_port(i: u16) -> u16 {
    4560 + i
}

/// Where the API stream goes before a client writes back (PX4's 14540+I up to 9).
pub fn api_remote_port(i: u16) -> u16 {
    if i <= 9 { 14540 + i } else { 15000 + i }
}

/// The autopilot's own API port.
pub fn api_local_port(i: u16) -> u16 {
    14580 + i
}

/// The autopilot's own GCS port.
pub fn gcs_local_port(i: u16) -> u16 {
    18570 + i
}
