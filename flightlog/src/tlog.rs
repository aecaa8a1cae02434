//! `.tlog`, the telemetry log QGroundControl and MAVProxy write: records of a big-endian
//! u64 Unix time in µs, then one whole MAVLink frame (v1 or v2, signature included).
//!
//! The format has no lengths of its own, so a frame's length comes from its header; a
//! record whose frame is cut off, or that does not start with a MAVLink marker, ends the
//! read cleanly. A frame with a bad CRC has a known length and is skipped.

use std::io::Write;

use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkV1MessageRaw, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message};

const TIME_BYTES: usize = 8;
const STX_V1: u8 = 0xFE;
const STX_V2: u8 = 0xFD;
const V2_SIGNED: u8 = 0x01;
/// rust-mavlink's extension: a 4-byte system id, 3 more header bytes.
const V2_SYSID32: u8 = 0x02;

/// Writes tlog records.
pub struct Writer<W: Write> {
    out: W,
}

impl<W: Write> Writer<W> {
    /// A writer over `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Writer<W> {
        Writer { out }
    }

    /// Writes one record: `time_us` (Unix µs) and a whole frame as sent on the wire.
    pub fn write(&mut self, time_us: u64, frame: &[u8]) -> std::io::Result<()> {
        self.out.write_all(&time_us.to_be_bytes())?;
        self.out.write_all(frame)
    }

    /// Flushes the sink.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes and returns the sink.
    pub fn into_inner(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Why a read stopped before the end of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Stop {
    /// The file ends inside a record.
    #[error("tlog: truncated record at byte {0}")]
    Truncated(usize),
    /// A record's frame does not start with 0xFE or 0xFD, or has unknown flags.
    #[error("tlog: no MAVLink frame at byte {0}")]
    NotAFrame(usize),
}

/// Reads tlog records from a whole file in memory.
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    stop: Option<Stop>,
    bad_crc: usize,
    undecodable: usize,
}

impl<'a> Reader<'a> {
    /// A reader over a whole file.
    pub fn new(bytes: &'a [u8]) -> Reader<'a> {
        Reader {
            bytes,
            at: 0,
            stop: None,
            bad_crc: 0,
            undecodable: 0,
        }
    }

    /// Why reading stopped early, once the iterator has ended; `None` at a clean end.
    pub fn stop(&self) -> Option<Stop> {
        self.stop
    }

    /// Frames [`Reader::messages`] skipped because their CRC did not match.
    pub fn bad_crc(&self) -> usize {
        self.bad_crc
    }

    /// Frames [`Reader::messages`] skipped because the common dialect lacks their message
    /// (ArduPilot's own, say; their CRC cannot be checked without it) or a field's value.
    pub fn undecodable(&self) -> usize {
        self.undecodable
    }

    /// The next raw record, `(time_us, frame)`.
    pub fn next_frame(&mut self) -> Option<(u64, &'a [u8])> {
        if self.stop.is_some() || self.at >= self.bytes.len() {
            return None;
        }
        let start = self.at;
        let Some(time) = self.bytes.get(start..start + TIME_BYTES) else {
            self.stop = Some(Stop::Truncated(start));
            return None;
        };
        let mut t = [0; 8];
        t.copy_from_slice(time);
        let frame_at = start + TIME_BYTES;
        let len = match frame_len(&self.bytes[frame_at..]) {
            Ok(len) => len,
            Err(stop) => {
                self.stop = Some(stop(start));
                return None;
            }
        };
        let Some(frame) = self.bytes.get(frame_at..frame_at + len) else {
            self.stop = Some(Stop::Truncated(start));
            return None;
        };
        self.at = frame_at + len;
        Some((u64::from_be_bytes(t), frame))
    }

    /// The next record decoded in the common dialect, skipping (and counting) frames that
    /// fail their CRC or that the dialect cannot decode.
    pub fn next_message(&mut self) -> Option<(u64, MavHeader, MavMessage)> {
        loop {
            let (time_us, frame) = self.next_frame()?;
            match decode(frame) {
                Ok((header, message)) => return Some((time_us, header, message)),
                Err(Skip::BadCrc) => self.bad_crc += 1,
                Err(Skip::Undecodable) => self.undecodable += 1,
            }
        }
    }

    /// Iterator over raw records.
    pub fn frames(&mut self) -> impl Iterator<Item = (u64, &'a [u8])> + '_ {
        std::iter::from_fn(move || self.next_frame())
    }

    /// Iterator over decoded records.
    pub fn messages(&mut self) -> impl Iterator<Item = (u64, MavHeader, MavMessage)> + '_ {
        std::iter::from_fn(move || self.next_message())
    }
}

/// The MAVLink frames in one datagram, each whole, in order. Bytes that start no frame (a
/// peer's garbage) are passed over up to the next frame marker; a frame cut off ends the
/// datagram's frames.
pub fn split_frames(datagram: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut at = 0;
    std::iter::from_fn(move || {
        loop {
            let rest = datagram.get(at..).filter(|r| !r.is_empty())?;
            match frame_len(rest) {
                Ok(len) if len <= rest.len() => {
                    at += len;
                    return Some(&rest[..len]);
                }
                Ok(_) => return None,
                Err(_) => {
                    let next = rest[1..].iter().position(|&b| b == STX_V1 || b == STX_V2)?;
                    at += 1 + next;
                }
            }
        }
    })
}

type StopAt = fn(usize) -> Stop;

/// A frame's whole length from its first header bytes.
fn frame_len(b: &[u8]) -> Result<usize, StopAt> {
    let (&stx, rest) = b.split_first().ok_or(Stop::Truncated as StopAt)?;
    let &payload = rest.first().ok_or(Stop::Truncated as StopAt)?;
    let payload = usize::from(payload);
    match stx {
        // stx, len, seq, sys, comp, msgid, payload, crc
        STX_V1 => Ok(6 + payload + 2),
        STX_V2 => {
            let &flags = rest.get(1).ok_or(Stop::Truncated as StopAt)?;
            if flags & !(V2_SIGNED | V2_SYSID32) != 0 {
                return Err(Stop::NotAFrame);
            }
            let header = if flags & V2_SYSID32 != 0 { 13 } else { 10 };
            let signature = if flags & V2_SIGNED != 0 { 13 } else { 0 };
            Ok(header + payload + 2 + signature)
        }
        _ => Err(Stop::NotAFrame),
    }
}

enum Skip {
    BadCrc,
    Undecodable,
}

/// Checks the CRC and decodes in the common dialect.
fn decode(frame: &[u8]) -> Result<(MavHeader, MavMessage), Skip> {
    // `frame_len` measured the frame, so it fits the raw buffers; refusing is cheaper than
    // proving it.
    if frame[0] == STX_V1 {
        let mut raw = MAVLinkV1MessageRaw::new();
        let dst = raw.as_mut_slice().get_mut(..frame.len());
        dst.ok_or(Skip::BadCrc)?.copy_from_slice(frame);
        let header = MavHeader {
            system_id: u32::from(raw.system_id()),
            component_id: raw.component_id(),
            sequence: raw.sequence(),
        };
        let id = u32::from(raw.message_id());
        let crc_ok = raw.has_valid_crc::<MavMessage>();
        finish(MavlinkVersion::V1, header, id, raw.payload(), crc_ok)
    } else {
        let mut raw = MAVLinkV2MessageRaw::new();
        let dst = raw.as_mut_slice().get_mut(..frame.len());
        dst.ok_or(Skip::BadCrc)?.copy_from_slice(frame);
        let header = MavHeader {
            system_id: raw.system_id(),
            component_id: raw.component_id(),
            sequence: raw.sequence(),
        };
        let crc_ok = raw.has_valid_crc::<MavMessage>();
        finish(
            MavlinkVersion::V2,
            header,
            raw.message_id(),
            raw.payload(),
            crc_ok,
        )
    }
}

fn finish(
    version: MavlinkVersion,
    header: MavHeader,
    id: u32,
    payload: &[u8],
    crc_ok: bool,
) -> Result<(MavHeader, MavMessage), Skip> {
    // Without its message's CRC extra byte a frame cannot be checked, so an id the dialect
    // lacks is not called a CRC failure.
    if MavMessage::default_message_from_id(id).is_none() {
        return Err(Skip::Undecodable);
    }
    if !crc_ok {
        return Err(Skip::BadCrc);
    }
    MavMessage::parse(version, id, payload)
        .map(|m| (header, m))
        .map_err(|_| Skip::Undecodable)
}
