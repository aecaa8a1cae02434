//! Dispersion: which plant parameters a campaign varies, by how much, and one trial's draw.
//!
//! Relative parameters are scaled by 1 + σ·z; biases are σ·z in their own unit. z is a
//! standard normal truncated at ±2 by redrawing (as `tests/common/flight.rs` `dispersed`
//! does), so no trial flies a 5σ vehicle that says more about the tail than the design.
//! Every draw takes all thirteen z's in one fixed order whatever is dispersed, so a trial's
//! z for one parameter does not change when another is added or its σ changes.

use std::collections::BTreeMap;

use rand_distr::{Distribution as _, StandardNormal};
use serde::{Deserialize, Serialize};

use super::Error;

/// A dispersed parameter. Declaration order is the canonical order (JSON keys, draws).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// Vehicle mass, relative.
    Mass,
    /// Roll inertia, relative.
    Ixx,
    /// Pitch inertia, relative.
    Iyy,
    /// Yaw inertia, relative.
    Izz,
    /// Rotor thrust coefficient, relative.
    Kt,
    /// Rotor drag-torque coefficient, relative.
    Kq,
    /// Motor time constant, relative.
    TauMotor,
    /// Gyroscope bias, rad/s, each axis drawn apart.
    GyroBias,
    /// Accelerometer bias, m/s², each axis drawn apart.
    AccelBias,
}

impl Param {
    /// Every parameter, in canonical order.
    pub const ALL: [Param; 9] = [
        Param::Mass,
        Param::Ixx,
        Param::Iyy,
        Param::Izz,
        Param::Kt,
        Param::Kq,
        Param::TauMotor,
        Param::GyroBias,
        Param::AccelBias,
    ];

    /// The name `--disperse` and the JSON files use.
    pub fn name(self) -> &'static str {
        match self {
            Param::Mass => "mass",
            Param::Ixx => "ixx",
            Param::Iyy => "iyy",
            Param::Izz => "izz",
            Param::Kt => "kt",
            Param::Kq => "kq",
            Param::TauMotor => "tau_motor",
            Param::GyroBias => "gyro_bias",
            Param::AccelBias => "accel_bias",
        }
    }

    /// The parameter called `name`, if any.
    pub fn from_name(name: &str) -> Option<Param> {
        Param::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Whether σ is relative (a factor 1 + σ·z) rather than an absolute bias.
    pub fn is_relative(self) -> bool {
        !matches!(self, Param::GyroBias | Param::AccelBias)
    }
}

/// The σ of each dispersed parameter; a parameter absent is not dispersed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BTreeMap<Param, f64>", into = "BTreeMap<Param, f64>")]
pub struct Dispersion {
    sigmas: BTreeMap<Param, f64>,
}

impl Default for Dispersion {
    /// The campaign without `--disperse`: mass ±15 %, each inertia ±25 %, thrust ±20 % (1σ).
    fn default() -> Self {
        let sigmas = [
            (Param::Mass, 0.15),
            (Param::Ixx, 0.25),
            (Param::Iyy, 0.25),
            (Param::Izz, 0.25),
            (Param::Kt, 0.20),
        ];
        Dispersion {
            sigmas: sigmas.into_iter().collect(),
        }
    }
}

impl Dispersion {
    /// Nothing dispersed: every trial flies the nominal vehicle.
    pub fn none() -> Self {
        Dispersion {
            sigmas: BTreeMap::new(),
        }
    }

    /// Parses `NAME=σ,NAME=σ,…` (or `none`), refusing unknown and repeated names and σ that
    /// are negative, not finite, or (relative) 0.5 or more.
    pub fn parse(text: &str) -> Result<Self, Error> {
        if text.trim() == "none" {
            return Ok(Dispersion::none());
        }
        let mut sigmas = BTreeMap::new();
        for entry in text.split(',').map(str::trim) {
            let (name, value) = entry
                .split_once('=')
                .ok_or_else(|| Error::MalformedDispersion(entry.to_string()))?;
            let (name, value) = (name.trim(), value.trim());
            let param = Param::from_name(name).ok_or_else(|| Error::UnknownParameter {
                name: name.to_string(),
                known: known_names(),
            })?;
            let sigma = value.parse::<f64>().map_err(|_| Error::BadSigma {
                name: name.to_string(),
                value: value.to_string(),
                why: "σ is not a number",
            })?;
            check_sigma(param, sigma)?;
            if sigmas.insert(param, sigma).is_some() {
                return Err(Error::DuplicateParameter(name.to_string()));
            }
        }
        Ok(Dispersion { sigmas })
    }

    /// The σ of `param` (0 when it is not dispersed).
    pub fn sigma(&self, param: Param) -> f64 {
        self.sigmas.get(&param).copied().unwrap_or(0.0)
    }

    /// The draw of the trial seeded with `trial_seed`.
    pub fn draw(&self, trial_seed: u64) -> Draw {
        let mut rng = super::seed::dispersion_rng(trial_seed);
        // One statement per parameter, in canonical order: the order of the z's is part of
        // every stored campaign's meaning.
        let mut factor = |p: Param| 1.0 + self.sigma(p) * truncated_normal(&mut rng);
        let mass_factor = factor(Param::Mass);
        let ixx_factor = factor(Param::Ixx);
        let iyy_factor = factor(Param::Iyy);
        let izz_factor = factor(Param::Izz);
        let kt_factor = factor(Param::Kt);
        let kq_factor = factor(Param::Kq);
        let tau_motor_factor = factor(Param::TauMotor);
        // An undispersed bias is +0.0: σ·z with σ = 0 would be −0.0 for half the trials.
        let mut bias = |p: Param| {
            [(); 3].map(|()| match (self.sigma(p), truncated_normal(&mut rng)) {
                (0.0, _) => 0.0,
                (sigma, z) => sigma * z,
            })
        };
        let gyro_bias_radps = bias(Param::GyroBias);
        let accel_bias_mps2 = bias(Param::AccelBias);
        Draw {
            mass_factor,
            ixx_factor,
            iyy_factor,
            izz_factor,
            kt_factor,
            kq_factor,
            tau_motor_factor,
            gyro_bias_radps,
            accel_bias_mps2,
        }
    }
}

impl TryFrom<BTreeMap<Param, f64>> for Dispersion {
    type Error = Error;

    fn try_from(sigmas: BTreeMap<Param, f64>) -> Result<Self, Error> {
        for (&param, &sigma) in &sigmas {
            check_sigma(param, sigma)?;
        }
        Ok(Dispersion { sigmas })
    }
}

impl From<Dispersion> for BTreeMap<Param, f64> {
    fn from(dispersion: Dispersion) -> Self {
        dispersion.sigmas
    }
}

/// One trial's plant: factors on the nominal values, biases added to the sensors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Draw {
    /// Vehicle mass ×.
    pub mass_factor: f64,
    /// Roll inertia ×.
    pub ixx_factor: f64,
    /// Pitch inertia ×.
    pub iyy_factor: f64,
    /// Yaw inertia ×.
    pub izz_factor: f64,
    /// Rotor thrust coefficient ×.
    pub kt_factor: f64,
    /// Rotor drag-torque coefficient ×.
    pub kq_factor: f64,
    /// Motor time constant ×.
    pub tau_motor_factor: f64,
    /// Gyroscope bias, body FRD, rad/s.
    pub gyro_bias_radps: [f64; 3],
    /// Accelerometer bias, body FRD, m/s².
    pub accel_bias_mps2: [f64; 3],
}

impl Draw {
    /// The vehicle as designed.
    pub const NOMINAL: Draw = Draw {
        mass_factor: 1.0,
        ixx_factor: 1.0,
        iyy_factor: 1.0,
        izz_factor: 1.0,
        kt_factor: 1.0,
        kq_factor: 1.0,
        tau_motor_factor: 1.0,
        gyro_bias_radps: [0.0; 3],
        accel_bias_mps2: [0.0; 3],
    };
}

fn check_sigma(param: Param, sigma: f64) -> Result<(), Error> {
    let why = if !sigma.is_finite() {
        "σ is not a finite number"
    } else if sigma < 0.0 {
        "σ is negative"
    } else if param.is_relative() && sigma >= 0.5 {
        // z reaches −2, and 1 − 2σ must stay a physical (positive) factor.
        "a relative σ must be below 0.5 (the factor 1 − 2σ must stay positive)"
    } else {
        return Ok(());
    };
    Err(Error::BadSigma {
        name: param.name().to_string(),
        value: sigma.to_string(),
        why,
    })
}

fn known_names() -> String {
    Param::ALL.map(Param::name).join(", ")
}

/// A standard normal truncated to [−2, 2] by redrawing.
fn truncated_normal(rng: &mut rand_pcg::Pcg64Mcg) -> f64 {
    loop {
        let z: f64 = StandardNormal.sample(rng);
        if z.abs() <= 2.0 {
            return z;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(text: &str) -> String {
        Dispersion::parse(text).unwrap_err().to_string()
    }

    #[test]
    fn parses_names_and_sigmas() {
        let d = Dispersion::parse("mass=0.1, gyro_bias=0.002,tau_motor=0.3").unwrap();
        assert_eq!(d.sigma(Param::Mass), 0.1);
        assert_eq!(d.sigma(Param::GyroBias), 0.002);
        assert_eq!(d.sigma(Param::TauMotor), 0.3);
        assert_eq!(d.sigma(Param::Kt), 0.0);
        assert_eq!(Dispersion::parse("none").unwrap(), Dispersion::none());
    }

    #[test]
    fn refuses_bad_entries_naming_them() {
        let unknown = refusal("mass=0.1,thrust=0.2");
        assert!(unknown.contains("'thrust'") && unknown.contains("tau_motor, gyro_bias"));
        assert!(refusal("mass=-0.1").contains("mass=-0.1: σ is negative"));
        assert!(refusal("kt=NaN").contains("kt=NaN: σ is not a finite"));
        assert!(refusal("kt=inf").contains("not a finite"));
        assert!(refusal("kt=abc").contains("kt=abc: σ is not a number"));
        assert!(refusal("ixx=0.5").contains("below 0.5"));
        assert!(refusal("mass=0.1,mass=0.2").contains("'mass' is given twice"));
        assert!(refusal("mass").contains("'mass' is not NAME=σ"));
        assert!(refusal("").contains("'' is not NAME=σ"));
        // A bias is absolute: 0.5 rad/s is large but not unphysical.
        assert!(Dispersion::parse("gyro_bias=0.5").is_ok());
    }

    #[test]
    fn the_json_form_is_checked_too() {
        let json = serde_json::to_string(&Dispersion::default()).unwrap();
        assert_eq!(
            json,
            r#"{"mass":0.15,"ixx":0.25,"iyy":0.25,"izz":0.25,"kt":0.2}"#
        );
        assert_eq!(
            serde_json::from_str::<Dispersion>(&json).unwrap(),
            Dispersion::default()
        );
        assert!(serde_json::from_str::<Dispersion>(r#"{"mass":-1.0}"#).is_err());
    }

    #[test]
    fn draws_are_truncated_at_two_sigma() {
        let d = Dispersion::parse("mass=0.1,accel_bias=0.05").unwrap();
        let draws: Vec<Draw> = (0..20_000).map(|seed| d.draw(seed)).collect();
        let mass: Vec<f64> = draws.iter().map(|d| d.mass_factor).collect();
        let accel: Vec<f64> = draws.iter().flat_map(|d| d.accel_bias_mps2).collect();
        assert!(mass.iter().all(|m| (0.8..=1.2).contains(m)));
        assert!(accel.iter().all(|a| a.abs() <= 0.1));
        // Truncation, not clipping: the tail up to 2σ is there, and nothing piles up at it.
        let beyond_1_9 = mass.iter().filter(|m| (*m - 1.0).abs() > 0.19).count();
        assert!((100..600).contains(&beyond_1_9), "{beyond_1_9} beyond 1.9σ");
        // A normal truncated at ±2 has σ·0.880.
        let n = mass.len() as f64;
        let sd = (mass.iter().map(|m| (m - 1.0).powi(2)).sum::<f64>() / n).sqrt();
        assert!((sd - 0.088).abs() < 0.002, "sd {sd}");
        assert!(
            draws
                .iter()
                .all(|d| d.kt_factor == 1.0 && d.gyro_bias_radps == [0.0; 3])
        );
    }

    #[test]
    fn a_draw_is_reproducible_and_its_z_do_not_depend_on_what_else_is_dispersed() {
        let narrow = Dispersion::parse("mass=0.1").unwrap();
        let wide = Dispersion::parse("mass=0.2,kt=0.1,gyro_bias=0.01").unwrap();
        for seed in [0, 1, 0xdead_beef] {
            assert_eq!(narrow.draw(seed), narrow.draw(seed));
            let (a, b) = (narrow.draw(seed), wide.draw(seed));
            assert!(((b.mass_factor - 1.0) - 2.0 * (a.mass_factor - 1.0)).abs() < 1e-12);
        }
        assert_ne!(narrow.draw(1), narrow.draw(2));
    }
}
