"""Unilateral Hunt–Crossley contact of the tool point with a horizontal surface, with Coulomb
friction along X (E-27).

The surface is the plane Y = y_surface (base frame, Y up); the tool is above it when Y > y_surface.

    δ   = y_surface − Y                 penetration (> 0 in contact)
    δ̇   = −Ẏ
    Fn  = max(k δ^n (1 + λ δ̇), 0)       for δ > 0, else 0      (Hunt–Crossley, never pulls)
    Ft  = −μ Fn tanh(Ẋ / v_slip)        Coulomb friction opposing the slip, regularised near 0
    U   = k δ^(n+1) / (n + 1)           the energy of the elastic part, −dU/dY = k δ^n

Sign convention: `contact_force` returns the force the ENVIRONMENT exerts ON THE TOOL POINT, in
base X, Y: (Ft, +Fn), so Fy ≥ 0 pushes the tool up. The paper's Gf is the force the manipulator
exerts on the environment, Gf = −contact_force(...). Apply the returned force at the tool frame
{G} (as an external force on the last body, e.g. through the frame Jacobian: τ_ext = J_Gᵀ F).

Defaults (reference rig): k = 3e5 N/m, n = 1, λ = 1.5 s/m, μ = 0.3, v_slip = 1 mm/s. With
y_surface = None there is no surface and the force is zero.

Written once over `vdcgen.mathops`: numpy for the Python plant, CasADi SX for the compiled plant.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..mathops import ops


@dataclass(frozen=True)
class ContactParams:
    y_surface: float | None = None     # surface height [m]; None: free space
    k: float = 3.0e5                   # stiffness [N/m^n]
    n: float = 1.0                     # exponent
    damping: float = 1.5               # Hunt–Crossley λ [s/m]
    mu: float = 0.3                    # Coulomb friction coefficient along X
    slip_velocity: float = 1.0e-3      # tanh regularisation of the friction [m/s]


def penetration(c: ContactParams, y):
    """δ = y_surface − Y, clipped at 0 (no surface: 0)."""
    m = ops(y)
    y = m.asarray(y)
    if c.y_surface is None:
        return 0.0 * y
    return m.fmax(c.y_surface - y, 0.0)


def normal_force(c: ContactParams, y, ydot):
    """Fn ≥ 0 [N], pushing the tool up (+Y)   (E-27)"""
    m = ops(y, ydot)
    d = penetration(c, y)
    fn = c.k * d ** c.n * (1.0 + c.damping * (-m.asarray(ydot)))
    return m.where(d > 0.0, m.fmax(fn, 0.0), 0.0)


def contact_force(c: ContactParams, position, velocity):
    """Force of the environment on the tool point, [Fx, Fy] in base axes (E-27; signs above).

    `position` = (X, Y) and `velocity` = (Ẋ, Ẏ) of the tool point in the base frame."""
    Y = position[1]                # X does not matter: the surface is unbounded in X
    Xd, Yd = velocity[0], velocity[1]
    m = ops(Y, Xd, Yd)
    fn = normal_force(c, Y, Yd)
    ft = -c.mu * fn * m.tanh(m.asarray(Xd) / c.slip_velocity)
    return m.stack([ft, fn])


def elastic_energy(c: ContactParams, y):
    """U = k δ^(n+1) / (n + 1) [J], the potential of the elastic part k δ^n of Fn."""
    return c.k * penetration(c, y) ** (c.n + 1) / (c.n + 1)
