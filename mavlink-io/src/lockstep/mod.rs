//! Lockstep bookkeeping for the HIL link (SPEC §3), with no sockets and no clock inside:
//! the plant's side decides when to advance and resend, the autopilot's side when to step.

mod client;
mod server;

pub use client::{ClientCounters, LockstepClient, SensorVerdict};
pub use server::{AnswerVerdict, LockstepServer, RESEND_AFTER, ServerCounters};
