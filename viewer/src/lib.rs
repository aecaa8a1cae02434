//! The 3-D view of a flight in the browser: an HTTP server with one WebSocket (axum, on a
//! tokio runtime in its own thread, so nothing here ever runs on a lockstep path) serving one
//! page, its three.js bundle committed beside it.
//!
//! What the page draws is described in this crate's own types ([`scene`]), in the project's
//! conventions: NED inertial and FRD body, metres, radians, quaternions `[w, x, y, z]` body
//! to NED. The page converts NED to the screen once (`web/ned.js`). A replay hands the whole
//! flight to the page at start; a live view publishes each vehicle's latest state into a
//! [`LiveFeed`], which the server sends on at the page's rate, so a fast simulation is
//! decimated here and never waits for a browser.

pub mod live;
pub mod page;
pub mod scene;
pub mod server;

pub use live::LiveFeed;
pub use scene::{
    Event, EventKind, FenceOutline, Home, Mission, PageConfig, PageKind, Publish, RotorModel,
    Sample, Scene, Track, VehicleMission, VehicleModel,
};
pub use server::{Content, ViewError, ViewServer};
