//! The fault API: what can be broken on the plant, as plain data applied to the fault state.
//! The plant reads that state each step; nothing here touches the physics directly.

use airframe::MAX_ROTORS;
use nalgebra::Vector3;

use crate::sensors::{SensorFault, SensorFaults};

/// A rotor's health.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum RotorHealth {
    #[default]
    Ok,
    /// The motor stops driving: its command is zero and the rotor spins down.
    Off,
    /// Thrust and torque at a given speed scaled by an efficiency in 0..1 (chipped
    /// propeller, weak motor).
    Degraded(f64),
}

/// Which sensor a sensor fault hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorKind {
    Gyro,
    Accel,
    Mag,
    Baro,
    Gps,
}

/// One change to the plant's faults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// Rotor by physical index (0 = M1).
    Rotor { index: usize, health: RotorHealth },
    /// Every rotor at once.
    AllRotors(RotorHealth),
    Sensor {
        kind: SensorKind,
        fault: SensorFault,
    },
    /// An added wind vector (NED, m/s, toward); zero ends the gust.
    WindGust(Vector3<f64>),
}

/// Why a fault was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultError {
    #[error("rotor index {0} does not exist on this airframe")]
    NoSuchRotor(usize),
    #[error("efficiency {0} is outside 0..1")]
    BadEfficiency(f64),
    #[error("wind gust must be finite")]
    BadGust,
}

/// Every fault in force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FaultState {
    pub rotors: [RotorHealth; MAX_ROTORS],
    pub sensors: SensorFaults,
    pub gust_ned_mps: Vector3<f64>,
}

impl FaultState {
    /// Apply one fault to a vehicle with `rotor_count` rotors; a refused fault changes nothing.
    pub fn apply(&mut self, fault: Fault, rotor_count: usize) -> Result<(), FaultError> {
        let check = |h: RotorHealth| match h {
            RotorHealth::Degraded(e) if !(0.0..=1.0).contains(&e) => {
                Err(FaultError::BadEfficiency(e))
            }
            _ => Ok(h),
        };
        match fault {
            Fault::Rotor { index, health } => {
                if index >= rotor_count {
                    return Err(FaultError::NoSuchRotor(index));
                }
                self.rotors[index] = check(health)?;
            }
            Fault::AllRotors(health) => {
                let h = check(health)?;
                self.rotors[..rotor_count].iter_mut().for_each(|r| *r = h);
            }
            Fault::Sensor { kind, fault } => {
                let s = &mut self.sensors;
                *match kind {
                    SensorKind::Gyro => &mut s.gyro,
                    SensorKind::Accel => &mut s.accel,
                    SensorKind::Mag => &mut s.mag,
                    SensorKind::Baro => &mut s.baro,
                    SensorKind::Gps => &mut s.gps,
                } = fault;
            }
            Fault::WindGust(v) => {
                if !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()) {
                    return Err(FaultError::BadGust);
                }
                self.gust_ned_mps = v;
            }
        }
        Ok(())
    }

    /// Rotor i's (command allowed, efficiency).
    pub fn rotor_effect(&self, i: usize) -> (bool, f64) {
        match self.rotors[i] {
            RotorHealth::Ok => (true, 1.0),
            RotorHealth::Off => (false, 1.0),
            RotorHealth::Degraded(e) => (true, e),
        }
    }
}
