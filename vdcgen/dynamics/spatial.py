"""Spatial algebra of VDC, (P-1), (P-2), (E-1), for CasADi SX/DM and numpy alike.

Velocities are V = [v; ω] (linear first), forces F = [f; m].
"""
from __future__ import annotations

import casadi as ca
import numpy as np


def _lib(*xs):
    """numpy for plain arrays, casadi for SX/MX/DM."""
    return ca if any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs) else None


def skew(a):
    """a× such that a× b = a × b."""
    if _lib(a) is ca:
        return ca.vertcat(ca.horzcat(0, -a[2], a[1]),
                          ca.horzcat(a[2], 0, -a[0]),
                          ca.horzcat(-a[1], a[0], 0))
    a = np.asarray(a, dtype=float).ravel()
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def U(R, r):
    """AUB for R = ARB and r = ArAB (origin of B in A):  [[R, 0], [r× R, R]].

    BV = AUBᵀ AV  (P-1),   AF = AUB BF  (P-2).
    """
    if _lib(R, r) is ca:
        Z = ca.SX.zeros(3, 3) if isinstance(R, ca.SX) or isinstance(r, ca.SX) else ca.DM.zeros(3, 3)
        return ca.vertcat(ca.horzcat(R, Z), ca.horzcat(ca.mtimes(skew(r), R), R))
    R = np.asarray(R, dtype=float)
    return np.block([[R, np.zeros((3, 3))], [skew(r) @ R, R]])


def rpy_matrix(rpy) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def axis_angle(axis, q):
    """Rotation by angle q about unit axis (Rodrigues): I + sin q a× + (1 − cos q) a×²."""
    K = skew(np.asarray(axis, dtype=float))
    if _lib(q) is ca:
        return ca.DM.eye(3) + ca.sin(q) * ca.DM(K) + (1 - ca.cos(q)) * ca.DM(K @ K)
    return np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * (K @ K)


def joint_axis_twist(joint_type: str, axis) -> np.ndarray:
    """z of (E-1), generalised to any unit axis: [0; a] revolute, [a; 0] prismatic."""
    a = np.asarray(axis, dtype=float)
    z = np.zeros(6)
    if joint_type == "revolute":
        z[3:] = a
    elif joint_type == "prismatic":
        z[:3] = a
    else:
        raise ValueError(f"no motion axis for a {joint_type} joint")
    return z
