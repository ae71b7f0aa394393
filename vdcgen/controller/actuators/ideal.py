"""An ideal torque or force source: the command is τ_r, saturated at the effort limit (E-36)."""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..plausibility import SAFETY, UNDECLARED_RATE
from .protocol import LawOutput

TYPE = "ideal"
EFFORT_UNIT = None                 # no f_cr, f_pr: its effort is τ_r itself
STATE_BLOCKS = ()
CLAMPED = BRIDGING = GAINS = ()


def initial_state(a) -> dict:
    return {}


def gain_defaults(a) -> dict:
    return {}


def adaptation_gains(a) -> dict:
    return {}


def command_limit(a):
    return a.effort_limit


def command_unit(a, j) -> str:
    return "N m" if j.type == "revolute" else "N"


def slew(a, Ts):
    """An effort limit per max(lag, Ts); none without an effort limit."""
    return None if a.effort_limit is None else a.effort_limit / max(a.time_constant, Ts)


def slew_floor(a):
    return a.effort_limit


def kinematics(a, j, q):
    return q, 1.0


def reading(a, j, q_in, dq_in):
    return q_in, dq_in


def reading_range(a, j):
    return None


def rate_default(a, j, spec) -> float:
    v = spec.joint(j.name).velocity
    return SAFETY * v if v is not None else UNDECLARED_RATE


def joint_rate(a, j, q, rate):
    return rate


def effort_bound(a, j, Q):
    return np.full(np.shape(Q), np.inf if a.effort_limit is None else a.effort_limit)


def pressure_bounds(a):
    raise TypeError("an ideal actuator reads no pressures")


def domain(a, j, q_in, x, J_x, pistons) -> dict:
    return {}


def law(c) -> LawOutput:
    lim = c.j.actuator.effort_limit
    return LawOutput(c.tau_r if lim is None else ca.fmin(ca.fmax(c.tau_r, -lim), lim))


def joint_effort(a, j, q, dq, pa, pb, theta_f=None):
    """Nothing measured: a machine whose force is estimated has a hydraulic actuator on every joint."""
    return ca.MX(0)
