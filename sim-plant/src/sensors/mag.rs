//! Magnetometer: the Earth's field at home rotated into the body, plus white noise. The
//! field is constant: over a SITL flight's few kilometres it changes by well under the noise.

use nalgebra::{UnitQuaternion, Vector3};

use super::config::{MagConfig, MagField};
use crate::rng::{self, Rng};

/// Garbage spans ±4 gauss, an HMC5883/IST8310-class part's smallest full scale.
pub(crate) const GARBAGE_RANGE_GAUSS: f64 = 4.0;

/// The magnetometer's field and noise state.
#[derive(Debug, Clone)]
pub(crate) struct Mag {
    field_ned_gauss: Vector3<f64>,
    noise_gauss: f64,
    rng: Rng,
}

impl Mag {
    /// A magnetometer in the field `field`.
    pub(crate) fn new(config: MagConfig, field: MagField, rng: Rng) -> Self {
        Self {
            field_ned_gauss: field.ned_gauss(),
            noise_gauss: config.noise_gauss,
            rng,
        }
    }

    /// The reading at `attitude` (body → NED), gauss, body FRD.
    pub(crate) fn sample(&mut self, attitude: &UnitQuaternion<f64>) -> Vector3<f64> {
        let body = attitude.inverse_transform_vector(&self.field_ned_gauss);
        if self.noise_gauss > 0.0 {
            body + self.noise_gauss * rng::normal3(&mut self.rng)
        } else {
            body
        }
    }
}
