"""Rotational task axes: the orientation error as a proper SO(3) logarithm (E-35), beyond the paper.

A rotational component of χ_d is a component of the rotation vector φ_d of the desired
orientation R_d = exp(φ_d×) (the components a task leaves out are 0). The error of the
orientation R of {G} is the rotation that takes R to R_d, in base axes:

    e_ω = log(R_d Rᵀ),     ė_ω = ω_d − ω                                        (E-35)

never a difference of angles. For a rotational axis, the step reports χ = χ_d − e (so that
χ_d − χ is the logarithm), χ̇ = ω. Near the identity e_ω ≈ φ_d − φ; the two differ at large
angles and across ±π, where the logarithm stays the shortest rotation.

Written over CasADi (the step); `vdcgen check` proves the kinematic identity of (E-35) that the
passivity argument needs (vdcgen.check.orientation).
"""
from __future__ import annotations

import casadi as ca

SMALL = 1e-8        # θ² (or sin²θ) below this: the Taylor series, exact to rounding


def _hat(v):
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def rotation_from_vector(phi):
    """exp(φ×) = I + (sin θ/θ) φ× + ((1 − cos θ)/θ²) φ×², θ = |φ|, smooth at φ = 0."""
    t2 = ca.dot(phi, phi)
    t = ca.sqrt(ca.fmax(t2, SMALL))
    a = ca.if_else(t2 < SMALL, 1 - t2 / 6 + t2 ** 2 / 120, ca.sin(t) / t)
    b = ca.if_else(t2 < SMALL, 0.5 - t2 / 24 + t2 ** 2 / 720, (1 - ca.cos(t)) / (t * t))
    K = _hat(phi)
    return ca.DM.eye(3) + a * K + b * ca.mtimes(K, K)


def log_rotation(R):
    """(φ, cos θ) with exp(φ×) = R and θ = |φ| ∈ [0, π): φ = (θ / sin θ) · vee(R − Rᵀ)/2.

    Accurate up to a few tenths of a radian below π; the step faults before that (a rotation
    error above fault.TASK_ROTATION_MAX, whose cosine it checks)."""
    c = ca.fmin(ca.fmax(0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1), -1.0), 1.0)
    w = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])     # sin θ · axis
    s2 = ca.dot(w, w)
    s = ca.sqrt(ca.fmax(s2, SMALL))
    f = ca.if_else(ca.logic_and(s2 < SMALL, c > 0), 1 + s2 / 6 + 3 * s2 ** 2 / 40, ca.atan2(s, c) / s)
    return f * w, c


def task_coordinates(axes, chi_d, p, R):
    """(χ, cos θ_e) of the task axes at the frame position p and rotation R (base axes):
    a linear axis is the position component, a rotational one χ_d − e_ω (E-35). cos θ_e is that
    of the whole orientation error (None without rotational axes)."""
    rot = [k for k, a in enumerate(axes) if a.startswith("r")]
    if not rot:
        return p[["xyz".index(a) for a in axes]], None
    phi_d = [0, 0, 0]
    for k in rot:
        phi_d["xyz".index(axes[k][1])] = chi_d[k]
    e, c = log_rotation(ca.mtimes(rotation_from_vector(ca.vertcat(*phi_d)), R.T))       # (E-35)
    chi = [p["xyz".index(a)] if not a.startswith("r") else chi_d[k] - e["xyz".index(a[1])]
           for k, a in enumerate(axes)]
    return ca.vertcat(*chi), c
