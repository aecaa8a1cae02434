//! Finding and checking frames in bytes: the one parser under datagrams and streams.
//!
//! The `mavlink` crate's readers skip bad-CRC and unknown-id frames silently, and its frame
//! decoder is private, so boundaries are found here and the checksum is ours (`crc.rs`, with
//! the dialect's CRC_EXTRA); payload parsing (`Message::parse`) and signatures stay the
//! crate's.

use mavlink::{MAV_STX, MAV_STX_V2, MavHeader, MavlinkVersion, Message as _};

use super::crc;

use super::Message;
use super::command::UnknownCommand;
use crate::signing::{SignatureCheck, Signing};

/// MAVLink 1 frame: marker, len, seq, sys, comp, msgid, payload, crc.
const V1_HEADER: usize = 6;
/// MAVLink 2 frame: marker, len, incompat, compat, seq, sys, comp, msgid×3, payload, crc.
const V2_HEADER: usize = 10;
const CRC_LEN: usize = 2;
const SIGNATURE_LEN: usize = 13;
/// The only incompatibility flag standard MAVLink defines. The crate's own 0x02
/// (32-bit system id) is read by nobody else, so such frames are refused like garbage.
const IFLAG_SIGNED: u8 = 0x01;

/// What a decoder saw on a link, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RxStats {
    /// Frames decoded and handed on.
    pub frames_ok: u64,
    /// Frames of a known message whose checksum did not match.
    pub bad_crc: u64,
    /// Frames whose message id the dialect does not have.
    pub unknown_id: u64,
    /// CRC-valid frames whose payload does not parse (e.g. an enum value the dialect lacks),
    /// and frames with incompatibility flags we do not support.
    pub malformed: u64,
    /// Frames cut off by the end of their datagram.
    pub truncated: u64,
    /// Bytes that belonged to no CRC-valid frame (garbage, and the bytes of rejected frames).
    pub garbage_bytes: u64,
    /// Unsigned frames dropped because the link requires signing.
    pub unsigned_dropped: u64,
    /// Signed frames whose signature or timestamp did not verify.
    pub bad_signature: u64,
    /// COMMAND_LONG/COMMAND_INT frames carrying a command id the dialect does not know.
    pub unknown_command: u64,
}

impl RxStats {
    /// Every frame-level rejection, summed.
    pub fn rejected(&self) -> u64 {
        self.bad_crc
            + self.unknown_id
            + self.malformed
            + self.truncated
            + self.unsigned_dropped
            + self.bad_signature
    }
}

/// Where decoded frames go.
pub trait Sink {
    /// A frame that decoded.
    fn message(&mut self, header: MavHeader, msg: Message);
    /// A command the dialect cannot name (already counted in `RxStats::unknown_command`).
    fn unknown_command(&mut self, cmd: UnknownCommand) {
        let _ = cmd;
    }
}

impl<F: FnMut(MavHeader, Message)> Sink for F {
    fn message(&mut self, header: MavHeader, msg: Message) {
        self(header, msg);
    }
}

/// Why a candidate frame was refused.
#[derive(Clone, Copy)]
enum Fault {
    BadCrc,
    UnknownId,
    Malformed,
    Truncated,
}

/// A candidate frame starting at a marker byte.
enum Candidate {
    /// More bytes are needed to judge it.
    Incomplete,
    /// Not a frame; `claimed` is how long it said it was.
    Reject { claimed: usize, fault: Fault },
    /// A CRC-valid frame of `len` bytes.
    Valid(Valid),
}

struct Valid {
    len: usize,
    version: MavlinkVersion,
    signed: bool,
    msg_id: u32,
    header: MavHeader,
    payload_start: usize,
    payload_len: usize,
}

/// Frame finder with the little state that must survive between stream reads.
#[derive(Debug, Default, Clone)]
pub(crate) struct Scanner {
    /// Bytes ahead that lie inside a frame already counted as rejected: failures in them
    /// are echoes of that one fault and only count as garbage.
    shadow: usize,
}

impl Scanner {
    /// Decodes every frame in `buf`; returns how many bytes were used up.
    ///
    /// With `at_end`, a frame running past the end is counted truncated (a datagram);
    /// otherwise scanning stops there and the caller keeps the rest for more bytes (a stream).
    pub(crate) fn scan(
        &mut self,
        buf: &[u8],
        at_end: bool,
        signing: Option<&Signing>,
        stats: &mut RxStats,
        sink: &mut impl Sink,
    ) -> usize {
        let mut pos = 0;
        let mut shadow_end = self.shadow;
        while pos < buf.len() {
            let rest = &buf[pos..];
            let Some(skip) = rest.iter().position(|&b| b == MAV_STX || b == MAV_STX_V2) else {
                stats.garbage_bytes += rest.len() as u64;
                pos = buf.len();
                break;
            };
            stats.garbage_bytes += skip as u64;
            pos += skip;
            let (claimed, fault) = match candidate(&buf[pos..]) {
                Candidate::Valid(frame) => {
                    deliver(&buf[pos..pos + frame.len], &frame, signing, stats, sink);
                    pos += frame.len;
                    // A real frame inside a rejected one's claim shows the claim was bogus.
                    shadow_end = 0;
                    continue;
                }
                Candidate::Incomplete if !at_end => break,
                Candidate::Incomplete => (buf.len() - pos, Fault::Truncated),
                Candidate::Reject { claimed, fault } => (claimed, fault),
            };
            if pos >= shadow_end {
                count(fault, stats);
                shadow_end = pos + claimed;
            }
            // Retry from the next byte so a frame hidden behind a stray marker is not lost.
            stats.garbage_bytes += 1;
            pos += 1;
        }
        self.shadow = shadow_end.saturating_sub(pos);
        pos
    }
}

fn count(fault: Fault, stats: &mut RxStats) {
    match fault {
        Fault::BadCrc => stats.bad_crc += 1,
        Fault::UnknownId => stats.unknown_id += 1,
        Fault::Malformed => stats.malformed += 1,
        Fault::Truncated => stats.truncated += 1,
    }
}

/// Judges the bytes from a marker on.
fn candidate(bytes: &[u8]) -> Candidate {
    let (version, header_len) = match bytes.first() {
        Some(&MAV_STX) => (MavlinkVersion::V1, V1_HEADER),
        _ => (MavlinkVersion::V2, V2_HEADER),
    };
    let prefix = if version == MavlinkVersion::V1 { 2 } else { 3 };
    if bytes.len() < prefix {
        return Candidate::Incomplete;
    }
    let payload_len = usize::from(bytes[1]);
    let flags = if version == MavlinkVersion::V2 {
        bytes[2]
    } else {
        0
    };
    let signed = flags & IFLAG_SIGNED != 0;
    let len = header_len + payload_len + CRC_LEN + if signed { SIGNATURE_LEN } else { 0 };
    if flags & !IFLAG_SIGNED != 0 {
        return Candidate::Reject {
            claimed: len,
            fault: Fault::Malformed,
        };
    }
    if bytes.len() < len {
        return Candidate::Incomplete;
    }
    let (header, msg_id) = match version {
        MavlinkVersion::V1 => (
            header_from(bytes[2], bytes[3], bytes[4]),
            u32::from(bytes[5]),
        ),
        MavlinkVersion::V2 => (
            header_from(bytes[4], bytes[5], bytes[6]),
            u32::from_le_bytes([bytes[7], bytes[8], bytes[9], 0]),
        ),
    };
    let crc_at = header_len + payload_len;
    let expected = u16::from_le_bytes([bytes[crc_at], bytes[crc_at + 1]]);
    if crc::x25(&bytes[1..crc_at], Message::extra_crc(msg_id)) != expected {
        // `extra_crc` answers 0 for ids it does not know, so ask whether the id exists.
        let fault = if Message::default_message_from_id(msg_id).is_some() {
            Fault::BadCrc
        } else {
            Fault::UnknownId
        };
        return Candidate::Reject {
            claimed: len,
            fault,
        };
    }
    Candidate::Valid(Valid {
        len,
        version,
        signed,
        msg_id,
        header,
        payload_start: header_len,
        payload_len,
    })
}

fn header_from(sequence: u8, system_id: u8, component_id: u8) -> MavHeader {
    MavHeader {
        system_id: u32::from(system_id),
        component_id,
        sequence,
    }
}

/// Applies the signing policy to a CRC-valid frame, parses it and hands it on.
fn deliver(
    bytes: &[u8],
    frame: &Valid,
    signing: Option<&Signing>,
    stats: &mut RxStats,
    sink: &mut impl Sink,
) {
    if let Some(signing) = signing {
        match signing.check(bytes, frame.msg_id, frame.signed) {
            SignatureCheck::Valid | SignatureCheck::AllowedUnsigned => {}
            SignatureCheck::Unsigned => {
                stats.unsigned_dropped += 1;
                return;
            }
            SignatureCheck::Invalid => {
                stats.bad_signature += 1;
                return;
            }
        }
    }
    let payload = &bytes[frame.payload_start..frame.payload_start + frame.payload_len];
    match Message::parse(frame.version, frame.msg_id, payload) {
        Ok(msg) => {
            stats.frames_ok += 1;
            sink.message(frame.header, msg);
        }
        Err(mavlink::error::ParserError::UnknownMessage { .. }) => stats.unknown_id += 1,
        Err(err) => {
            // Header ids are single bytes here: 32-bit system ids were refused above.
            let system = u8::try_from(frame.header.system_id).unwrap_or(u8::MAX);
            match UnknownCommand::from_payload(
                frame.msg_id,
                system,
                frame.header.component_id,
                payload,
                &err,
            ) {
                Some(cmd) => {
                    stats.unknown_command += 1;
                    sink.unknown_command(cmd);
                }
                None => stats.malformed += 1,
            }
        }
    }
}
