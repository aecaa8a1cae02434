//! The one error type of this crate.

use std::io;
use std::net::SocketAddr;

/// What went wrong on a link, and where.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// A socket could not be bound or listened on at this address.
    #[error("cannot bind {addr}: {source}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// The OS error.
        source: io::Error,
    },
    /// A socket operation failed.
    #[error("socket error: {0}")]
    Io(#[from] io::Error),
    /// `send` was called before any peer wrote to the link and no remote was configured.
    #[error("no peer to send to yet")]
    NoPeer,
    /// A TCP link was asked to send while it has no connected stream, or to another address.
    #[error("TCP link not connected to {0}")]
    NotConnected(SocketAddr),
    /// A signing key was not 64 hexadecimal digits.
    #[error("signing key must be 64 hex digits (32 bytes)")]
    BadKey,
}
