"""The hydraulic motor (the spec's `hydraulic_motor`): a valve-controlled rotary motor on a
revolute joint, its shaft turning `ratio` radians per radian of the joint (a slew drive, a gear),
its chambers (with their lines) of constant volume (E-54):

    x = r θ,   ẋ = r θ̇                                  the shaft angle
    (ṡ, s̈) = (E-15);   Qa, Qb = (E-13), (E-14)           the valve, as a cylinder's
    ṗa = β (Qa − D ẋ − QL) / Va0,   ṗb = β (Qb + D ẋ + QL) / Vb0      (Qa into A, Qb into B)
    τ_m = D (pa − pb),   τ = r (τ_m − F(ẋ))              F (E-18) at the shaft          (E-54)

State [s, ṡ, pa, pb]; effort τ_m, the hydraulic torque at the shaft [N m]; no stroke: only the
joint's own limits stop it (E-37). Its joint reads its encoder (20 bits, `joint_resolution`), with
or without piston sensors: a motor has no piston.

Friction at the shaft, by default in proportion to the stall torque T_s = D (pS − pR):
Coulomb 2 %, breakaway 3 %, viscous 2e-4 T_s per rad/s, Stribeck velocity 1 rad/s, tanh width
0.1 rad/s (representative of vane and radial-piston motors; `motors: {name: {friction: ...}}`
sets them). Overrides: `motors: {name: {friction, hydraulics, valve}}`, hydraulics with
`displacement` (D) for Aa, Ab; the group keys friction, hydraulics, valve are the cylinders'.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..chambers import ChamberParams, constant_volume_energy, constant_volumes, piston_force
from ..friction import PlantFriction
from ..hydraulic_actuator import (PRESSURES, SCALES, STATE_NAMES, project_hydraulic, rest as hold, scaled,
                                  valve_chamber_rates, with_overrides, without_coulomb)
from ..valve import ValveParams

TYPE = "hydraulic_motor"
NOUN = "motor"
SECTION = "motors"
PISTON = False                          # a motor has no piston: its joint reads its encoder
GROUPS: tuple[str, ...] = ()            # friction in N m at its shaft: not the cylinders' groups
EFFORT = ("τ_m", "N m")
HYDRAULICS = {"aliases": {"displacement": ("Aa", "Ab")}, "hidden": ("Aa", "Ab", "stroke")}
__all__ = ["MotorParams", "PRESSURES", "SCALES"]


@dataclass(frozen=True)
class MotorParams:
    """One hydraulic motor of the plant: chambers with Aa = Ab = D and no stroke."""
    name: str
    joint: str
    ratio: float                     # r, shaft rad per joint rad
    chambers: ChamberParams
    valve: ValveParams
    friction: PlantFriction          # at the shaft: N m, N m s/rad, rad/s
    encoder_step: float = 0.0        # joint-angle quantum [rad]; 0: ideal
    type: ClassVar[str] = TYPE

    @property
    def displacement(self) -> float:
        return self.chambers.Aa


def default_friction(c: ChamberParams) -> PlantFriction:
    """The shaft friction in proportion to the stall torque D (pS − pR) (module docstring)."""
    stall = c.Aa * (c.p_supply - c.p_return)
    return PlantFriction(coulomb=0.02 * stall, viscous=2e-4 * stall, static=0.03 * stall,
                         stribeck_velocity=1.0, smoothing_velocity=0.1)


def params(a, joint, sensors, layers, scale) -> MotorParams:
    """The motor of the spec's actuator `a` on `joint`, with the override layers and the scale."""
    chambers = ChamberParams.from_spec(a.hydraulics)
    m = MotorParams(a.name, a.joint, a.hydraulics.ratio, chambers, ValveParams.from_spec(a.hydraulics.valve),
                    default_friction(chambers), sensors.joint_resolution)
    return scaled(with_overrides(m, layers, HYDRAULICS), scale)


def state(p: MotorParams) -> tuple[str, ...]:
    return STATE_NAMES


def stop_gains(p: MotorParams, stops, inertia: float, q: float) -> tuple:
    return ()                        # no stroke


def rates(p: MotorParams, gains, z, u, q, dq):
    """((ṡ, s̈, ṗa, ṗb), τ) at the joint's q, q̇   (E-54)"""
    xdot = p.ratio * dq                                                                 # (E-54)
    r, torque = valve_chamber_rates(p, z, u, xdot, *constant_volumes(p.chambers))      # (E-13)-(E-18), (E-54)
    return r, p.ratio * torque                                                          # (E-54)


def project(p: MotorParams, z):
    return project_hydraulic(p, z)                                                      # (E-28)


def effort(p: MotorParams, z, u):
    """The hydraulic torque at the shaft τ_m = D (pa − pb) (E-54)."""
    return piston_force(p.chambers, z[2], z[3])


def rest(p: MotorParams, tau, q, pressures=None) -> tuple:
    """Spool closed, the pressures holding τ_m = τ / r."""
    return hold(p, float(tau) / p.ratio, pressures)


def sensed(p: MotorParams, pistons: bool):
    return None


def sensed_step(p: MotorParams, sensors, pistons: bool) -> float:
    return p.encoder_step


def energy(p: MotorParams, gains, z, q) -> tuple[float, float]:
    """(the chambers' (Va0 pa² + Vb0 pb²)/(2β) (E-54), no stops of its own)."""
    return float(constant_volume_energy(p.chambers, z[2], z[3])), 0.0


def effort_limit(p: MotorParams):
    return None


def linear(p: MotorParams, leakage) -> MotorParams:
    return without_coulomb(p, leakage)
