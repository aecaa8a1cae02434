//! A TCP client link that connects, and reconnects after the server goes away.

use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use mavlink::MavHeader;

use super::conn::Conn;
use super::session::Session;
use crate::codec::{Message, Sequencer};
use crate::error::LinkError;
use crate::wire::{self, Poll, Received, Wire};

/// Pause between connection attempts, so a missing server costs little.
const RETRY: Duration = Duration::from_millis(250);
/// Longest a single connection attempt may block.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(1);

/// A MAVLink endpoint connecting to a TCP server.
#[derive(Debug)]
pub struct TcpClientLink {
    remote: SocketAddr,
    session: Session,
    next_attempt: Option<Instant>,
    connects: u64,
}

impl TcpClientLink {
    crate::wire::wire_accessors!(session.wire);

    /// A client for `remote`; it connects on the first `poll` (and again whenever dropped).
    pub fn new(remote: SocketAddr, seq: Sequencer) -> Self {
        Self {
            remote,
            session: Session::new(Wire::new(seq)),
            next_attempt: None,
            connects: 0,
        }
    }

    /// A client connected to `remote` now, or the reason it could not connect.
    pub fn connect(remote: SocketAddr, seq: Sequencer) -> Result<Self, LinkError> {
        let mut link = Self::new(remote, seq);
        let stream = TcpStream::connect_timeout(&remote, CONNECT_TIMEOUT)?;
        link.attach(Conn::new(stream)?);
        Ok(link)
    }

    /// The server's address.
    pub fn remote(&self) -> SocketAddr {
        self.remote
    }

    /// The server, while connected.
    pub fn partner(&self) -> Option<SocketAddr> {
        self.session.peer()
    }

    /// Whether the stream is up.
    pub fn is_connected(&self) -> bool {
        self.session.peer().is_some()
    }

    /// Successful connections so far.
    pub fn connects(&self) -> u64 {
        self.connects
    }

    /// Connects if needed (retrying within `timeout`), then waits for frames as
    /// [`TcpServerLink::poll`](super::TcpServerLink::poll) does.
    pub fn poll(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        let queued = self.session.wire.flush_queue(out);
        let deadline = super::deadline(if queued > 0 { Duration::ZERO } else { timeout });
        if !self.is_connected() {
            self.connect_until(deadline);
        }
        Ok(queued + self.session.read_until(deadline, out))
    }

    /// One frame with its source, waiting up to `timeout`.
    pub fn recv(&mut self, timeout: Duration) -> Result<Option<Received>, LinkError> {
        wire::recv(self, timeout)
    }

    /// Sends `msg` to the server.
    pub fn send(&mut self, msg: &Message) -> Result<(), LinkError> {
        let to = self.partner().ok_or(LinkError::NotConnected(self.remote))?;
        self.session.send_to(to, msg)
    }

    /// Sends `msg` to `to`, which must be the server.
    pub fn send_to(&mut self, to: SocketAddr, msg: &Message) -> Result<(), LinkError> {
        self.session.send_to(to, msg)
    }

    /// Sends `msgs` to `to`, which must be the server, in one write.
    pub fn send_batch_to(&mut self, to: SocketAddr, msgs: &[Message]) -> Result<(), LinkError> {
        self.session.send_batch_to(to, msgs)
    }

    /// Tries to connect until `deadline`, at most once per `RETRY`.
    fn connect_until(&mut self, deadline: Instant) {
        loop {
            let now = Instant::now();
            if self.next_attempt.is_none_or(|t| now >= t) {
                let budget = deadline
                    .saturating_duration_since(now)
                    .clamp(Duration::from_millis(1), CONNECT_TIMEOUT);
                match TcpStream::connect_timeout(&self.remote, budget).and_then(Conn::new) {
                    Ok(conn) => return self.attach(conn),
                    Err(_) => self.next_attempt = Some(Instant::now() + RETRY),
                }
            }
            let now = Instant::now();
            if now >= deadline {
                return;
            }
            let wake = self.next_attempt.map_or(deadline, |t| t.min(deadline));
            std::thread::sleep(wake.saturating_duration_since(now));
        }
    }

    fn attach(&mut self, conn: Conn) {
        self.session.attach(conn);
        self.next_attempt = None;
        self.connects += 1;
    }
}

impl Poll for TcpClientLink {
    fn wire_mut(&mut self) -> &mut Wire {
        &mut self.session.wire
    }
    fn poll_frames<F: FnMut(SocketAddr, MavHeader, Message)>(
        &mut self,
        timeout: Duration,
        out: &mut F,
    ) -> Result<usize, LinkError> {
        self.poll(timeout, out)
    }
}
