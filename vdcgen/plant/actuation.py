"""What drives the joints of the plant, composed once for both machines: every actuator through
its kind (vdcgen.plant.actuators), then the end stops of the joint limits, and the rates of the
actuator states, for the state layout of vdcgen.plant.layout.

    actuator on joint j:   (ż, τ_j) = its kind's rates(z, u_j, θ_j, θ̇_j)       cylinder (E-38), (E-13)-(E-18),
                                                                              (E-37); motor (E-54); ideal (E-36)
    every limited joint:   τ_j += end stop (E-37)

`joint_efforts` and `project` index y and u entry by entry, so that numpy (the Python plant) and
CasADi SX (the compiled plant) run the same composition; the laws are vdcgen.plant's.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import Any

from .actuators import kind
from .layout import Part, PlantLayout
from .stops import end_stop_force


@dataclass(frozen=True)
class Drive:
    """An actuator in place on its joint: its kind, parameters, state part and the gains of its
    own end stops (its kind's `stop_gains`)."""
    kind: ModuleType
    params: Any
    part: Part
    gains: tuple

    @property
    def joint(self) -> int:
        return self.part.joint


def mount(actuators, stops, inertia, q_mid) -> tuple[PlantLayout, tuple[Drive, ...]]:
    """The layout and the drives of `actuators` (plant parameters in joint order), each one's own
    stops tuned against the joint inertia inertia[j] at q_mid[j]."""
    layout = PlantLayout.of(len(actuators), actuators)
    drives = tuple(Drive(kind(p), p, part, tuple(kind(p).stop_gains(p, stops, float(inertia[j]), float(q_mid[j]))))
                   for j, (p, part) in enumerate(zip(actuators, layout.parts)))
    return layout, drives


def joint_efforts(plant, y, u, q, dq):
    """(τ, rates): the effort of every actuator and end stop at each joint (a list over the joints),
    and the rates of the actuator states in layout order."""
    tau = [0.0 * q[j] for j in range(plant.n)]
    rates = []
    for d in plant.drives:
        j = d.joint
        r, tau[j] = d.kind.rates(d.params, d.gains, d.part.of(y), u[j], q[j], dq[j])
        rates += list(r)
    for j, (lo, hi, ks, ds) in plant.joint_stops.items():
        tau[j] = tau[j] + end_stop_force(q[j], dq[j], lo, hi, ks, ds)                         # (E-37)
    return tau, rates


def project(plant, y) -> list:
    """Π of (E-28), entry by entry: θ, θ̇ as they are, every actuator's state by its kind."""
    parts = [y[i] for i in range(2 * plant.n)]
    for d in plant.drives:
        parts += list(d.kind.project(d.params, d.part.of(y)))
    return parts


def actuator_efforts(plant, y, u) -> list:
    """What each actuator delivers, per joint, in its own coordinate (its kind's `effort`): a
    cylinder's piston force f_p (E-17), a motor's torque τ_m (E-54), an ideal actuator's τ (E-36)."""
    out = [None] * plant.n
    for d in plant.drives:
        out[d.joint] = d.kind.effort(d.params, d.part.of(y), u[d.joint])
    return out
