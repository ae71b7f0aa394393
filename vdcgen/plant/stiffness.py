"""Stiffness of the plant: eigenvalues of one cylinder driving a lumped mass, linearised.

The model is a cylinder on an equivalent piston mass m (a joint inertia I seen through the lever,
m = I / J_x²), loaded by a constant force f_load (gravity, mapped to the piston) and optionally
an external spring k_load (a contact stiffness mapped to the piston):

    z = [s, ṡ, pa, pb, x, ẋ],   ż[:4], f = actuator_derivative(cyl, z[:4], u, x, ẋ),
    m ẍ = f − f_load − k_load (x − x_ref)

`linearise` returns the Jacobian by central differences, `eigenvalues` its spectrum. The largest
|λ| bounds the step of an explicit integrator (RK4 is stable for h|λ| ≲ 2.8 on the negative real
axis and ≲ 2.8 on the imaginary axis). With the valve closed and no friction or leakage the
mechanical pair is ±i sqrt(k_h/m), k_h = β (Aa²/Va + Ab²/Vb) (the hydraulic spring).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from .hydraulic_actuator import actuator_derivative, holding_state
from .actuators.hydraulic_cylinder import CylinderParams

_SCALES = np.array([1.0, 1.0, 1e6, 1e6, 0.1, 0.01])   # s, ṡ, pa, pb, x, ẋ


@dataclass(frozen=True)
class LumpedLoad:
    mass: float                 # equivalent piston mass [kg]
    force: float = 0.0          # constant load force opposing extension [N]
    stiffness: float = 0.0      # external spring at the piston [N/m]
    x_ref: float = 0.0          # where that spring is relaxed [m]


def cylinder_mass_derivative(c: CylinderParams, load: LumpedLoad, z, u):
    """ż of the six-state cylinder + lumped mass model."""
    z = np.asarray(z, dtype=float)
    dz, f = actuator_derivative(c, z[:4], u, z[4], z[5])
    acc = (f - load.force - load.stiffness * (z[4] - load.x_ref)) / load.mass
    return np.concatenate([dz, [z[5], acc]])


def linearise(c: CylinderParams, load: LumpedLoad, z, u, rel_step: float = 1e-6):
    """∂ż/∂z at (z, u), central differences with per-state scales."""
    z = np.asarray(z, dtype=float)
    jac = np.empty((6, 6))
    for i in range(6):
        h = rel_step * _SCALES[i]
        e = np.zeros(6)
        e[i] = h
        jac[:, i] = (cylinder_mass_derivative(c, load, z + e, u)
                     - cylinder_mass_derivative(c, load, z - e, u)) / (2 * h)
    return jac


def steady_state(c: CylinderParams, load: LumpedLoad, x: float, u: float):
    """Operating point at piston position x with the spool settled at u: solve for pa, pb and the
    constant piston velocity v so that ṗa = ṗb = ẍ = 0 (u = 0: the holding state, v = 0)."""
    if u == 0.0:
        z4 = holding_state(c, load.force + load.stiffness * (x - load.x_ref))
        return np.concatenate([z4, [x, 0.0]])
    h = c.chambers
    f_hold = load.force + load.stiffness * (x - load.x_ref)
    pa0 = float(np.clip((f_hold + h.Ab * h.p_return) / h.Aa, h.p_min, h.p_max))
    s = float(np.clip(u, -1, 1))

    def residual(y):
        pa, pb, v = y[0] * 1e6, y[1] * 1e6, y[2]
        dz = cylinder_mass_derivative(c, load, [s, 0.0, pa, pb, x, v], u)
        return [dz[2] / h.beta * 1e3, dz[3] / h.beta * 1e3, dz[5]]

    y0 = [pa0 / 1e6, (h.p_supply + h.p_return) / 2e6, 0.1 * np.sign(u)]
    y, info, ok, msg = fsolve(residual, y0, full_output=True)
    if ok != 1:
        raise RuntimeError(f"no steady state at x = {x}, u = {u}: {msg}")
    return np.array([s, 0.0, y[0] * 1e6, y[1] * 1e6, x, y[2]])


def eigenvalues(c: CylinderParams, load: LumpedLoad, x: float, u: float = 0.0):
    """(eigenvalues, operating point) of the linearised model at steady_state(x, u)."""
    z = steady_state(c, load, x, u)
    return np.linalg.eigvals(linearise(c, load, z, u)), z
