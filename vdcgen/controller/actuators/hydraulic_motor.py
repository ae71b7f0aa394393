"""A valve-controlled rotary motor on a revolute joint (a vane motor, or a motor through a gear or a
rack and pinion): the shaft angle x = r θ, J_x = r (the ratio), the motor torque f_p =
D (p_a − p_b); its chambers keep their volumes, so the joint may turn without end. Its control is
vdcgen.controller.actuators.hydraulic's, in the shaft's coordinate   (E-52)"""
from __future__ import annotations

import numpy as np

from ..plausibility import piston_rate_bound
from .hydraulic import (BRIDGING, CLAMPED, GAINS, STATE_BLOCKS, adaptation_gains,  # noqa: F401
                        command_limit, command_unit, control, effort, gain_defaults, initial_state,
                        pressure_bounds, slew, slew_floor)

TYPE = "hydraulic_motor"
EFFORT_UNIT = "N m"                # of x's effort: the shaft torque (f_cr, f_pr, f_p)


def kinematics(a, j, q):
    """(x, J_x) = (r q, r)   (E-52)"""
    r = a.hydraulics.ratio
    return r * q, r


def volumes(a):
    """x → (V_a0, V_b0): the chambers and lines do not change with the angle   (E-52)"""
    h = a.hydraulics
    return lambda x: (h.Va0, h.Vb0)


def law(c):
    return control(c, volumes(c.j.actuator))


def reading(a, j, q_in, dq_in):
    """The joint's own angle (an encoder on the joint), whatever joint_sensors says."""
    return q_in, dq_in


def reading_range(a, j):
    return None


def rate_default(a, j, spec) -> float:
    """The joint's |q̇| bound: the shaft's at the widest edge and the relief's pressure drop, c_max
    √(p_max − p_R) / D (E-41), through the ratio."""
    return piston_rate_bound(a.hydraulics) / a.hydraulics.ratio


def joint_rate(a, j, q, rate):
    return rate


def effort_bound(a, j, Q):
    """p_max D r: the relief's torque through the ratio   (E-43)"""
    h = a.hydraulics
    return np.full(np.shape(Q), h.p_max * h.displacement * h.ratio)


def domain(a, j, q_in, x, J_x, pistons) -> dict:
    return {}


def joint_effort(a, j, q, dq, pa, pb, theta_f=None):
    return effort(a, a.hydraulics.ratio, dq, pa, pb, theta_f)
