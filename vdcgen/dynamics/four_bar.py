"""A cylinder that drives a revolute joint through a four-bar link mechanism (a knuckle boom's jib
cylinder), (E-53): the controller's derivation. The plant has its own (vdcgen.plant.four_bar).

Points in the joint frame (the child's at θ = 0), a the unit joint axis; the links move in the
plane ⊥ a. On the parent: the cylinder's pin A and the rocker's pivot C; on the child: the
coupler's pin D, so D(θ) = R(a, θ) D0. The rocker CE (length r) and the coupler DE (length c)
meet at E, where the cylinder's rod is pinned. With ⊥ the part in the plane:

    v = D⊥(θ) − C⊥,  d = |v|,  s = (r² − c² + d²) / (2 d),  h = √(r² − s²)
    E = C + (s/d) v + σ (h/d) a × v                          (σ = branch: which side of CD)
    x = |E − A| − x0,   J_x = dx/dθ = u · dE/dθ,  u = (E − A)/|E − A|

and dE/dθ from v̇ = a × D⊥ (the child turns about a; C is fixed), ḋ = v·v̇ / d:

    dE/dθ = (s/d)' ḋ v + (s/d) v̇ + σ (h/d)' ḋ a × v + σ (h/d) a × v̇
    (s/d)' = −(r² − c²)/d³,   h' = −s s'/h,  s' = ½ − (r² − c²)/(2 d²),  (h/d)' = (h' d − h)/d²

Written over `vdcgen.mathops` (numpy elementwise in θ, or CasADi).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mathops import ops
from ..scalar import TINY

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class FourBar:
    axis: Vec3               # unit joint axis a
    A: Vec3                  # the cylinder's pin on the parent [m]
    C: Vec3                  # the rocker's pivot on the parent
    D: Vec3                  # the coupler's pin on the child, at θ = 0
    rocker: float            # r = |C E|
    coupler: float           # c = |D E|
    x0: float                # |E − A| at x = 0
    branch: float = 1.0      # σ: E on the side of a × (D − C) (+1) or the other (−1)

    @classmethod
    def from_geometry(cls, g, axis) -> "FourBar":
        a = np.asarray(axis, float)
        a = tuple(map(float, a / np.linalg.norm(a)))
        return cls(a, tuple(g.cylinder_pin), tuple(g.rocker_pivot), tuple(g.link_pin), g.rocker, g.coupler, g.x0,
                   g.branch)


def _dot(p, q):
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]


def _cross(p, q):
    return (p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0])


def _plane(a, p):
    k = _dot(a, p)
    return tuple(p[i] - k * a[i] for i in range(3))


def _rotate(a, p, theta):
    """R(a, θ) p (Rodrigues)."""
    m = ops(theta)
    c, s = m.cos(theta), m.sin(theta)
    axp, k = _cross(a, p), _dot(a, p)
    return tuple(p[i] * c + axp[i] * s + a[i] * k * (1 - c) for i in range(3))


def closure(fb: FourBar, theta):
    """(E, dE/dθ, d): the rod's pin E at the joint angle θ, its rate, and |C⊥ D⊥|   (E-53)"""
    a, r, c = fb.axis, fb.rocker, fb.coupler
    m = ops(theta)
    theta = m.asarray(theta)
    D = _plane(a, _rotate(a, fb.D, theta))
    C = _plane(a, fb.C)
    v = tuple(D[i] - C[i] for i in range(3))
    vdot = _cross(a, D)
    d = m.sqrt(_dot(v, v))
    dd = _dot(v, vdot) / d
    k = r * r - c * c
    s = (k + d * d) / (2 * d)
    h = m.sqrt(m.fmax(r * r - s * s, TINY))   # vdcgen.scalar: a normal number in every type
    alpha, beta = s / d, fb.branch * h / d
    ds = 0.5 - k / (2 * d * d)
    dh = -s * ds / h
    dalpha, dbeta = -k / d ** 3, fb.branch * (dh * d - h) / (d * d)
    axv, axvdot = _cross(a, v), _cross(a, vdot)
    ca_ = _dot(a, fb.C)
    E = tuple(C[i] + alpha * v[i] + beta * axv[i] + ca_ * a[i] for i in range(3))
    dE = tuple(dalpha * dd * v[i] + alpha * vdot[i] + dbeta * dd * axv[i] + beta * axvdot[i] for i in range(3))
    return E, dE, d


def piston_position(fb: FourBar, theta):
    """x(θ) = |E − A| − x0   (E-53)"""
    E, _, _ = closure(fb, theta)
    w = tuple(E[i] - fb.A[i] for i in range(3))
    return ops(theta).sqrt(_dot(w, w)) - fb.x0


def lever(fb: FourBar, theta):
    """J_x(θ) = u · dE/dθ   (E-53)"""
    E, dE, _ = closure(fb, theta)
    w = tuple(E[i] - fb.A[i] for i in range(3))
    return _dot(w, dE) / ops(theta).sqrt(_dot(w, w))


def closes(fb: FourBar, theta, margin: float = 0.0):
    """Whether the rocker and coupler meet at θ: |r − c| + margin < d < r + c − margin."""
    _, _, d = closure(fb, theta)
    return ops(theta).logic_and(d > abs(fb.rocker - fb.coupler) + margin, d < fb.rocker + fb.coupler - margin)
