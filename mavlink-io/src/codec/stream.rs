//! Reassembly of frames from a byte stream (TCP), in a bounded buffer.

use mavlink::MavHeader;

use super::Message;
use super::frame::{RxStats, Scanner, Sink};
use crate::signing::Signing;

/// Buffer size: many frames per read, and always room past one partial frame (≤ 280 B).
const CAPACITY: usize = 16 * 1024;

/// Buffers partial frames across reads and yields complete ones.
#[derive(Debug, Clone)]
pub struct StreamDecoder {
    buf: Box<[u8]>,
    start: usize,
    end: usize,
    scanner: Scanner,
}

impl Default for StreamDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl StreamDecoder {
    /// An empty decoder; its buffer is allocated once, here.
    pub fn new() -> Self {
        Self {
            buf: vec![0; CAPACITY].into_boxed_slice(),
            start: 0,
            end: 0,
            scanner: Scanner::default(),
        }
    }

    /// Free space to read into; never empty, since at most one partial frame is kept.
    pub fn spare(&mut self) -> &mut [u8] {
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        &mut self.buf[self.end..]
    }

    /// Marks `count` bytes of [`spare`](Self::spare) as filled (clamped to what was free).
    pub fn commit(&mut self, count: usize) {
        self.end = (self.end + count).min(self.buf.len());
    }

    /// Decodes every complete frame buffered so far; keeps the partial tail.
    pub fn decode(&mut self, signing: Option<&Signing>, stats: &mut RxStats, sink: &mut impl Sink) {
        let used = self
            .scanner
            .scan(&self.buf[self.start..self.end], false, signing, stats, sink);
        self.start += used;
        if self.start == self.end {
            self.start = 0;
            self.end = 0;
        }
    }

    /// Copies `bytes` in (in buffer-sized pieces) and decodes as it goes.
    pub fn push(
        &mut self,
        mut bytes: &[u8],
        stats: &mut RxStats,
        out: &mut impl FnMut(MavHeader, Message),
    ) {
        while !bytes.is_empty() {
            let spare = self.spare();
            let n = spare.len().min(bytes.len());
            spare[..n].copy_from_slice(&bytes[..n]);
            self.commit(n);
            bytes = &bytes[n..];
            self.decode(None, stats, out);
        }
    }

    /// Bytes held back as the start of a frame not yet complete.
    pub fn pending(&self) -> usize {
        self.end - self.start
    }

    /// Forgets buffered bytes (a new connection starts clean).
    pub fn clear(&mut self) {
        self.start = 0;
        self.end = 0;
        self.scanner = Scanner::default();
    }
}
