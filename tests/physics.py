"""Reference figures the plant tests compare against: ISA air, hover command, falls.

The airframe numbers come from the same TOML file the plant reads (airframe/airframes/), so
these tests check the plant's physics against its declared airframe, not against copies.
The formulas are SPEC §3's and the brief's: ISA troposphere, thrust = kT·(ρ/1.225)·ω²,
ω = ω_min + u·(ω_max − ω_min) while armed (battery effect disabled), first-order motor lag.
"""

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

# Standard gravity, m/s² (SPEC: the value PX4 and ISA use).
G = 9.80665
# ISA sea-level density, kg/m³: the density at which kT is given.
RHO0 = 1.225


def isa(alt_amsl_m: float) -> tuple[float, float, float]:
    """ISA troposphere at `alt_amsl_m`: (temperature K, pressure Pa, density kg/m³)."""
    temperature_k = 288.15 - 0.0065 * alt_amsl_m
    pressure_pa = 101325.0 * (temperature_k / 288.15) ** 5.25588
    return temperature_k, pressure_pa, pressure_pa / (287.05287 * temperature_k)


@dataclass(frozen=True)
class Airframe:
    """The airframe figures the HIL tests need, read from airframe/airframes/NAME.toml."""

    mass_kg: float
    kt: float
    omega_min: float
    omega_max: float
    tau_motor_s: float
    linear_drag: float
    n_rotors: int

    @classmethod
    def load(cls, repo_root: Path, name: str = "quad-x") -> "Airframe":
        with open(repo_root / "airframe" / "airframes" / f"{name}.toml", "rb") as f:
            doc = tomllib.load(f)
        return cls(
            mass_kg=doc["body"]["mass_kg"],
            kt=doc["rotor"]["kt_n_per_radps2"],
            omega_min=doc["rotor"]["omega_min_radps"],
            omega_max=doc["rotor"]["omega_max_radps"],
            tau_motor_s=doc["rotor"]["tau_motor_s"],
            linear_drag=doc["body"]["linear_drag_n_per_mps"],
            n_rotors=len(doc["rotors"]),
        )

    def hover_omega(self, alt_amsl_m: float) -> float:
        """Rotor speed (rad/s) at which all rotors together carry the weight at that altitude."""
        rho = isa(alt_amsl_m)[2]
        return math.sqrt(self.mass_kg * G / (self.n_rotors * self.kt * rho / RHO0))

    def command(self, omega_radps: float) -> float:
        """The normalized HIL command u (0..1) that asks for `omega_radps` while armed."""
        return (omega_radps - self.omega_min) / (self.omega_max - self.omega_min)

    def hover_command(self, alt_amsl_m: float) -> float:
        """The normalized command that hovers at `alt_amsl_m`."""
        return self.command(self.hover_omega(alt_amsl_m))

    def disarmed_fall(self, alt_amsl_m: float, duration_s: float, dt: float = 1e-4):
        """A fall from rest at hover rotor speed with the rotors commanded to 0 at t = 0.

        Vertical only: gravity, the rotors' thrust decaying through the motor lag
        (ω = ω_hover·e^(−t/τ)), and the body's linear drag. Returns a list of
        (t s, descent m, down speed m/s, specific force up m/s²) every `dt`.
        """
        omega0 = self.hover_omega(alt_amsl_m)

        def accel(t_s, v_mps, z_m):
            rho = isa(alt_amsl_m - z_m)[2]
            omega = omega0 * math.exp(-t_s / self.tau_motor_s)
            thrust = self.n_rotors * self.kt * rho / RHO0 * omega * omega
            return G - (thrust + self.linear_drag * v_mps) / self.mass_kg

        v = z = t = 0.0
        out = [(0.0, 0.0, 0.0, G)]
        for _ in range(round(duration_s / dt)):
            # RK4 on (z, v) with z the descent.
            k1v, k1z = accel(t, v, z), v
            k2v, k2z = accel(t + dt / 2, v + dt / 2 * k1v, z + dt / 2 * k1z), v + dt / 2 * k1v
            k3v, k3z = accel(t + dt / 2, v + dt / 2 * k2v, z + dt / 2 * k2z), v + dt / 2 * k2v
            k4v, k4z = accel(t + dt, v + dt * k3v, z + dt * k3z), v + dt * k3v
            v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            z += dt / 6 * (k1z + 2 * k2z + 2 * k3z + k4z)
            t += dt
            out.append((t, z, v, G - accel(t, v, z)))
        return out


def euler_deg(q_wxyz) -> tuple[float, float, float]:
    """ZYX (roll, pitch, yaw) in degrees of a body→NED quaternion w-x-y-z."""
    w, x, y, z = q_wxyz
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return math.degrees(roll), math.degrees(pitch), math.degrees(yaw)
