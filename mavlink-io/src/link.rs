//! Any of the three transports behind one type, for edges that take whichever the user chose.

use std::net::SocketAddr;
use std::time::Duration;

use mavlink::MavHeader;

use crate::codec::{Message, RxStats, Sequencer};
use crate::error::LinkError;
use crate::signing::Signing;
use crate::tcp::{TcpClientLink, TcpServerLink};
use crate::udp::UdpLink;
use crate::wire::{Received, TxStats};

/// A UDP socket, a TCP server or a TCP client, all with the same receive/send shape.
#[derive(Debug)]
pub enum Link {
    /// One UDP socket (the default for every port).
    Udp(UdpLink),
    /// A TCP server (the plant with `--tcp`, what PX4 connects to).
    TcpServer(TcpServerLink),
    /// A TCP client (the autopilot with `--hil tcp:HOST:PORT`).
    TcpClient(TcpClientLink),
}

/// Calls the same method on whichever transport this is.
macro_rules! each {
    ($self:expr, $link:ident => $body:expr) => {
        match $self {
            Link::Udp($link) => $body,
            Link::TcpServer($link) => $body,
            Link::TcpClient($link) => $body,
        }
    };
}

impl Link {
    /// Waits up to `timeout`, then hands every frame that arrived to `out` with its source.
    pub fn poll(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        each!(self, l => l.poll(timeout, out))
    }

    /// Like [`poll`](Self::poll), but UDP reads one datagram at most (see
    /// [`UdpLink::poll_one`]); TCP reads as `poll` does, a stream has no datagrams.
    pub fn poll_one(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        match self {
            Link::Udp(l) => l.poll_one(timeout, out),
            Link::TcpServer(l) => l.poll(timeout, out),
            Link::TcpClient(l) => l.poll(timeout, out),
        }
    }

    /// Like [`poll_one`](Self::poll_one), but UDP ends the wait on time (see
    /// [`UdpLink::poll_one_on_time`]); TCP waits as `poll_one` does.
    pub fn poll_one_on_time(
        &mut self,
        timeout: Duration,
        out: &mut impl FnMut(SocketAddr, MavHeader, Message),
    ) -> Result<usize, LinkError> {
        match self {
            Link::Udp(l) => l.poll_one_on_time(timeout, out),
            _ => self.poll_one(timeout, out),
        }
    }

    /// The UDP link this is, if it is one.
    pub fn as_udp(&self) -> Option<&UdpLink> {
        match self {
            Link::Udp(l) => Some(l),
            _ => None,
        }
    }

    /// One frame with its source, waiting up to `timeout`.
    pub fn recv(&mut self, timeout: Duration) -> Result<Option<Received>, LinkError> {
        each!(self, l => l.recv(timeout))
    }

    /// Sends `msg` to the link's partner (UDP: or its configured remote).
    pub fn send(&mut self, msg: &Message) -> Result<(), LinkError> {
        each!(self, l => l.send(msg))
    }

    /// Sends `msg` to `to` (over TCP, `to` must be the connected peer).
    pub fn send_to(&mut self, to: SocketAddr, msg: &Message) -> Result<(), LinkError> {
        each!(self, l => l.send_to(to, msg))
    }

    /// Sends `msgs` to `to` together: UDP packs them into as few datagrams as fit, TCP
    /// writes them at once.
    pub fn send_batch_to(&mut self, to: SocketAddr, msgs: &[Message]) -> Result<(), LinkError> {
        each!(self, l => l.send_batch_to(to, msgs))
    }

    /// The peer this link pairs with: UDP's first writer, or TCP's connected peer.
    pub fn partner(&self) -> Option<SocketAddr> {
        each!(self, l => l.partner())
    }

    /// Counters of what arrived.
    pub fn rx_stats(&self) -> &RxStats {
        each!(self, l => l.rx_stats())
    }

    /// Counters of what was sent.
    pub fn tx_stats(&self) -> &TxStats {
        each!(self, l => l.tx_stats())
    }

    /// The link's header stamp.
    pub fn sequencer(&self) -> &Sequencer {
        each!(self, l => l.sequencer())
    }

    /// Turns signing on or off (see [`Signing`]).
    pub fn set_signing(&mut self, signing: Option<Signing>) {
        each!(self, l => l.set_signing(signing))
    }

    /// Whether unknown commands addressed to us get an UNSUPPORTED ACK (default on).
    pub fn set_refuse_unknown_commands(&mut self, on: bool) {
        each!(self, l => l.set_refuse_unknown_commands(on))
    }
}

impl From<UdpLink> for Link {
    fn from(link: UdpLink) -> Self {
        Self::Udp(link)
    }
}

impl From<TcpServerLink> for Link {
    fn from(link: TcpServerLink) -> Self {
        Self::TcpServer(link)
    }
}

impl From<TcpClientLink> for Link {
    fn from(link: TcpClientLink) -> Self {
        Self::TcpClient(link)
    }
}
