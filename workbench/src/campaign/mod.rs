//! Monte Carlo campaigns: N trials of one scenario on a dispersed vehicle, run on all cores,
//! split into shards across machines if need be, and summarised.
//!
//! The library owns everything but the flight: dispersion, seed derivation, sharding, the
//! output files, merging and summaries; the root package flies the trials and parses the
//! command line. Trial k's seed and draw depend on (seed, k) alone.

mod dispersion;
mod error;
mod seed;
mod shard;

pub use dispersion::{Dispersion, Draw, Param};
pub use error::Error;
pub use seed::trial_seed;
pub use shard::Shard;
