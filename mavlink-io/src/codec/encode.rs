//! MAVLink 2 framing of outgoing messages, and the per-link header stamp.

use mavlink::{MAVLinkV2MessageRaw, MavHeader};

use super::Message;
use crate::signing::Signing;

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
    // A fresh raw frame each time: `serialize_message` keeps whatever incompatibility
    // flags a reused buffer held, so a reused one could go out marked signed, unsigned.
    let mut raw = MAVLinkV2MessageRaw::new();
    match signing {
        Some(signing) => {
            raw.serialize_message_for_signing(header, msg);
            signing.sign(&mut raw);
        }
        None => raw.serialize_message(header, msg),
    }
    let bytes = raw.raw_bytes();
    buf.extend_from_slice(bytes);
    bytes.len()
}
