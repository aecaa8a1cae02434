//! The 3-D view's edges (the `viewer` crate serves the page): `quadsitl view LOG…` replays
//! logs ([`replay`]), `sitl --view` shows the running vehicle ([`live`]). Here only the
//! project's own types are turned into the viewer's.

pub mod join;
pub mod live;
pub mod log_scene;
pub mod plan;
pub mod plan_fetch;
pub mod replay;
pub mod truth_pace;

use airframe::frames::Geodetic;
use viewer::{RotorModel, VehicleModel};

/// The port a view serves on when none is given: 8600 + instance.
pub const BASE_PORT: u16 = 8600;

/// What the page draws of a vehicle flying `airframe`.
pub fn vehicle_model(system_id: u8, airframe: &airframe::Airframe) -> VehicleModel {
    VehicleModel {
        system_id,
        airframe: airframe.name.clone(),
        rotors: airframe
            .rotors
            .iter()
            .map(|r| RotorModel {
                name: r.name.clone(),
                position_frd_m: [r.position_m.x, r.position_m.y, r.position_m.z],
                clockwise: r.spin == airframe::Spin::Cw,
                diameter_m: airframe.rotor.diameter_m,
            })
            .collect(),
    }
}

/// A live page's home, as the page tells it to the launchers that join it.
pub fn page_home(home: &Geodetic) -> viewer::Home {
    viewer::Home {
        lat_deg: home.lat_deg,
        lon_deg: home.lon_deg,
        alt_amsl_m: home.alt_amsl_m,
    }
}

/// Each rotor's HIL channel, in the model's rotor order (how motor commands and ESC
/// readings, which are by channel, are put in the page's order).
pub fn rotor_channels(airframe: &airframe::Airframe) -> Vec<usize> {
    airframe.rotors.iter().map(|r| r.channel).collect()
}
