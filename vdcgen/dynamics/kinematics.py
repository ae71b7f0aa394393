"""Forward kinematics and the Jacobian of a frame, in base coordinates (CasADi SX)."""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import BASE
from .recursion import joint_motion, transform_motion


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
    axes = []                       # (joint, its axis in base axes, its frame's origin)
    for j in reversed(chain):
        Rj, pj = joint_motion(j, q[j.index])
        p = p + ca.mtimes(R, pj)
        R = ca.mtimes(R, Rj)
        axes.append((j, ca.mtimes(R, ca.DM(j.axis)), p))
    p_f = p + ca.mtimes(R, ca.DM(pose.p))
    R_f = ca.mtimes(R, ca.DM(pose.R))
    # the geometric Jacobian: a revolute column [z × (p_f − p_j); z], a prismatic one [z; 0]   (E-39)
    J = ca.SX.zeros(6, n)
    for j, z, p_j in axes:
        if j.type == "revolute":
            J[:, j.index] = ca.vertcat(ca.cross(z, p_f - p_j), z)
        else:
            J[:3, j.index] = z
    fk = ca.Function(f"forward_kinematics_{name}", [q], [p_f, R_f], ["q"], ["p", "R"])
    jac = ca.Function(f"jacobian_{name}", [q], [J], ["q"], ["J"])
    return fk, jac


def frame_velocity_rate(pose, R_f, V, Vr, dVr):
    """d/dt (J(q) w) of the frame {G} at pose (R, p) in its object {A}, in base axes, from the
    object's V (measured), V_r = Jᴬ w and d/dt V_r of the recursion (E-7) (all in {A}):

        ᴳX = Uᵀ ᴬX (constant U, (P-1));   d/dt [R_f ᴳV_r] = blockdiag(R_f) (ᴳω ×̄ ᴳV_r + d/dt ᴳV_r)

    where ᴳω ×̄ applies ω × to both halves (the frame's axes turn with ᴳω). With the recursion's
    q̈_r = 0 this is J̇ w, the term of (E-24); no derivative of J is formed   (E-39)"""
    R, p = ca.DM(pose.R), ca.DM(pose.p)
    w = transform_motion(R, p, V)[3:]
    GVr, GdVr = transform_motion(R, p, Vr), transform_motion(R, p, dVr)
    lin = GdVr[:3] + ca.cross(w, GVr[:3])
    ang = GdVr[3:] + ca.cross(w, GVr[3:])
    return ca.vertcat(ca.mtimes(R_f, lin), ca.mtimes(R_f, ang))
