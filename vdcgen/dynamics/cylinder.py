"""The cylinder linkage of a cylinder-driven joint, (E-10)-(E-12), and the piston force (E-17).

Revolute joint, triangle geometry:

    q      = offset + sign·θ                                 the angle map
    x + x0 = sqrt(L1² + L11² + 2 L1 L11 cos q)               (E-10)
    J_x    = dx/dθ = sign · (−L1 L11 sin q / (x + x0))       (E-11)
    cos q  = ((x + x0)² − L1² − L11²) / (2 L1 L11)           (E-12), the inverse

Prismatic joint driven directly: x = offset + sign·θ and J_x = sign (defaults 0 and +1).

Each function is written once over `vdcgen.mathops`: numpy (elementwise; the fields of a
`Linkage` may be arrays over cylinders, see `vdcgen.plant.hydraulic_actuator.stack`), CasADi
(the controller and the compiled plant) and sympy.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..mathops import ops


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
    def from_geometry(cls, g) -> "Linkage":
        """From a spec's `CylinderGeometry` (revolute), or None for a directly driven prismatic joint."""
        return cls.prismatic() if g is None else cls(True, g.L1, g.L11, g.x0, g.offset, g.sign)

    @classmethod
    def prismatic(cls, offset: float = 0.0, sign: float = 1.0) -> "Linkage":
        return cls(False, 0.0, 0.0, 0.0, offset, sign)


def cylinder_angle(k: Linkage, theta):
    """q = offset + sign·θ."""
    return k.offset + k.sign * ops(theta).asarray(theta)


def triangle_length(k: Linkage, q):
    """x + x0 of (E-10); guarded so that a prismatic entry (L1 = L11 = 0) never gives 0/0."""
    m = ops(q)
    s = k.L1 ** 2 + k.L11 ** 2 + 2.0 * k.L1 * k.L11 * m.cos(q)
    return m.sqrt(m.where(k.revolute, m.fmax(s, 1e-300), 1.0))


def piston_position(k: Linkage, theta):
    """x(θ) [m]   (E-10)"""
    q = cylinder_angle(k, theta)
    return ops(q).where(k.revolute, triangle_length(k, q) - k.x0, q)


def lever(k: Linkage, theta):
    """J_x(θ) = dx/dθ [m/rad, or 1 for a prismatic joint]   (E-11)"""
    q = cylinder_angle(k, theta)
    m = ops(q)
    return k.sign * m.where(k.revolute, -k.L1 * k.L11 * m.sin(q) / triangle_length(k, q), 1.0 + 0.0 * q)


def triangle_cosine(k: Linkage, x):
    """cos q at piston position x (E-12); the triangle closes only where |cos q| ≤ 1."""
    return ((x + k.x0) ** 2 - k.L1 ** 2 - k.L11 ** 2) / (2.0 * k.L1 * k.L11)


def joint_angle(k: Linkage, x, branch: float = 1.0):
    """θ(x), the inverse of `piston_position` (E-12). `branch` is the sign of sin q over the joint
    range, which the spec check keeps away from 0; the clamp only keeps acos defined (a reading
    where the triangle cannot close is the step's fault PISTON_RANGE)."""
    if not k.revolute:
        return (x - k.offset) / k.sign
    m = ops(x)
    q = branch * m.acos(m.clip(triangle_cosine(k, x), -1.0, 1.0))
    return (q - k.offset) / k.sign


def reach(k: Linkage) -> tuple[float, float]:
    """The piston positions at which the triangle closes: [|L1 − L11| − x0, L1 + L11 − x0]."""
    return abs(k.L1 - k.L11) - k.x0, k.L1 + k.L11 - k.x0


def piston_velocity(k: Linkage, theta, theta_dot):
    """ẋ = J_x θ̇   (E-11)"""
    return lever(k, theta) * theta_dot


def joint_effort(k: Linkage, theta, force):
    """τ = J_x f: the joint torque (or force) of a piston force f, by virtual work   (E-11)"""
    return lever(k, theta) * force


def piston_force(Aa, Ab, pa, pb):
    """f_p = Aa pa − Ab pb   (E-17)"""
    return Aa * pa - Ab * pb
