//! A TCP server link: one client at a time, a new one accepted after it leaves.

use std::net::{SocketAddr, TcpListener};
use std::time::{Duration, Instant};

use mavlink::MavHeader;

use super::conn::Conn;
use super::session::Session;
use crate::codec::{Message, Sequencer};
use crate::error::LinkError;
use crate::wait::is_idle;
use crate::wire::{self, Poll, Received, Wire};

/// How often a waiting `poll` looks for a client (std has no accept with a timeout).
const ACCEPT_POLL: Duration = Duration::from_millis(2);

/// A MAVLink endpoint listening on a TCP port.
#[derive(Debug)]
pub struct TcpServerLink {
    listener: TcpListener,
    session: Session,
    clients: u64,
}

impl TcpServerLink {
    crate::wire::wire_accessors!(session.wire);

    /// Listens on `addr` (127.0.0.1 unless the user opened it to a network).
    pub fn bind(addr: SocketAddr, seq: Sequencer) -> Result<Self, LinkError> {
        let listener =
            TcpListener::bind(addr).map_err(|source| LinkError::Bind { addr, source })?;
        listener.set_nonblocking(true)?;
        Ok(Self {
            listener,
            session: Session::new(Wire::new(seq)),
            clients: 0,
        })
    }

    /// The address listened on (the OS's choice when bound to port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, LinkError> {
        Ok(self.listener.local_addr()?)
    }

    /// The connected client, if any.
    pub fn partner(&self) -> Option<SocketAddr> {
        self.session.peer()
    }

    /// Whether a client is connected.
    pub fn is_connected(&self) -> bool {
        self.session.peer().is_some()
    }

    /// Clients accepted so far.
    pub fn clients_accepted(&self) -> u64 {
        self.clients
    }

    /// Waits up to `timeout` for a client if none is connected, then for frames from it,
    /// handing each to `out` with the client's address; returns the number of frames.
    pub fn poll(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        let queued = self.session.wire.flush_queue(out);
        let deadline = super::deadline(if queued > 0 { Duration::ZERO } else { timeout });
        if !self.is_connected() {
            self.accept_until(deadline)?;
        }
        Ok(queued + self.session.read_until(deadline, out))
    }

    /// One frame with its source, waiting up to `timeout`.
    pub fn recv(&mut self, timeout: Duration) -> Result<Option<Received>, LinkError> {
        wire::recv(self, timeout)
    }

    /// Sends `msg` to the connected client.
    pub fn send(&mut self, msg: &Message) -> Result<(), LinkError> {
        let to = self.partner().ok_or(LinkError::NoPeer)?;
        self.session.send_to(to, msg)
    }

    /// Sends `msg` to `to`, which must be the connected client.
    pub fn send_to(&mut self, to: SocketAddr, msg: &Message) -> Result<(), LinkError> {
        self.session.send_to(to, msg)
    }

    /// Sends `msgs` to `to`, which must be the connected client, in one write.
    pub fn send_batch_to(&mut self, to: SocketAddr, msgs: &[Message]) -> Result<(), LinkError> {
        self.session.send_batch_to(to, msgs)
    }

    fn accept_until(&mut self, deadline: Instant) -> Result<(), LinkError> {
        loop {
            match self.listener.accept() {
                Ok((stream, _)) => {
                    // A client that vanished between connect and setup is simply skipped.
                    if let Ok(conn) = Conn::new(stream) {
                        self.session.attach(conn);
                        self.clients += 1;
                        return Ok(());
                    }
                }
                Err(err) if is_idle(&err) => {
                    let left = deadline.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        return Ok(());
                    }
                    std::thread::sleep(left.min(ACCEPT_POLL));
                }
                Err(err) => return Err(err.into()),
            }
        }
    }
}

impl Poll for TcpServerLink {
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
