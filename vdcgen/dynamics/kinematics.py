"""Forward kinematics and the Jacobian of a frame, in base coordinates (CasADi SX)."""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import BASE
from .recursion import joint_motion


def frame_kinematics_function(joints, n: int, obj: str, pose, name: str) -> ca.Function:
    """forward_kinematics_<name>(q) → (p[3], R[3×3]) and jacobian_<name>(q) → J[6×n].

    J maps q̇ to [v; ω] of the frame origin in base axes (Pinocchio's LOCAL_WORLD_ALIGNED).
    """
    q = ca.SX.sym("q", n)
    by_child = {j.child: j for j in joints}
    chain = []
    o = obj
    while o != BASE:
        chain.append(by_child[o])
        o = by_child[o].parent
    R, p = ca.SX.eye(3), ca.SX.zeros(3)
    omega_cols = ca.SX.zeros(3, n)
    for j in reversed(chain):
        Rj, pj = joint_motion(j, q[j.index])
        p = p + ca.mtimes(R, pj)
        R = ca.mtimes(R, Rj)
        if j.type == "revolute":
            omega_cols[:, j.index] = ca.mtimes(R, ca.DM(j.axis))
    p_f = p + ca.mtimes(R, ca.DM(pose.p))
    R_f = ca.mtimes(R, ca.DM(pose.R))
    J = ca.vertcat(ca.jacobian(p_f, q), omega_cols)
    fk = ca.Function(f"forward_kinematics_{name}", [q], [p_f, R_f], ["q"], ["p", "R"])
    jac = ca.Function(f"jacobian_{name}", [q], [J], ["q"], ["J"])
    return fk, jac
