//! One plain UDP socket per link, with a partner learned from the first peer that writes.
//!
//! Not the crate's `udpin:` connection: that one replies only to the last sender, which
//! breaks as soon as QGroundControl and MAVSDK share a port (SPEC §4).
//!
//! The socket stays blocking: a wait uses its `SO_RCVTIMEO` (set only when the wait
//! changes), a zero-time read and every send pass `MSG_DONTWAIT`, so a frame costs one
//! `sendto` and the `recvfrom`s, no mode switches.

mod raw;

use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;
use std::time::Duration;

use mavlink::MavHeader;

use crate::codec::{Message, Sequencer};
use crate::error::LinkError;
use crate::wait::is_idle;
use crate::wire::Wire;

/// The largest UDP payload over IPv4; one receive buffer of this size is allocated per link.
const MAX_DATAGRAM: usize = 65_536;
/// Bytes packed into one datagram at most by [`UdpLink::send_batch`]: within a 1,500-byte
/// Ethernet MTU, so nothing fragments when `--bind` opens a link to a real network, and
/// within the 2,048-byte receive buffer of MAVSDK's UDP connection.
pub const MAX_BATCH_BYTES: usize = 1400;

/// Datagrams taken per `poll` at most, so one busy peer cannot starve the caller's loop.
const MAX_DATAGRAMS_PER_POLL: usize = 256;

/// Which way a datagram went, for a [`Tap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Arrived from a peer (before decoding: garbage too).
    Received,
    /// Sent by this link (one datagram of one or more frames).
    Sent,
}

/// Sees every datagram a link sends and every one it receives, as bytes on the wire (a
/// `.tlog` recorder). Called on the link's own thread: it must not block.
pub trait Tap: Send {
    /// One datagram, whole.
    fn datagram(&mut self, direction: Direction, bytes: &[u8]);
}

/// A MAVLink endpoint on one UDP socket.
pub struct UdpLink {
    socket: UdpSocket,
    /// The socket's `SO_RCVTIMEO` as last set (`None`: never set, blocks forever).
    read_timeout: Option<Duration>,
    rx: Box<[u8]>,
    wire: Wire,
    partner: Option<SocketAddr>,
    remote: Option<SocketAddr>,
    /// The peer the socket is connected to (see [`UdpLink::connect_remote`]).
    connected: Option<SocketAddr>,
    tap: Option<Box<dyn Tap>>,
}

impl std::fmt::Debug for UdpLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UdpLink")
            .field("socket", &self.socket)
            .field("partner", &self.partner)
            .field("remote", &self.remote)
            .field("tapped", &self.tap.is_some())
            .finish_non_exhaustive()
    }
}

crate::wire::link_common!(UdpLink, wire);

impl UdpLink {
    /// Binds `addr` (use 127.0.0.1 unless the user opened the link to a network).
    pub fn bind(addr: SocketAddr, seq: Sequencer) -> Result<Self, LinkError> {
        let socket = UdpSocket::bind(addr).map_err(|source| LinkError::Bind { addr, source })?;
        Ok(Self {
            socket,
            read_timeout: None,
            rx: vec![0; MAX_DATAGRAM].into_boxed_slice(),
            wire: Wire::new(seq),
            partner: None,
            remote: None,
            connected: None,
            tap: None,
        })
    }

    /// Hands every datagram sent and received from now on to `tap` too (`None`: no more).
    pub fn set_tap(&mut self, tap: Option<Box<dyn Tap>>) {
        self.tap = tap;
    }

    /// Speaks first to `remote` until a partner writes back (PX4's GCS and API links).
    pub fn with_remote(mut self, remote: SocketAddr) -> Self {
        self.remote = Some(remote);
        self
    }

    /// Connects the socket to the configured remote, which becomes the only peer: the kernel
    /// drops datagrams from anyone else and keeps the route, so a send to it skips the
    /// route lookup. For a link only one process writes to (the autopilot's HIL link).
    pub fn connect_remote(mut self) -> Result<Self, LinkError> {
        if let Some(remote) = self.remote {
            self.socket.connect(remote)?;
            self.connected = Some(remote);
        }
        Ok(self)
    }

    /// The address the socket is bound to (the OS's choice when bound to port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, LinkError> {
        Ok(self.socket.local_addr()?)
    }

    /// The first peer whose frames were accepted, if any has written yet.
    pub fn partner(&self) -> Option<SocketAddr> {
        self.partner
    }

    /// Replaces (or forgets) the partner, e.g. when the paired process restarts.
    pub fn set_partner(&mut self, partner: Option<SocketAddr>) {
        self.partner = partner;
    }

    /// Where [`send`](Self::send) goes: the partner, else the configured remote.
    pub fn destination(&self) -> Option<SocketAddr> {
        self.partner.or(self.remote)
    }

    /// Waits up to `timeout` for a datagram, then drains what else is waiting, handing
    /// every decoded frame with its source to `out`; returns the number of frames.
    pub fn poll(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        let mut frames = self.wire.flush_queue(out);
        let mut wait = if frames > 0 { Duration::ZERO } else { timeout };
        for _ in 0..MAX_DATAGRAMS_PER_POLL {
            match self.recv_datagram(wait, out)? {
                Some(n) => frames += n,
                None => break,
            }
            wait = Duration::ZERO;
        }
        self.send_refusals();
        Ok(frames)
    }

    /// Like [`poll`](Self::poll), but reads one datagram at most (or hands over what is
    /// queued): what else waits stays in the socket for the next call. A lockstep loop's
    /// awaited frame comes alone, so this saves the drain's read that finds nothing, one
    /// system call per frame.
    pub fn poll_one(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        let queued = self.wire.flush_queue(out);
        if queued > 0 {
            return Ok(queued);
        }
        let frames = self.recv_datagram(timeout, out)?.unwrap_or(0);
        self.send_refusals();
        Ok(frames)
    }

    /// Like [`poll_one`](Self::poll_one), but a wait ends when `timeout` is over, to the
    /// clock's precision rather than the socket timeout's ticks (see [`UdpLink::wait_any`]):
    /// for a wait on the wall clock (pacing frames), not for the next datagram of a lockstep,
    /// where the extra system call a wait would be paid on every frame.
    pub fn poll_one_on_time(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        if !timeout.is_zero() && Self::wait_any([&*self], timeout)? == 0 {
            return Ok(0);
        }
        self.poll_one(Duration::ZERO, out)
    }

    /// Waits up to `timeout` until any of `links` has something to read, to the clock's
    /// precision (see [`raw::wait_readable`]), in one system call however many there are (at
    /// most 8): how a process serving several ports sleeps until one of them speaks. Returns
    /// which, bit `i` for `links[i]`; 0 when none did in time. A link with frames already
    /// queued counts at once.
    pub fn wait_any<'a>(
        links: impl IntoIterator<Item = &'a UdpLink>,
        timeout: Duration,
    ) -> Result<u64, LinkError> {
        let mut fds = [-1; raw::MAX_WAIT_SOCKETS];
        let (mut n, mut queued) = (0, 0);
        for l in links {
            let fd = fds.get_mut(n).ok_or_else(raw::too_many_sockets)?;
            *fd = l.socket.as_raw_fd();
            queued |= u64::from(!l.wire.queue.is_empty()) << n;
            n += 1;
        }
        if queued != 0 {
            return Ok(queued);
        }
        Ok(raw::wait_readable(&fds[..n], timeout)?)
    }

    /// Sends `msg` to the partner, or before one has written, to the configured remote.
    pub fn send(&mut self, msg: &Message) -> Result<(), LinkError> {
        let to = self.destination().ok_or(LinkError::NoPeer)?;
        self.send_to(to, msg)
    }

    /// Sends `msg` to `to` (e.g. the sender of a command being answered).
    pub fn send_to(&mut self, to: SocketAddr, msg: &Message) -> Result<(), LinkError> {
        self.send_batch_to(to, std::slice::from_ref(msg))
    }

    /// Sends `msgs` to the partner (or the configured remote), packed into as few datagrams
    /// of at most [`MAX_BATCH_BYTES`] as they fit: one datagram of several frames costs the
    /// loopback path once, not once per frame. Every MAVLink receiver parses all frames of a
    /// datagram.
    pub fn send_batch(&mut self, msgs: &[Message]) -> Result<(), LinkError> {
        let to = self.destination().ok_or(LinkError::NoPeer)?;
        self.send_batch_to(to, msgs)
    }

    /// Sends `msgs` to `to`, packed as [`send_batch`](Self::send_batch) packs them.
    pub fn send_batch_to(&mut self, to: SocketAddr, msgs: &[Message]) -> Result<(), LinkError> {
        let (socket, connected, tap) = (&self.socket, self.connected, &mut self.tap);
        self.wire.send_packed(msgs, MAX_BATCH_BYTES, |bytes| {
            if let Some(tap) = tap {
                tap.datagram(Direction::Sent, bytes);
            }
            send_datagram(socket, connected, to, bytes)
        })
    }

    /// Receives and decodes one datagram; `None` when none came within `wait`.
    fn recv_datagram(
        &mut self,
        wait: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<Option<usize>, LinkError> {
        let dontwait = wait.is_zero();
        if !dontwait && self.read_timeout != Some(wait) {
            self.socket.set_read_timeout(Some(wait))?;
            self.read_timeout = Some(wait);
        }
        for _ in 0..MAX_DATAGRAMS_PER_POLL {
            match raw::recv_from(&self.socket, &mut self.rx, dontwait, self.connected) {
                Ok((len, from)) => {
                    if let Some(tap) = &mut self.tap {
                        tap.datagram(Direction::Received, &self.rx[..len]);
                    }
                    let accepted = self.wire.decode_datagram(from, &self.rx[..len], out);
                    if accepted > 0 && self.partner.is_none() {
                        self.partner = Some(from);
                    }
                    return Ok(Some(accepted));
                }
                Err(err) if is_idle(&err) => return Ok(None),
                // An ICMP "port unreachable" for an earlier send (reported by some OSes
                // on the next receive): the peer is gone, not our socket.
                Err(err) if is_unreachable(&err) => continue,
                Err(err) => return Err(err.into()),
            }
        }
        Ok(None)
    }

    fn send_refusals(&mut self) {
        let (socket, connected) = (&self.socket, self.connected);
        self.wire.send_refusals(|to, bytes| {
            send_datagram(socket, connected, to, bytes).unwrap_or(false)
        });
    }
}

/// Sends one datagram without blocking (to a `connected` peer without naming it); `Ok(false)`
/// when it was dropped the way UDP may drop it (a full send buffer, an unreachable peer).
fn send_datagram(
    socket: &UdpSocket,
    connected: Option<SocketAddr>,
    to: SocketAddr,
    bytes: &[u8],
) -> Result<bool, LinkError> {
    let to = (connected != Some(to)).then_some(to);
    match raw::send_to(socket, bytes, to) {
        Ok(_) => Ok(true),
        Err(err) if err.kind() == io::ErrorKind::WouldBlock || is_unreachable(&err) => Ok(false),
        Err(err) => Err(err.into()),
    }
}

fn is_unreachable(err: &io::Error) -> bool {
    matches!(
        err.kind(),
        io::ErrorKind::ConnectionRefused | io::ErrorKind::ConnectionReset
    )
}
