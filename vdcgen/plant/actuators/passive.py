"""A passive joint (a moving joint without an actuator, below {G}: a swinging grapple, a free
rotator): no state, its effort the joint's viscous damping, τ = −d θ̇ (the joint's `damping`);
it reads no sensor, takes no command, and rests only where nothing loads it. The protocol:
vdcgen.plant.actuators."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

TYPE = "passive"
NOUN = "passive joint"
SECTION = None
GROUPS: tuple[str, ...] = ()
SCALES: tuple[str, ...] = ()
PRESSURES = None
PISTON = False
EFFORT = ("τ_d", "N m | N")


@dataclass(frozen=True)
class PassiveParams:
    name: str                 # the joint's name (a passive joint has no actuator to name it)
    joint: str
    damping: float            # N m s/rad or N s/m
    type: ClassVar[str] = TYPE


def params_of_joint(joint) -> PassiveParams:
    return PassiveParams(joint.name, joint.name, joint.damping)


def state(p) -> tuple[str, ...]:
    return ()


def stop_gains(p, stops, inertia: float, q: float) -> tuple:
    return ()


def rates(p, gains, z, u, q, dq):
    """((), −d θ̇)"""
    return (), -p.damping * dq


def project(p, z):
    return tuple(z)


def effort(p, z, u):
    return 0.0 * u


def rest(p, tau, q, pressures=None) -> tuple:
    """At rest nothing holds it: the start pose puts it where its load vanishes (vdcgen.sim.preflight)."""
    return ()


def sensed(p, pistons: bool):
    return None


def sensed_step(p, sensors, pistons: bool) -> float:
    return 0.0


def energy(p, gains, z, q) -> tuple[float, float]:
    return 0.0, 0.0


def effort_limit(p):
    return None


def linear(p, leakage):
    return p
