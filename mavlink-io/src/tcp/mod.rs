//! MAVLink over TCP: a server that takes one client at a time, and a reconnecting client.
//!
//! PX4 connects to its simulator as a TCP client (`quadsitl plant --tcp` serves it);
//! PX4-compatible simulators serve (`quadsitl autopilot --hil tcp:HOST:PORT` connects).

mod client;
mod conn;
mod server;
mod session;

pub use client::TcpClientLink;
pub use server::TcpServerLink;

use std::time::{Duration, Instant};

/// `now + timeout`, with absurd timeouts capped instead of overflowing `Instant`.
fn deadline(timeout: Duration) -> Instant {
    let now = Instant::now();
    now.checked_add(timeout)
        .unwrap_or_else(|| now + Duration::from_secs(3600))
}
