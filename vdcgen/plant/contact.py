"""Unilateral Hunt–Crossley contact of the tool point with a plane of any orientation, with Coulomb
friction in the plane (E-27).

The plane passes through the point p0 with the unit normal n, pointing out of the surface (to
the side the tool comes from). For the tool point p with velocity v (base axes):

    δ   = (p0 − p)·n                    penetration (> 0 in contact)
    δ̇   = −v·n
    Fn  = max(k δ^n (1 + λ δ̇), 0)       for δ > 0, else 0      (Hunt–Crossley, never pulls)
    v_t = v − (v·n) n                   the slip velocity in the plane
    Ft  = −μ Fn tanh(|v_t| / v_slip) v_t / |v_t|     Coulomb friction opposing the slip, regularised
    F   = Fn n + Ft
    U   = k δ^(n+1) / (n + 1)           the energy of the elastic part, −dU/dδ·(−n) = k δ^n n

|v_t| is taken as sqrt(v_t·v_t + SLIP_FLOOR²), so the law is smooth at v_t = 0, where Ft = 0; on a
plane whose normal is a base axis and a slip along one axis it is −μ Fn tanh(v_t / v_slip).

Sign convention: `contact_force` returns the force the ENVIRONMENT exerts ON THE TOOL POINT, in
base axes, so F·n ≥ 0 pushes the tool out. The paper's Gf is the force the manipulator exerts on
the environment, Gf = −contact_force(...). Apply the returned force at the tool frame {G} (as an
external force on the last body, e.g. through the frame Jacobian: τ_ext = J_G,linᵀ F).

`horizontal(height, gravity)` is the plane of a scenario's `surface`: its normal points against
gravity, and `height` is measured along it (the rig's Y = −0.75 m: p0 = (0, −0.75, 0), n = +Y).
Defaults (reference rig): k = 3e5 N/m, n = 1, λ = 1.5 s/m, μ = 0.3, v_slip = 1 mm/s. With
point = None there is no surface and the force is zero.

Written once over `vdcgen.mathops`: numpy for the Python plant, CasADi SX for the compiled plant.
Positions and velocities are 3-vectors (numpy: the first axis holds x, y, z, any further axes
are samples).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..mathops import ops

SLIP_FLOOR = 1.0e-9      # m/s: |v_t| is never taken below this (well under any v_slip)


@dataclass(frozen=True)
class ContactParams:
    point: tuple[float, float, float] | None = None   # a point of the plane [m]; None: free space
    normal: tuple[float, float, float] = (0.0, 1.0, 0.0)   # unit normal, out of the surface
    k: float = 3.0e5                   # stiffness [N/m^n]
    n: float = 1.0                     # exponent
    damping: float = 1.5               # Hunt–Crossley λ [s/m]
    mu: float = 0.3                    # Coulomb friction coefficient in the plane
    slip_velocity: float = 1.0e-3      # tanh regularisation of the friction [m/s]

    @property
    def active(self) -> bool:
        return self.point is not None


def horizontal(height: float, gravity) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(point, normal) of the plane at `height` along −gravity (a scenario's `surface`)."""
    g = [float(v) for v in gravity]
    norm = math.sqrt(sum(v * v for v in g))
    n = tuple(-v / norm for v in g)
    return tuple(height * v for v in n), n


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def penetration(c: ContactParams, position):
    """δ = (p0 − p)·n, clipped at 0 (no surface: 0)."""
    m = ops(position[0], position[1], position[2])
    d = _dot([c.point[i] - position[i] for i in range(3)], c.normal) if c.active else 0.0 * position[0]
    return m.fmax(d, 0.0)


def normal_force(c: ContactParams, delta, delta_rate):
    """Fn ≥ 0 [N] at penetration δ and its rate δ̇   (E-27)"""
    m = ops(delta, delta_rate)
    fn = c.k * m.fmax(delta, 0.0) ** c.n * (1.0 + c.damping * delta_rate)
    return m.where(delta > 0.0, m.fmax(fn, 0.0), 0.0)


def contact_force(c: ContactParams, position, velocity):
    """Force of the environment on the tool point, [Fx, Fy, Fz] in base axes (E-27; signs above)."""
    m = ops(position[0], velocity[0], velocity[1], velocity[2])
    if not c.active:
        zero = 0.0 * m.asarray(velocity[0])
        return m.stack([zero, zero, zero])
    nrm = c.normal
    vn = _dot(velocity, nrm)
    fn = normal_force(c, penetration(c, position), -vn)
    vt = [velocity[i] - vn * nrm[i] for i in range(3)]
    slip = m.sqrt(_dot(vt, vt) + SLIP_FLOOR ** 2)
    ft = -c.mu * fn * m.tanh(slip / c.slip_velocity) / slip
    return m.stack([fn * nrm[i] + ft * vt[i] for i in range(3)])


def elastic_energy(c: ContactParams, position):
    """U = k δ^(n+1) / (n + 1) [J], the potential of the elastic part k δ^n n of F."""
    return c.k * penetration(c, position) ** (c.n + 1) / (c.n + 1)
