"""The hydraulic cylinder (the spec's `hydraulic_cylinder`): a valve-controlled cylinder on a
revolute joint through its two pins, or driving a prismatic joint directly.

    x, ẋ = (E-38) of θ, θ̇;   (ṡ, s̈, ṗa, ṗb), f = (E-13)-(E-18);   f += stroke stop on [0, l] (E-37);
    τ = J_x f (E-38)

State [s, ṡ, pa, pb]; effort the piston force f_p = Aa pa − Ab pb (E-17); its stroke end is tuned
against M_jj / J_x² at mid-range. With `control.joint_sensors: pistons` its joint reads the
piston position x and ẋ, quantised to the piston resolution. The protocol: vdcgen.plant.actuators.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import ClassVar

from ..chambers import ChamberParams, piston_force, stored_energy
from ..friction import PlantFriction
from ..hydraulic_actuator import (GROUPS, PRESSURES, SCALES, STATE_NAMES, actuator_rates, project_hydraulic,
                                  rest as hold, scaled, with_overrides, without_coulomb)
from ..linkage import CylinderMounts, mechanism, mounts_from_spec
from ..sensors import encoder_step
from ..stops import end_stop_force, stop_energy, stop_gains as tuned
from ..valve import ValveParams

TYPE = "hydraulic_cylinder"
NOUN = "cylinder"
SECTION = "cylinders"
PISTON = True                           # with joint_sensors: pistons its joint reads x, ẋ
EFFORT = ("f_p", "N")
__all__ = ["CylinderParams", "GROUPS", "PRESSURES", "SCALES"]


@dataclass(frozen=True)
class CylinderParams:
    """One hydraulic cylinder of the plant."""
    name: str
    joint: str
    linkage: CylinderMounts          # the pins of the cylinder (E-38), or a FourBarMounts (E-53)
    chambers: ChamberParams
    valve: ValveParams
    friction: PlantFriction = field(default_factory=PlantFriction)
    encoder_step: float = 0.0        # joint-angle quantum [rad] (or m, prismatic); 0: ideal
    type: ClassVar[str] = TYPE


def params(a, joint, sensors, layers, scale) -> CylinderParams:
    """The cylinder of the spec's actuator `a` on `joint`, with the override layers and the scale."""
    linkage = mounts_from_spec(a.geometry, joint)
    c = CylinderParams(a.name, a.joint, linkage, ChamberParams.from_spec(a.hydraulics),
                       ValveParams.from_spec(a.hydraulics.valve))
    c = with_overrides(c, layers)
    step = 0.0
    if joint.lower is not None and joint.upper is not None:
        step = encoder_step(linkage, joint.lower, joint.upper, sensors.piston_resolution)
    return replace(scaled(c, scale), encoder_step=step)


def state(p: CylinderParams) -> tuple[str, ...]:
    return STATE_NAMES


def stop_gains(p: CylinderParams, stops, inertia: float, q: float) -> tuple:
    """(k_x, d_x) of the stroke ends against the piston mass M_jj / J_x² at q (E-37)."""
    jx = float(mechanism(p.linkage).lever(p.linkage, q))
    return tuple(map(float, tuned(stops, inertia / jx ** 2)))


def rates(p: CylinderParams, gains, z, u, q, dq):
    """((ṡ, s̈, ṗa, ṗb), τ) at the joint's q, q̇ (module docstring)."""
    m = mechanism(p.linkage)
    x, xdot = m.piston_position(p.linkage, q), m.piston_velocity(p.linkage, q, dq)       # (E-38), (E-53)
    r, f = actuator_rates(p, z, u, x, xdot)                                             # (E-13)-(E-18)
    kx, dx = gains
    f = f + end_stop_force(x, xdot, 0.0, p.chambers.stroke, kx, dx)                     # (E-37)
    return r, m.joint_effort(p.linkage, q, f)                                           # (E-38), (E-53)


def project(p: CylinderParams, z):
    return project_hydraulic(p, z)                                                      # (E-28)


def effort(p: CylinderParams, z, u):
    """The piston force f_p = Aa pa − Ab pb (E-17)."""
    return piston_force(p.chambers, z[2], z[3])


def rest(p: CylinderParams, tau, q, pressures=None) -> tuple:
    """Spool closed, the pressures holding f = τ / J_x(q)."""
    return hold(p, float(tau / mechanism(p.linkage).lever(p.linkage, q)), pressures)


def sensed(p: CylinderParams, pistons: bool):
    """With piston sensors its joint reads x(θ) and ẋ = J_x θ̇ (E-38)."""
    if not pistons:
        return None
    m = mechanism(p.linkage)
    return (lambda q: m.piston_position(p.linkage, q)), (lambda q, dq: m.lever(p.linkage, q) * dq)


def sensed_step(p: CylinderParams, sensors, pistons: bool) -> float:
    return sensors.piston_resolution if pistons else p.encoder_step


def energy(p: CylinderParams, gains, z, q) -> tuple[float, float]:
    """(the chambers' W_a + W_b (E-16), the stroke stops' spring)."""
    x = mechanism(p.linkage).piston_position(p.linkage, q)
    return (float(stored_energy(p.chambers, z[2], z[3], x)),
            float(stop_energy(x, 0.0, p.chambers.stroke, gains[0])))


def effort_limit(p: CylinderParams):
    return None


def linear(p: CylinderParams, leakage) -> CylinderParams:
    return without_coulomb(p, leakage)
