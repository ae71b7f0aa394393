"""The cylinder linkage of a cylinder-driven joint, (E-10)-(E-12), and the piston force (E-17).

Revolute joint, triangle geometry:

    q      = offset + sign·θ                                 the angle map
    x + x0 = sqrt(L1² + L11² + dz² + 2 L1 L11 cos q)         (E-10)
    J_x    = dx/dθ = sign · (−L1 L11 sin q / (x + x0))       (E-11)
    cos q  = ((x + x0)² − L1² − L11² − dz²) / (2 L1 L11)     (E-12), the inverse

dz is the pins' offset along the joint axis: 0 for the spec's triangle; a cylinder given by its
two pins (PinGeometry) is the triangle of their distances from the axis, L1 and L11, with the
angle between them (E-10).

Prismatic joint driven directly: x = offset + sign·θ and J_x = sign (defaults 0 and +1).

Each function is written once over `vdcgen.mathops`: numpy (elementwise; the fields of a
`Linkage` may be arrays over cylinders, see `vdcgen.plant.hydraulic_actuator.stack`), CasADi
(the controller and the compiled plant) and sympy.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..mathops import ops
from ..scalar import TINY


@dataclass(frozen=True)
class Linkage:
    """How the piston position follows the joint coordinate. SI units (m, rad)."""
    revolute: bool = True
    L1: float = 0.0
    L11: float = 0.0
    x0: float = 0.0
    offset: float = 0.0      # rad (revolute) or m (prismatic)
    sign: float = 1.0        # +1 or −1
    dz: float = 0.0          # the pins' offset along the joint axis [m]

    @classmethod
    def from_geometry(cls, g, axis=(0.0, 0.0, 1.0)) -> "Linkage":
        """From a spec's `CylinderGeometry` or `PinGeometry` (revolute, about the joint axis), or
        None for a directly driven prismatic joint."""
        if g is None:
            return cls.prismatic()
        if hasattr(g, "parent"):
            return cls.from_pins(g.parent, g.child, g.x0, axis)
        return cls(True, g.L1, g.L11, g.x0, g.offset, g.sign)

    @classmethod
    def from_pins(cls, parent, child, x0: float, axis) -> "Linkage":
        """The triangle of two pins about the axis a: L1, L11 their distances from it, dz their
        axial offset; |R b − p|² = L1² + L11² + dz² − 2 L1 L11 cos(φ0 + θ), φ0 the angle from p⊥
        to b⊥ about a, so q = π − φ0 − θ: offset π − φ0, sign −1   (E-10)"""
        import math
        a = [float(v) for v in axis]
        n = math.sqrt(sum(v * v for v in a))
        a = [v / n for v in a]

        def split(p):
            k = sum(ai * pi for ai, pi in zip(a, p))
            return k, [pi - k * ai for ai, pi in zip(a, p)]
        kp, pp = split(parent)
        kc, pc = split(child)
        L1, L11 = math.sqrt(sum(v * v for v in pp)), math.sqrt(sum(v * v for v in pc))
        cross = [pp[1] * pc[2] - pp[2] * pc[1], pp[2] * pc[0] - pp[0] * pc[2], pp[0] * pc[1] - pp[1] * pc[0]]
        phi0 = math.atan2(sum(ai * ci for ai, ci in zip(a, cross)), sum(x * y for x, y in zip(pp, pc)))
        return cls(True, L1, L11, float(x0), math.pi - phi0, -1.0, kc - kp)

    @classmethod
    def prismatic(cls, offset: float = 0.0, sign: float = 1.0) -> "Linkage":
        return cls(False, 0.0, 0.0, 0.0, offset, sign)


def cylinder_angle(k: Linkage, theta):
    """q = offset + sign·θ."""
    return k.offset + k.sign * ops(theta).asarray(theta)


def triangle_length(k: Linkage, q):
    """x + x0 of (E-10); guarded so that a prismatic entry (L1 = L11 = 0) never gives 0/0 (the
    floor TINY: the smallest normal of every type the C is emitted in, vdcgen.scalar)."""
    m = ops(q)
    s = k.L1 ** 2 + k.L11 ** 2 + k.dz ** 2 + 2.0 * k.L1 * k.L11 * m.cos(q)
    return m.sqrt(m.where(k.revolute, m.fmax(s, TINY), 1.0))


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
    return ((x + k.x0) ** 2 - k.L1 ** 2 - k.L11 ** 2 - k.dz ** 2) / (2.0 * k.L1 * k.L11)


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
    """The piston positions at which the triangle closes: [√((L1 − L11)² + dz²) − x0, √((L1 + L11)² + dz²) − x0]."""
    import math
    return math.hypot(k.L1 - k.L11, k.dz) - k.x0, math.hypot(k.L1 + k.L11, k.dz) - k.x0


def piston_velocity(k: Linkage, theta, theta_dot):
    """ẋ = J_x θ̇   (E-11)"""
    return lever(k, theta) * theta_dot


def joint_effort(k: Linkage, theta, force):
    """τ = J_x f: the joint torque (or force) of a piston force f, by virtual work   (E-11)"""
    return lever(k, theta) * force


def piston_force(Aa, Ab, pa, pb):
    """f_p = Aa pa − Ab pb   (E-17)"""
    return Aa * pa - Ab * pb
