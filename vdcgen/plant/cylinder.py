"""Cylinder linkage: piston position x(θ) and lever J_x(θ) = dx/dθ of a cylinder-driven joint.

Revolute joint, triangle geometry of equations.md §4:

    q = offset + sign·θ                                   (angle map)
    x + x0 = sqrt(L1² + L11² + 2 L1 L11 cos q)            (§4)
    dx/dq = −L1 L11 sin q / (x + x0)                      (§4)
    J_x = dx/dθ = sign · dx/dq                            (chain rule through the angle map)

Prismatic joint: the piston *is* the joint, x = offset + sign·θ, J_x = sign (defaults 0 and +1, so
x = θ and J_x = 1).

Either way ẋ = J_x θ̇ and, by virtual work, the joint effort of a piston force f is τ = J_x f.
All functions are elementwise numpy: θ may be a scalar or an array (one entry per cylinder), and
the fields of `Linkage` may themselves be arrays (see `hydraulic_actuator.stack`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spec.schema import CylinderGeometry


@dataclass(frozen=True)
class Linkage:
    """How the piston position follows the joint coordinate. SI units (m, rad)."""
    revolute: bool = True
    L1: float = 0.0
    L11: float = 0.0
    x0: float = 0.0
    offset: float = 0.0      # rad (revolute) or m (prismatic)
    sign: float = 1.0        # +1 or −1

    @classmethod
    def from_geometry(cls, g: CylinderGeometry) -> "Linkage":
        return cls(True, g.L1, g.L11, g.x0, g.offset, g.sign)

    @classmethod
    def prismatic(cls, offset: float = 0.0, sign: float = 1.0) -> "Linkage":
        return cls(False, 0.0, 0.0, 0.0, offset, sign)


def cylinder_angle(k: Linkage, theta):
    """q = offset + sign·θ (the angle map of §4)."""
    return k.offset + k.sign * np.asarray(theta, dtype=float)


def _triangle_length(k: Linkage, q):
    """x + x0 of §4; guarded so a prismatic entry (L1 = L11 = 0) never yields 0/0."""
    s = k.L1 ** 2 + k.L11 ** 2 + 2.0 * k.L1 * k.L11 * np.cos(q)
    return np.sqrt(np.where(k.revolute, np.maximum(s, 1e-300), 1.0))


def piston_position(k: Linkage, theta):
    """x(θ) [m] (§4)."""
    q = cylinder_angle(k, theta)
    return np.where(k.revolute, _triangle_length(k, q) - k.x0, q)


def lever(k: Linkage, theta):
    """J_x(θ) = dx/dθ [m/rad or 1] = sign · (−L1 L11 sin q / (x + x0)) (§4)."""
    q = cylinder_angle(k, theta)
    dx_dq = np.where(k.revolute, -k.L1 * k.L11 * np.sin(q) / _triangle_length(k, q), 1.0)
    return k.sign * dx_dq


def piston_velocity(k: Linkage, theta, theta_dot):
    """ẋ = J_x θ̇ (§4)."""
    return lever(k, theta) * np.asarray(theta_dot, dtype=float)


def joint_effort(k: Linkage, theta, force):
    """τ = J_x f: joint torque (or force) of a piston force f, by virtual work (§4)."""
    return lever(k, theta) * np.asarray(force, dtype=float)
