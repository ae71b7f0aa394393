"""The ideal actuator (the spec's `ideal`): a torque or force source on its joint, saturated,
optionally lagged (E-36). State [e] when lagged, none otherwise; effort the delivered τ; its
joint reads a 20-bit encoder (`joint_resolution`; a prismatic one `piston_resolution`). It has no
overrides of its own: of the scale only payload_mass acts on a machine of ideal actuators. The
protocol: vdcgen.plant.actuators."""
from __future__ import annotations

from ..ideal_actuator import IdealParams, delivered_effort, effort_rate

TYPE = "ideal"
NOUN = "ideal actuator"
SECTION = None
GROUPS: tuple[str, ...] = ()
SCALES: tuple[str, ...] = ()
PRESSURES = None
PISTON = False                          # its joint reads no piston
EFFORT = ("τ", "N m | N")
__all__ = ["IdealParams"]


def params(a, joint, sensors, layers, scale) -> IdealParams:
    step = sensors.joint_resolution if joint.type == "revolute" else sensors.piston_resolution
    return IdealParams(a.name, a.joint, a.effort_limit, a.time_constant, step)


def state(p: IdealParams) -> tuple[str, ...]:
    return ("effort",) if p.lagged else ()


def stop_gains(p: IdealParams, stops, inertia: float, q: float) -> tuple:
    return ()


def _effort(p: IdealParams, z):
    return z[0] if p.lagged else None


def rates(p: IdealParams, gains, z, u, q, dq):
    """((ė,) or (), τ)   (E-36)"""
    e = _effort(p, z)
    return ((effort_rate(p, e, u),) if p.lagged else ()), delivered_effort(p, e, u)


def project(p: IdealParams, z):
    return tuple(z)


def effort(p: IdealParams, z, u):
    """τ = sat(u), or the lag's e (E-36)."""
    return delivered_effort(p, _effort(p, z), u)


def rest(p: IdealParams, tau, q, pressures=None) -> tuple:
    """The lag delivering τ."""
    return (float(tau),) if p.lagged else ()


def sensed(p: IdealParams, pistons: bool):
    return None


def sensed_step(p: IdealParams, sensors, pistons: bool) -> float:
    return p.encoder_step


def energy(p: IdealParams, gains, z, q) -> tuple[float, float]:
    return 0.0, 0.0


def effort_limit(p: IdealParams):
    return p.effort_limit


def linear(p: IdealParams, leakage) -> IdealParams:
    return p
