//! One connected TCP stream: reading into a `StreamDecoder`, writing whole frames.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use mavlink::MavHeader;

use crate::codec::{Message, StreamDecoder};
use crate::wait::{WaitState, is_idle};
use crate::wire::Wire;

/// How long a write may block before the peer counts as stuck and is dropped; a frame
/// half-written cannot be taken back, so a write either completes or ends the stream.
const WRITE_TIMEOUT: Duration = Duration::from_millis(500);
/// Reads per poll at most after the first (each fills up to the decoder's buffer).
const MAX_READS_PER_POLL: usize = 8;

/// What a poll of the stream found.
pub(super) enum ReadOutcome {
    /// The stream is alive; this many frames were accepted.
    Open(usize),
    /// The peer closed the stream or it failed; frames accepted before that are counted.
    Closed(usize),
}

/// A connected stream and its peer.
#[derive(Debug)]
pub(super) struct Conn {
    stream: TcpStream,
    pub(super) peer: SocketAddr,
    wait: WaitState,
}

impl Conn {
    /// Sets the stream up for small, latency-bound frames.
    pub(super) fn new(stream: TcpStream) -> io::Result<Self> {
        // Lockstep sends one small frame and waits for the answer: Nagle would add delay.
        stream.set_nodelay(true)?;
        stream.set_write_timeout(Some(WRITE_TIMEOUT))?;
        let peer = stream.peer_addr()?;
        Ok(Self {
            stream,
            peer,
            wait: WaitState::default(),
        })
    }

    /// Reads what arrives within `timeout` (then what else is ready) and decodes it.
    pub(super) fn read(
        &mut self,
        timeout: Duration,
        decoder: &mut StreamDecoder,
        wire: &mut Wire,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> ReadOutcome {
        let mut frames = 0;
        let mut wait = timeout;
        for _ in 0..=MAX_READS_PER_POLL {
            if self.wait.arm(&self.stream, wait).is_err() {
                return ReadOutcome::Closed(frames);
            }
            match self.stream.read(decoder.spare()) {
                Ok(0) => return ReadOutcome::Closed(frames),
                Ok(n) => {
                    decoder.commit(n);
                    frames += wire.decode_stream(self.peer, decoder, out);
                }
                Err(err) if is_idle(&err) => break,
                Err(_) => return ReadOutcome::Closed(frames),
            }
            wait = Duration::ZERO;
        }
        ReadOutcome::Open(frames)
    }

    /// Writes one whole frame, blocking at most `WRITE_TIMEOUT`.
    pub(super) fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.wait.blocking(&self.stream)?;
        self.stream.write_all(bytes)
    }
}
