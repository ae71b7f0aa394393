"""The plant's actuator kinds: one module per kind, registered in KINDS by the spec's `type`.

Nothing else in the plant, the simulation or the analysis asks which kind an actuator is: each
looks up `kind(p)` (`KINDS[p.type]`) and calls the protocol below. A kind's module composes the
laws of vdcgen.plant (valve, chambers, friction, linkage, stops, ideal_actuator); it holds no law
of its own beyond its kinematics. A new kind is one module here and one entry in KINDS (and its
parser in vdcgen.spec.parse.actuators, its control in vdcgen.controller.actuators).

The protocol (module-level names; `p` its plant parameters, `z` its state entries as a tuple,
`gains` what `stop_gains` gave; every function of z, u, q, q̇ is written over `vdcgen.mathops`, so
numpy (the Python plant) and CasADi SX (the compiled plant) run the same code):

    TYPE                         the spec's `type` ("hydraulic_cylinder", ...); p.type is the same
    NOUN                         what a message calls one ("cylinder")
    SECTION                      its per-actuator override key ("cylinders": {name: {...}}), or None
    GROUPS                       the override groups that apply to every actuator of the kind
    SCALES                       the PlantScale factors (friction, valve, beta) that act on it
    PRESSURES                    where pa, pb sit in its state: (i_a, i_b), or None (no chambers)
    PISTON                       with `control.joint_sensors: pistons` its joint reads a piston
    EFFORT                       (name, unit) of what it delivers, for records and plots ("f_p", "N")

    params(a, joint, sensors, layers, scale) → p
                                 from the spec's actuator a on its joint (vdcgen.spec.schema), the
                                 SensorParams, the override layers [(mapping, key path)] in order
                                 (groups, then its own section) and the PlantScale
    state(p) → names             its state entries (in the plant state y, after θ, θ̇, in joint order)
    stop_gains(p, stops, inertia, q) → gains
                                 its own end stops (E-37) tuned against the joint's inertia at q
    rates(p, gains, z, u, q, dq) → (rates of z, τ)
                                 its state's rates and the effort on its joint, its own stops included
    project(p, z) → z            Π of (E-28) on its state
    effort(p, z, u)              what it delivers in its own coordinate (piston force, motor
                                 torque, joint effort): the plant's `effort` output
    rest(p, tau, q, pressures=None) → z
                                 at rest delivering τ at q (HoldingError if it cannot);
                                 `pressures(p, f)` → (pa, pb) picks the chamber pressures
    sensed(p, pistons) → None | (position(q), rate(q, dq))
                                 what its joint's q, q̇ inputs read when not the joint's own q, q̇
                                 (`control.joint_sensors: pistons` on a cylinder)
    sensed_step(p, sensors, pistons) → quantum of that reading [rad, m]
    energy(p, gains, z, q) → (stored, stops) [J]
    effort_limit(p) → the command's limit (an ideal actuator's), None for a valve command
    linear(p, leakage) → p       for the linear model: Coulomb and Stribeck friction off, the
                                 leakage cl → leakage(cl) (vdcgen.analysis.linearisation)
"""
from __future__ import annotations

from types import ModuleType

from . import hydraulic_cylinder, hydraulic_motor, ideal, passive

# the spec's actuator types, and `passive`: what the plant puts on a moving joint without an actuator
KINDS: dict[str, ModuleType] = {m.TYPE: m for m in (hydraulic_cylinder, hydraulic_motor, ideal, passive)}


def kind(p) -> ModuleType:
    """The module of the kind of `p` (a plant actuator's parameters or a spec's actuator)."""
    return KINDS[p.type]


def hydraulic(p) -> bool:
    """`p` has chambers (pa, pb): a valve command, pressure transmitters."""
    return kind(p).PRESSURES is not None
