//! MAVLink 2 framing of outgoing messages, and the per-link header stamp.

use mavlink::{MAV_STX_V2, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion};

use super::Message;
use super::crc;
use crate::signing::Signing;

/// MAVLink 2 header after the start marker: len, incompat, compat, seq, sys, comp, msgid×3.
const V2_HEADER_AFTER_STX: usize = 9;

/// Stamps headers for one link: our system and component id and a wrapping sequence.
#[derive(Debug, Clone)]
pub struct Sequencer {
    system_id: u8,
    component_id: u8,
    next: u8,
}

impl Sequencer {
    /// A sequencer for `system_id`/`component_id`, starting at sequence 0.
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Self {
            system_id,
            component_id,
            next: 0,
        }
    }

    /// The header for the next frame; advances the sequence (wrapping after 255).
    pub fn next_header(&mut self) -> MavHeader {
        let sequence = self.next;
        self.next = self.next.wrapping_add(1);
        MavHeader {
            system_id: u32::from(self.system_id),
            component_id: self.component_id,
            sequence,
        }
    }

    /// Our system id.
    pub fn system_id(&self) -> u8 {
        self.system_id
    }

    /// Our component id.
    pub fn component_id(&self) -> u8 {
        self.component_id
    }
}

/// Appends `msg` to `buf` as one unsigned MAVLink 2 frame; returns the frame length.
///
/// `header.system_id` must fit a byte: above 255 the `mavlink` crate sets its own
/// non-standard 32-bit-system-id flag, which no other MAVLink implementation reads.
pub fn encode(header: MavHeader, msg: &Message, buf: &mut Vec<u8>) -> usize {
    encode_with(header, msg, None, buf)
}

/// Appends `msg` to `buf` as one MAVLink 2 frame, signed when `signing` is given.
pub fn encode_with(
    header: MavHeader,
    msg: &Message,
    signing: Option<&Signing>,
    buf: &mut Vec<u8>,
) -> usize {
    encode_any(header, msg, signing, buf)
}

/// Framing for any `mavlink::Message`, also the raw ones of `raw.rs`.
pub(crate) fn encode_any<M: mavlink::Message>(
    header: MavHeader,
    msg: &M,
    signing: Option<&Signing>,
    buf: &mut Vec<u8>,
) -> usize {
    debug_assert!(header.system_id <= u32::from(u8::MAX));
    match signing {
        Some(signing) => encode_signed(header, msg, signing, buf),
        None => encode_unsigned(header, msg, buf),
    }
}

/// An unsigned frame written straight into `buf`, with our own checksum: byte for byte what
/// the crate's `serialize_message` writes (the payload is the crate's `ser`, trailing zeros
/// trimmed as MAVLink 2 wants), without its 280-byte frame copied out afterwards.
fn encode_unsigned<M: mavlink::Message>(header: MavHeader, msg: &M, buf: &mut Vec<u8>) -> usize {
    let mut payload = [0u8; mavlink::consts::MAX_PAYLOAD_LEN];
    let payload_len = msg.ser(MavlinkVersion::V2, &mut payload);
    let id = msg.message_id().to_le_bytes();
    let start = buf.len();
    buf.push(MAV_STX_V2);
    buf.extend_from_slice(&[
        payload_len as u8,
        0, // incompatibility flags: unsigned
        0, // compatibility flags
        header.sequence,
        header.system_id as u8,
        header.component_id,
        id[0],
        id[1],
        id[2],
    ]);
    buf.extend_from_slice(&payload[..payload_len]);
    debug_assert_eq!(buf.len() - start, 1 + V2_HEADER_AFTER_STX + payload_len);
    let crc = crc::x25(&buf[start + 1..], M::extra_crc(msg.message_id()));
    buf.extend_from_slice(&crc.to_le_bytes());
    buf.len() - start
}

/// A signed frame, through the crate's signing.
fn encode_signed<M: mavlink::Message>(
    header: MavHeader,
    msg: &M,
    signing: &Signing,
    buf: &mut Vec<u8>,
) -> usize {
    // A fresh raw frame each time: `serialize_message` keeps whatever incompatibility
    // flags a reused buffer held, so a reused one could go out marked signed, unsigned.
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message_for_signing(header, msg);
    signing.sign(&mut raw);
    let bytes = raw.raw_bytes();
    buf.extend_from_slice(bytes);
    bytes.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::Message as _;

    /// Every message of the dialect, at its default value and with some non-zero fields,
    /// framed as the crate frames it.
    #[test]
    fn unsigned_frames_are_the_crates_byte_for_byte() {
        let mut checked = 0;
        for id in 0..=u32::from(u16::MAX) {
            let Some(msg) = Message::default_message_from_id(id) else {
                continue;
            };
            let header = MavHeader {
                system_id: 200,
                component_id: 1,
                sequence: (id % 256) as u8,
            };
            let mut ours = Vec::new();
            let len = encode(header, &msg, &mut ours);
            let mut raw = MAVLinkV2MessageRaw::new();
            raw.serialize_message(header, &msg);
            assert_eq!(ours, raw.raw_bytes(), "message {id}");
            assert_eq!(len, ours.len());
            checked += 1;
        }
        assert!(checked > 200, "only {checked} messages in the dialect?");
        let sensor = Message::HIL_SENSOR(mavlink::dialects::common::HIL_SENSOR_DATA {
            time_usec: 123_456_789,
            xacc: 0.1,
            zacc: -9.81,
            abs_pressure: 1013.25,
            fields_updated: mavlink::dialects::common::HilSensorUpdatedFlags::all(),
            ..Default::default()
        });
        let header = MavHeader::default();
        let mut ours = Vec::new();
        encode(header, &sensor, &mut ours);
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(header, &sensor);
        assert_eq!(ours, raw.raw_bytes());
    }
}
