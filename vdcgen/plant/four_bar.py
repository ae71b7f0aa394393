"""The plant's four-bar cylinder mount (a knuckle boom's jib cylinder), (E-53): its own derivation,
by the rocker's angle, independent of the controller's circle intersection (vdcgen.dynamics.four_bar).

In the plane ⊥ a, with e1 ⊥ a and e2 = a × e1 (so that a turn about a is counter-clockwise in
(e1, e2)), the rocker's pivot c, the coupler's pin d(θ) = Rot(θ) d0, and the rocker angle φ:

    E(φ) = c + r (cos φ, sin φ),   w = d − c,  L = |w|,  ψ = atan2(w)
    cos γ = (r² + L² − c_l²) / (2 r L),   φ = ψ + σ γ                  the closure |E − d| = c_l
    dφ/dθ = ((E − d)·d') / ((E − d)·r (−sin φ, cos φ)),  d' = Rot(90°) d     (implicit function theorem)
    x = |E − A| − x0,   J_x = u·(dE/dφ) dφ/dθ,   τ = J_x f              (virtual work)

σ = +1 puts E on the side of a × (d − c). E keeps the rocker pivot's position along a. Over
`vdcgen.mathops` on the components (numpy, or CasADi SX for the compiled plant).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mathops import ops

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class FourBarMounts:
    axis: Vec3
    A: Vec3                  # the cylinder's pin on the parent
    C: Vec3                  # the rocker's pivot on the parent
    D: Vec3                  # the coupler's pin on the child at θ = 0
    rocker: float
    coupler: float
    x0: float
    branch: float = 1.0


def mounts_from_four_bar(g, axis) -> FourBarMounts:
    """From a spec's FourBarGeometry about the joint axis."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    return FourBarMounts(tuple(map(float, a)), tuple(map(float, g.cylinder_pin)), tuple(map(float, g.rocker_pivot)),
                         tuple(map(float, g.link_pin)), float(g.rocker), float(g.coupler), float(g.x0), float(g.branch))


def _basis(a):
    a = np.asarray(a, float)
    c = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = c - (c @ a) * a
    e1 = e1 / np.linalg.norm(e1)
    return e1, np.cross(a, e1)


def _rocker(k: FourBarMounts, theta):
    """(E in 3-D, dE/dθ in 3-D) at the joint angle θ   (E-53)"""
    m = ops(theta)
    a = np.asarray(k.axis, float)
    e1, e2 = _basis(a)
    c = (float(np.dot(k.C, e1)), float(np.dot(k.C, e2)))
    d0 = (float(np.dot(k.D, e1)), float(np.dot(k.D, e2)))
    ct, st = m.cos(theta), m.sin(theta)
    d = (d0[0] * ct - d0[1] * st, d0[0] * st + d0[1] * ct)
    dprime = (-d[1], d[0])
    w = (d[0] - c[0], d[1] - c[1])
    L = m.sqrt(w[0] ** 2 + w[1] ** 2)
    psi = _atan2(m, w[1], w[0])
    r, cl = k.rocker, k.coupler
    gamma = m.acos(m.clip((r * r + L * L - cl * cl) / (2 * r * L), -1.0, 1.0))
    phi = psi + k.branch * gamma
    cp, sp = m.cos(phi), m.sin(phi)
    E2 = (c[0] + r * cp, c[1] + r * sp)
    rel = (E2[0] - d[0], E2[1] - d[1])
    dphi = (rel[0] * dprime[0] + rel[1] * dprime[1]) / (rel[0] * (-r * sp) + rel[1] * (r * cp))
    dE2 = (-r * sp * dphi, r * cp * dphi)
    axial = float(np.dot(k.C, a))
    E = tuple(E2[0] * e1[i] + E2[1] * e2[i] + axial * a[i] for i in range(3))
    dE = tuple(dE2[0] * e1[i] + dE2[1] * e2[i] for i in range(3))
    return E, dE


def _atan2(m, y, x):
    if m.name == "casadi":
        import casadi as ca
        return ca.atan2(y, x)
    return np.arctan2(y, x)


def _rod(k, theta):
    E, dE = _rocker(k, theta)
    v = tuple(E[i] - k.A[i] for i in range(3))
    length = ops(theta).sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    return v, length, dE


def piston_position(k: FourBarMounts, theta):
    """x(θ) = |E − A| − x0   (E-53)"""
    _, length, _ = _rod(k, ops(theta).asarray(theta))
    return length - k.x0


def lever(k: FourBarMounts, theta):
    """J_x = u·dE/dθ   (E-53)"""
    v, length, dE = _rod(k, ops(theta).asarray(theta))
    return (v[0] * dE[0] + v[1] * dE[1] + v[2] * dE[2]) / length


def piston_velocity(k: FourBarMounts, theta, theta_dot):
    """ẋ = J_x θ̇   (E-53)"""
    return lever(k, theta) * theta_dot


def joint_effort(k: FourBarMounts, theta, force):
    """τ = J_x f, by virtual work   (E-53)"""
    return lever(k, theta) * force
