"""A valve-controlled cylinder: on a revolute joint through its triangle or two pins (E-10)-(E-12)
or a four-bar link mechanism (E-53); on a prismatic joint directly (x = the joint position). Its
control is vdcgen.controller.actuators.hydraulic's. The mechanisms are vdcgen.dynamics.cylinder's
`Linkage` and vdcgen.dynamics.four_bar's `FourBar`, each with piston_position and lever."""
from __future__ import annotations

import casadi as ca
import numpy as np

from ...dynamics import cylinder, four_bar
from ...dynamics.cylinder import Linkage, joint_angle, triangle_cosine
from ...spec.schema import FourBarGeometry
from .. import fault
from ..plausibility import piston_rate_bound
from .hydraulic import (BRIDGING, CLAMPED, GAINS, STATE_BLOCKS, adaptation_gains,  # noqa: F401
                        command_limit, command_unit, control, effort, gain_defaults, initial_state,
                        pressure_bounds, slew, slew_floor)

TYPE = "hydraulic_cylinder"
EFFORT_UNIT = "N"                  # of x's effort: the piston force (f_cr, f_pr, f_p)


def linkage(a, j):
    """The mechanism between the piston and the joint: a `Linkage` (triangle, pins, or a direct
    prismatic drive) or a `FourBar`."""
    if isinstance(a.geometry, FourBarGeometry):
        return four_bar.FourBar.from_geometry(a.geometry, j.axis)
    return Linkage.from_geometry(a.geometry, j.axis)


def _laws(k):
    return four_bar if isinstance(k, four_bar.FourBar) else cylinder


def lever(a, j, q):
    k = linkage(a, j)
    return _laws(k).lever(k, q)


def kinematics(a, j, q):
    """(x, J_x) of the piston at the joint position q   (E-10), (E-11), (E-53)"""
    k = linkage(a, j)
    return _laws(k).piston_position(k, q), _laws(k).lever(k, q)


def volumes(a):
    """x → (V_a, V_b): the chambers follow the piston, V_a0 + A_a x and V_b0 + A_b (l − x)   (E-16)"""
    h = a.hydraulics
    return lambda x: (h.Va0 + h.Aa * x, h.Vb0 + h.Ab * (h.stroke - x))


def law(c):
    return control(c, volumes(c.j.actuator))


def reading(a, j, q_in, dq_in):
    """With joint_sensors: pistons, a revolute joint's θ from the piston x on the branch of the
    joint range's middle, θ̇ = ẋ / J_x   (E-12); a prismatic joint's reading is its position."""
    if j.type == "prismatic":
        return q_in, dq_in
    k = linkage(a, j)          # a triangle: the parser refuses piston readings of a four-bar
    mid = 0.5 * (j.lower + j.upper)
    theta = joint_angle(k, q_in, float(np.sign(np.sin(k.offset + k.sign * mid))))
    return theta, dq_in / cylinder.lever(k, theta)


def reading_range(a, j):
    """A piston reading's range on a revolute joint: [0, stroke]."""
    return (0.0, a.hydraulics.stroke) if j.type == "revolute" else None


def rate_default(a, j, spec) -> float:
    """The piston's ẋ_max (E-41); the joint's bound follows at each pose (joint_rate)."""
    return piston_rate_bound(a.hydraulics)


def joint_rate(a, j, q, rate):
    """|q̇| ≤ ẋ_max / |J_x(q)| on a revolute joint, ẋ_max on a prismatic one   (E-41)"""
    if j.type != "revolute":
        return rate
    J = lever(a, j, q)
    if isinstance(q, np.ndarray):
        return rate / np.maximum(np.abs(J), 1e-12)
    return rate / ca.fmax(ca.fabs(J), 1e-12)


def effort_bound(a, j, Q):
    """The relief's piston force through the lever: p_max A_a |J_x(q)|   (E-43)"""
    h = a.hydraulics
    return h.p_max * h.Aa * (np.abs(lever(a, j, Q)) if j.type == "revolute" else np.ones_like(Q))


def lever_bound(a, j) -> float:
    """|J_x| below this is a lever fault: a triangle's at |sin q| = LEVER_SIN_MIN at its longest
    side; a four-bar's LEVER_SIN_MIN of its smallest over the joint range."""
    k = linkage(a, j)
    if isinstance(k, four_bar.FourBar):
        return fault.LEVER_SIN_MIN * float(np.min(np.abs(four_bar.lever(k, np.linspace(j.lower, j.upper, 721)))))
    if not k.revolute:
        return 0.0
    return k.L1 * k.L11 * fault.LEVER_SIN_MIN / (k.L1 + k.L11)


def domain(a, j, q_in, x, J_x, pistons) -> dict:
    """The piston within the stroke (± STROKE_MARGIN), a piston reading that closes the triangle
    (E-12), and a lever |J_x| that f_cr = τ_r / J_x can divide by."""
    h = a.hydraulics
    margin = fault.STROKE_MARGIN * h.stroke
    out = {"PISTON_RANGE": [fault.outside(x, -margin, h.stroke + margin)]}
    if j.type == "revolute":
        k = linkage(a, j)
        if isinstance(k, four_bar.FourBar):          # the links must meet (E-53)
            out["PISTON_RANGE"].append(ca.logic_not(four_bar.closes(k, q_in)))
        elif pistons:
            out["PISTON_RANGE"].append(fault.outside(triangle_cosine(k, q_in), -1.0, 1.0))
        out["LEVER_SINGULAR"] = [ca.fabs(J_x) < lever_bound(a, j)]
    return out


def joint_effort(a, j, q, dq, pa, pb, theta_f=None):
    return effort(a, kinematics(a, j, q)[1], dq, pa, pb, theta_f)
