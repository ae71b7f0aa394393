"""The plant's cylinder kinematics, from the two pins of each cylinder (E-38).

The controller's cylinder law is the triangle of (E-10)-(E-12) (vdcgen.dynamics.cylinder). The plant
does not share it: it places the cylinder's two pins as points in the joint frame and measures the
rod between them, so that a mistake in either derivation shows up in the closed loop.

    p_A                      the pin on the parent body (fixed in the joint frame)
    p_B(θ) = R(a, θ) b        the pin on the child body, b in the child's joint frame
    d = p_B − p_A,  u = d / |d|                                     the rod and its unit line
    x   = |d| − x0                                                   piston position
    J_x = a·(p_B × u)                                                moment arm of the rod about the axis
    ẋ = J_x θ̇,   τ = a·(p_B × f u) = J_x f                           (E-38)

R(a, θ) p = p cos θ + (a × p) sin θ + a (a·p)(1 − cos θ) (Rodrigues). `mounts_from_geometry` places
the pins from the spec's L1, L11, x0, angle_offset, angle_sign, so that it is the same machine as
(E-10). A prismatic joint driven directly: x = offset + sign·θ, J_x = sign.

Written over `vdcgen.mathops` on the components of the points: numpy (the Python plant; the fields
may be arrays over cylinders, see `vdcgen.plant.hydraulic_actuator.stack`) and CasADi SX (the
compiled plant).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mathops import ops

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class CylinderMounts:
    """Where a cylinder is pinned. Points in the joint frame (the child's at θ = 0), SI units."""
    revolute: bool = True
    axis: Vec3 = (0.0, 0.0, 1.0)     # unit joint axis a
    A: Vec3 = (0.0, 0.0, 0.0)        # p_A, the pin on the parent body [m]
    B: Vec3 = (0.0, 0.0, 0.0)        # b, the pin on the child body [m]
    x0: float = 0.0                  # pin-to-pin length at x = 0 [m]
    offset: float = 0.0              # prismatic only: x = offset + sign·θ [m]
    sign: float = 1.0


def mounts_from_geometry(g, axis) -> CylinderMounts:
    """The pins of a spec's `CylinderGeometry` about the joint axis a (E-38):

        p_A = −L1 e1,   b = L11 (cos(offset) e1 + sin(offset) e2),   e1 ⊥ a,  e2 = sign · a × e1

    Then p_B(θ) = L11 (cos ψ e1 + sin ψ a × e1) with ψ = θ + sign·offset, and the angle at the joint
    between the pins is π − ψ, so |p_B − p_A|² = L1² + L11² + 2 L1 L11 cos q, q = offset + sign·θ."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    c = np.eye(3)[int(np.argmin(np.abs(a)))]           # the coordinate axis least along a
    e1 = c - (c @ a) * a
    e1 = e1 / np.linalg.norm(e1)
    e2 = g.sign * np.cross(a, e1)
    b = g.L11 * (np.cos(g.offset) * e1 + np.sin(g.offset) * e2)
    return CylinderMounts(True, tuple(map(float, a)), tuple(map(float, -g.L1 * e1)), tuple(map(float, b)),
                          float(g.x0))


def mounts_from_spec(g, joint):
    """The plant's mount of a spec cylinder's `geometry` on its joint: the triangle's pins
    (mounts_from_geometry), the spec's own pins as they are, a four-bar (vdcgen.plant.four_bar), or
    a direct prismatic drive (g None)."""
    if joint.type != "revolute":
        return prismatic_mounts()
    if hasattr(g, "rocker"):
        from .four_bar import mounts_from_four_bar
        return mounts_from_four_bar(g, joint.axis)
    if hasattr(g, "parent"):
        a = np.asarray(joint.axis, float)
        return CylinderMounts(True, tuple(map(float, a / np.linalg.norm(a))), tuple(map(float, g.parent)),
                              tuple(map(float, g.child)), float(g.x0))
    return mounts_from_geometry(g, joint.axis)


def mechanism(k):
    """The module whose piston_position, lever, piston_velocity and joint_effort take the mount k:
    vdcgen.plant.four_bar for a four-bar, this one for pins."""
    from . import four_bar
    import sys
    return four_bar if isinstance(k, four_bar.FourBarMounts) else sys.modules[__name__]


def prismatic_mounts(offset: float = 0.0, sign: float = 1.0) -> CylinderMounts:
    """A cylinder driving a prismatic joint directly: x = offset + sign·θ."""
    return CylinderMounts(revolute=False, offset=offset, sign=sign)


# ------------------------------------------------------------------ vectors by components
def _xyz(v):
    """The three components of a point: floats, or arrays over stacked cylinders."""
    v = np.asarray(v, dtype=float)
    return tuple(v[..., i] if v.ndim > 1 else float(v[i]) for i in range(3))


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def rotate(a, theta, p):
    """R(a, θ) p = p cos θ + (a × p) sin θ + a (a·p)(1 − cos θ), on components (Rodrigues)."""
    m = ops(theta)
    c, s = m.cos(theta), m.sin(theta)
    axp, ap = _cross(a, p), _dot(a, p)
    return tuple(p[i] * c + axp[i] * s + a[i] * ap * (1.0 - c) for i in range(3))


def _rod(k: CylinderMounts, theta):
    """(p_B, d, |d|): the child pin at θ, the rod d = p_B − p_A and its length (E-38); the length is
    guarded so that a prismatic entry of a stack (no pins) never gives 0/0."""
    a, pA = _xyz(k.axis), _xyz(k.A)
    pB = rotate(a, theta, _xyz(k.B))
    d = tuple(pB[i] - pA[i] for i in range(3))
    m = ops(theta)
    return pB, d, m.sqrt(m.where(k.revolute, m.fmax(_dot(d, d), 1e-300), 1.0))


# ------------------------------------------------------------------ (E-38)
def piston_position(k: CylinderMounts, theta):
    """x(θ) = |p_B − p_A| − x0 [m]   (E-38)"""
    theta = ops(theta).asarray(theta)
    _, _, length = _rod(k, theta)
    return ops(theta).where(k.revolute, length - k.x0, k.offset + k.sign * theta)


def lever(k: CylinderMounts, theta):
    """J_x(θ) = a·(p_B × u), the moment arm of the rod's line about the joint axis [m/rad; prismatic:
    sign]. It is dx/dθ: ṗ_B = θ̇ a × p_B, so ẋ = u·ṗ_B = θ̇ a·(p_B × u)   (E-38)"""
    theta = ops(theta).asarray(theta)
    pB, d, length = _rod(k, theta)
    arm = _dot(_xyz(k.axis), _cross(pB, d)) / length
    return ops(theta).where(k.revolute, arm, k.sign + 0.0 * theta)


def piston_velocity(k: CylinderMounts, theta, theta_dot):
    """ẋ = J_x θ̇   (E-38)"""
    return lever(k, theta) * theta_dot


def joint_effort(k: CylinderMounts, theta, force):
    """τ = a·(p_B × f u) = J_x f: the moment about the joint axis of the rod force f (along u, on the
    child's pin); a prismatic joint's force is sign·f   (E-38)"""
    return lever(k, theta) * force


def joint_angle(k: CylinderMounts, x, guess, tol: float = 1e-15, iterations: int = 60):
    """θ with x(θ) = x, one cylinder, numpy: Newton's method on (E-38) from `guess` (a θ on the
    wanted side of the range), θ ← θ − (x(θ) − x) / J_x(θ). Prismatic: θ = (x − offset) / sign."""
    x = np.asarray(x, dtype=float)
    if not k.revolute:
        return (x - k.offset) / k.sign
    theta = np.broadcast_to(np.asarray(guess, dtype=float), x.shape).copy()
    for _ in range(iterations):
        step = (piston_position(k, theta) - x) / lever(k, theta)
        theta = theta - step
        if np.all(np.abs(step) <= tol * (1.0 + np.abs(theta))):
            break
    return theta
