//! The engineer's tools as a library (SPEC §1): plots of flights and campaigns, Monte Carlo
//! campaigns behind a trial-runner trait, and the control design of `analyze` (trim,
//! linearization, LQR, discretization) on the plant's own equations of motion, and the
//! format of the controllers' test vectors. The root package parses the command line and
//! calls in here; nothing here knows MAVLink, and the autopilot never depends on this crate
//! (it reads the gain files written here).

pub mod analysis;
pub mod campaign;
pub mod ident;
pub mod plot;
pub mod vectors;
