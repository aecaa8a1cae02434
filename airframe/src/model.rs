//! The validated airframe: what both cores read.

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

use crate::frames::GRAVITY_MPS2;

/// At most this many rotors (octocopters); fixed so the plant state needs no allocation.
pub const MAX_ROTORS: usize = 8;
/// HIL_ACTUATOR_CONTROLS carries 16 channels.
pub const MAX_CHANNELS: usize = 16;
/// At most this many IMUs (PX4 fuses up to four); fixed so sensor frames need no allocation.
pub const MAX_IMUS: usize = 4;

/// Rotor spin direction seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spin {
    /// Counter-clockwise from above: angular momentum along −z_B, reaction torque yaws the
    /// frame nose-right (+z_B).
    Ccw,
    /// Clockwise from above: angular momentum along +z_B, reaction torque yaws nose-left.
    Cw,
}

impl Spin {
    /// The sign of the rotor's angular momentum along z_B (CCW → −1).
    pub fn momentum_sign(self) -> f64 {
        match self {
            Spin::Ccw => -1.0,
            Spin::Cw => 1.0,
        }
    }

    /// The sign of the rotor's reaction (drag) torque on the frame about z_B (CCW → +1).
    pub fn yaw_torque_sign(self) -> f64 {
        -self.momentum_sign()
    }
}

/// What the vehicle reports itself as (HEARTBEAT type).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleKind {
    Quadrotor,
    Hexarotor,
    Octorotor,
}

/// One rotor: physical name (M1..Mn), hub position in body FRD, spin, HIL channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    pub name: String,
    pub position_m: Vector3<f64>,
    pub spin: Spin,
    /// HIL channel index; PX4's motor number is `channel + 1`.
    pub channel: usize,
}

/// Data every rotor shares: aerodynamic coefficients, inertia, limits and lag. The file's
/// `[rotor]` table is read straight into it (the keys are the field names, with units).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// Thrust coefficient at sea-level ISA density, N/(rad/s)².
    #[serde(rename = "kt_n_per_radps2")]
    pub kt: f64,
    /// Reaction-torque coefficient at sea-level ISA density, N·m/(rad/s)².
    #[serde(rename = "kq_nm_per_radps2")]
    pub kq: f64,
    /// Rotor inertia about its spin axis, kg·m².
    pub jr_kgm2: f64,
    pub diameter_m: f64,
    /// Armed idle speed.
    pub omega_min_radps: f64,
    /// Top speed on a full, unloaded pack.
    pub omega_max_radps: f64,
    /// First-order motor lag time constant.
    pub tau_motor_s: f64,
    /// Rotor-drag coefficient: horizontal force per (m/s) of air-relative velocity per (rad/s)
    /// of rotor speed.
    pub rotor_drag_ns_per_m_rad: f64,
    /// The ESCs report speed, current and voltage (ESC_STATUS on the HIL link, SPEC §3);
    /// `false` for ESCs that report nothing. On when the file does not say.
    #[serde(default = "reports")]
    pub esc_telemetry: bool,
}

fn reports() -> bool {
    true
}

/// Battery pack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    pub cells: u32,
    pub capacity_mah: f64,
    pub internal_resistance_ohm: f64,
    pub drive_efficiency: f64,
    pub avionics_current_a: f64,
}

/// Landing gear and the ground-contact law (spring-damper normal force per point, viscous
/// stick capped by Coulomb friction tangentially).
#[derive(Debug, Clone, PartialEq)]
pub struct Gear {
    pub points_m: Vec<Vector3<f64>>,
    pub stiffness_n_per_m: f64,
    pub damping_ns_per_m: f64,
    pub friction_coeff: f64,
    pub tangential_damping_ns_per_m: f64,
}

/// Switches for every effect beyond the core model; the file's `[effects]` table as it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effects {
    pub rotor_drag: bool,
    pub density_scaling: bool,
    pub ground_effect: bool,
    pub battery: bool,
    pub ground_contact: bool,
    /// The body's aerodynamic damping of rotation (off in a file that does not name it).
    #[serde(default)]
    pub rotational_drag: bool,
}

impl Effects {
    /// Core model only: everything switched off.
    pub const CORE: Effects = Effects {
        rotor_drag: false,
        density_scaling: false,
        ground_effect: false,
        battery: false,
        ground_contact: false,
        rotational_drag: false,
    };
}

/// A validated airframe.
#[derive(Debug, Clone, PartialEq)]
pub struct Airframe {
    pub name: String,
    pub kind: VehicleKind,
    pub mass_kg: f64,
    /// Full inertia tensor about the CG, body FRD axes.
    pub inertia_kgm2: Matrix3<f64>,
    pub linear_drag_n_per_mps: f64,
    /// Aerodynamic damping of rotation per body axis, N·m per rad/s: a torque −c·ω. What
    /// sets a spinning vehicle's yaw rate (Mueller & D'Andrea's 0.5 kg quad: 2.75e-3).
    pub rotational_drag_nm_s_per_rad: Vector3<f64>,
    pub rotor: RotorSpec,
    /// Rotors in physical order M1..Mn.
    pub rotors: Vec<Rotor>,
    pub battery: Battery,
    pub gear: Gear,
    pub effects: Effects,
    /// IMUs on board, 1..=[`MAX_IMUS`], each a gyro and an accelerometer with its own noise
    /// and bias (PX4 SITL flies one).
    pub imu_count: usize,
    /// The autopilot's parameter defaults for this airframe (name, value), by name: what
    /// PX4's airframe files set with `param set-default`. The plant reads none of them; the
    /// autopilot checks each against its parameter table.
    pub param_defaults: Vec<(String, f64)>,
}

impl Airframe {
    /// Number of rotors.
    pub fn rotor_count(&self) -> usize {
        self.rotors.len()
    }

    /// Rotor speed at which the rotors together carry the weight at sea-level density,
    /// out of ground effect: ω_h = √(m·g / (n·kT)).
    pub fn hover_omega_radps(&self) -> f64 {
        self.hover_omega_at_density_ratio(1.0)
    }

    /// Hover rotor speed at air density ρ = ratio·ρ₀ (thrust scales with density).
    pub fn hover_omega_at_density_ratio(&self, density_ratio: f64) -> f64 {
        (self.mass_kg * GRAVITY_MPS2 / (self.rotor_count() as f64 * self.rotor.kt * density_ratio))
            .sqrt()
    }

    /// The combined horizontal drag near hover at density ratio `density_ratio`: the linear
    /// drag plus the rotor drag at the hover speeds, N/(m/s). Near hover both are linear in
    /// the airspeed, so one coefficient carries the two (and no flight can tell them apart).
    pub fn hover_horizontal_drag_n_per_mps(&self, density_ratio: f64) -> f64 {
        let rotor = if self.effects.rotor_drag {
            self.rotor.rotor_drag_ns_per_m_rad
                * self.rotor_count() as f64
                * self.hover_omega_at_density_ratio(density_ratio)
        } else {
            0.0
        };
        self.linear_drag_n_per_mps + rotor
    }

    /// Hover thrust as a fraction of the maximum total thrust (about 0.22 for quad-x).
    pub fn hover_thrust_fraction(&self) -> f64 {
        let max = self.rotor_count() as f64 * self.rotor.kt * self.rotor.omega_max_radps.powi(2);
        self.mass_kg * GRAVITY_MPS2 / max
    }

    /// The physical rotor index (0-based: 0 = M1) driven by HIL channel `channel`.
    pub fn rotor_on_channel(&self, channel: usize) -> Option<usize> {
        self.rotors.iter().position(|r| r.channel == channel)
    }

    /// The physical rotor index driven by PX4 motor number `motor` (1-based, = channel + 1).
    pub fn rotor_for_px4_motor(&self, motor: usize) -> Option<usize> {
        motor
            .checked_sub(1)
            .and_then(|ch| self.rotor_on_channel(ch))
    }

    /// The pack's open-circuit voltage when full (4.2 V per cell).
    pub fn battery_full_voltage_v(&self) -> f64 {
        4.2 * self.battery.cells as f64
    }
}
