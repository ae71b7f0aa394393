"""What the linear model leaves out, and on which side of the valve's switch it sits
(docs/zwidth.md, Method). Each choice is made here and nowhere else.

- Coulomb and Stribeck friction (E-18) off in the plant (coulomb = static = 0, viscous kept), the
  contact's friction along X (E-27) off (μ = 0), and the controller's Coulomb compensation
  θ̂_f,1 = 0 (E-19). Their tanh, 1 mm/s wide, has a slope at rest of ≈ 2e6 N s/m (plant) and
  Fc/1e-3 (compensation): linearised it would stand for an enormous damping or stiffness, whose
  describing-function gain vanishes for any oscillation larger than that band. Without them the
  model is conservative: it keeps only the damping that acts at every amplitude.
- The adaptation is frozen: every clamped block of the controller state (θ̂ of every object,
  θ̂_f, θ̂_d, θ̂_v; controller/layout.py) is a constant parameter at its initial value, and
  `started` = 1. With ρ ≠ 0 the θ̂ are integrators (eigenvalues at 1) of the slow adaptation, not
  of the loop under test.
- The supervision (E-44)-(E-46) is at rest: every sample plausible (the holds copy the samples and
  add eigenvalues at 0), the recovery ramp at 1, the slew limit inactive, the gains in use equal
  to the evaluated parameters (held constant, like θ̂). Its nonlinear actions (a held glitch, the
  ramp, the slew limit, a blend in progress) are not in the linear model.
- The side of the valve: (E-14) and the controller's inversion (E-21) switch with the sign of the
  spool and of uf_r. At an equilibrium the spool sits open just enough to feed the leakage
  QL = cl (pa − pb), so the sign of cl·(pa − pb) picks the branch. `side = −1` flips the plant's and
  the controller's leakage, which puts every spool on its other edge at the same pressures;
  the analysis takes the worse of the two sides. A leakage of 0 is replaced by LEAKAGE_FLOOR so
  that the spool never sits exactly on the switch. A machine without hydraulic actuators has one side.
- The actuators' saturation: ideal actuators are linearised on their unsaturated branch (an
  equilibrium beyond an effort limit is not held); the end stops (E-37) are off at an equilibrium
  inside the joint limits.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..controller.layout import initial_state
from ..plant.actuators import kind
from ..plant.params import PlantParams

LEAKAGE_FLOOR = 1.0e-15     # m³/(s Pa): the leakage the model uses where the spec's is 0


def leakage(cl: float, side: int) -> float:
    """The leakage coefficient of the linear model on `side` (±1)."""
    return side * max(float(cl), LEAKAGE_FLOOR)


def linear_plant(params: PlantParams, k: float, plane, side: int = 1) -> PlantParams:
    """The plant of the linear model: contact stiffness k against `plane` (a Plane; None: free
    space), Coulomb/Stribeck and contact friction off, the leakage on `side` (each actuator by its
    kind's `linear`)."""
    actuators = tuple(kind(a).linear(a, lambda cl: leakage(cl, side)) for a in params.actuators)
    contact = replace(params.contact, k=float(k), mu=0.0, point=None if plane is None else tuple(plane.point),
                      normal=params.contact.normal if plane is None else tuple(plane.normal))
    return replace(params, actuators=actuators, contact=contact)


def frozen_controller_state(model, layout, side: int = 1, params=None) -> np.ndarray:
    """The controller state with its parameters as the linear model holds them: θ̂ at their initial
    values, θ̂_f,1 (Coulomb) = 0, θ̂_d,4 (leakage) on `side`, `started` = 1, and the gains in use
    those of `params` (default the spec's): a blend at rest (E-46)."""
    x = initial_state(model)
    if params is not None and layout.has("params_used"):
        from ..controller.params import gain_indices, param_layout
        x[layout["params_lag"]] = x[layout["params_used"]] = np.asarray(params, float)[gain_indices(param_layout(model))]
    for j in model.joints:
        if j.actuator.pressures:
            f, d = layout[f"{j.name}.theta_f"], layout[f"{j.name}.theta_d"]
            x[f.start] = 0.0
            x[d.start + 3] = leakage(j.actuator.hydraulics.leakage, side)
    x[layout["started"]] = 1.0
    return x

