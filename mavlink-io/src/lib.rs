//! MAVLink on the wire, in MAVLink terms only: UDP and TCP endpoints, framing, lockstep
//! bookkeeping and GCS link partners. Knows neither core.

#![warn(missing_docs)]

pub mod codec;
mod error;
pub mod hil;
mod link;
pub mod lockstep;
pub mod signing;
pub mod tcp;
pub mod udp;
pub mod units;
mod wait;
mod wire;

pub use codec::{
    Message, RxStats, Sequencer, Sink, StreamDecoder, UnknownCommand, command_long,
    decode_datagram, decode_datagram_with, encode, encode_with,
};
pub use error::LinkError;
pub use link::Link;
pub use lockstep::{AnswerVerdict, LockstepClient, LockstepServer, SensorVerdict};
/// The `mavlink` crate itself, so every crate uses the one version this crate frames with.
pub use mavlink;
pub use signing::{Signing, parse_key_hex};
pub use tcp::{TcpClientLink, TcpServerLink};
pub use udp::{Direction, MAX_BATCH_BYTES, Tap, UdpLink};
pub use wire::{Received, TxStats};
