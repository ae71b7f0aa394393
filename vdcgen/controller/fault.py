"""The fault contract of the emitted controller step.

The step returns a fault code: 0 when every input is valid, otherwise the sum of the bits below.
On a fault the step fails safe:

- every actuator command is exactly 0 (a centred spool holds the load; an ideal actuator gets zero
  effort);
- every other output is 0;
- `state_next` is the input state, or the initial state when the input state itself is not finite.

The guards are part of the CasADi expression graph, so the same code is emitted as CasADi and as C,
and nothing non-finite can reach an output or `state_next`: a sum of squares at most the type's
`finite_bound` (vdcgen.scalar) is false for NaN and ±Inf, and the selection `if_else` is a branch, not a product (0·NaN never occurs).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..scalar import DOUBLE, Scalar

STROKE_MARGIN = 0.02          # × stroke: piston readings allowed beyond either end
LEVER_SIN_MIN = 0.01          # |J_x| >= L1 L11 LEVER_SIN_MIN / (L1 + L11): the lever bound
TASK_ERROR_MAX = 1.0          # m (rad): |χ_d − χ|; beyond it (P-31) asks for Λ_χ·1 m, a jump, not a path
TASK_ROTATION_MAX = 1.0       # rad: the angle of the orientation error log(R_d Rᵀ) (E-35), all axes together
TASK_SPEED_MAX = 10.0         # m/s: |χ̇_d|
TASK_ACCELERATION_MAX = 1.0e3  # m/s²: |χ̈_d|


@dataclass(frozen=True)
class Fault:
    name: str
    bit: int
    meaning: str
    resets_state: bool = False    # state_next is the initial state (else the input state is kept)


BEYOND = "beyond FINITE_MAX (the header's; 1.2e150 in double, 1.6e15 in float)"
PERSISTENT = "for more than hold_samples samples in a row (a shorter run is held at the last good value)"
FAULTS = (
    Fault("SENSOR_NONFINITE", 1, "a sensor input (q, dq, pa, pb or f_contact) is NaN, +-Inf or " + BEYOND
                                 + " " + PERSISTENT),
    Fault("PRESSURE_RANGE", 2, "a chamber pressure outside [plausible.p_lo, plausible.p_hi] (the relief's "
                               "pressure and a transmitter offset) " + PERSISTENT),
    Fault("PISTON_RANGE", 4, f"a piston position more than {STROKE_MARGIN:g} stroke outside [0, stroke], or "
                             "where the cylinder triangle cannot close"),
    Fault("LEVER_SINGULAR", 8, "a cylinder lever |J_x| below its bound, where f_cr = tau_r / J_x is undefined"),
    Fault("REFERENCE_NONFINITE", 16, "chi_d, dchi_d, ddchi_d or f_d is NaN, +-Inf or " + BEYOND),
    Fault("STATE_NONFINITE", 32, "an entry of the input state is NaN, +-Inf or " + BEYOND, resets_state=True),
    Fault("INTERNAL_NONFINITE", 64, "a computed quantity is not finite although the inputs are valid (an "
                                    "overflow from the state)", resets_state=True),
    Fault("SENSOR_RANGE", 128, "a joint position outside [plausible.q_lo, plausible.q_hi], a joint or piston rate "
                               "above its bound (the valve's flow capacity, or limits.velocity), or |f_contact| "
                               "above plausible.f_max " + PERSISTENT),
    Fault("REFERENCE_RANGE", 256, f"|chi_d - chi| above {TASK_ERROR_MAX:g} m (or rad), an orientation error "
                                  f"above {TASK_ROTATION_MAX:g} rad, |dchi_d| above {TASK_SPEED_MAX:g} "
                                  f"m/s (or rad/s), |ddchi_d| above {TASK_ACCELERATION_MAX:g} m/s^2 or |f_d| above "
                                  "plausible.f_max"),
    Fault("PARAMS_INVALID", 512, "the runtime parameters (the params input) are not finite, or fail the part of "
                                 "NAME_params_check the step evaluates itself: impedance gains and the diagonal of "
                                 "every K_A > 0; rho, k_x, k_f, damping >= 0; cutoffs > 0; theta bounds in "
                                 "order; the plausibility ranges in order, their rates, force bounds and slew "
                                 "limits > 0, hold_samples and the times >= 0"),
    Fault("SENSOR_RATE", 1024, "a sensor sample in range that moved from the last good one faster than its "
                               "rate bound allows (plausible.rate, p_rate, f_stiffness: (E-40)-(E-44)) "
                               + PERSISTENT),
)
BIT = {f.name: f.bit for f in FAULTS}


def finite(*xs, scalar: Scalar = DOUBLE):
    """1 when every entry of every x is finite and at most the type's `finite_max` in magnitude
    (double: 1.2e150, float: 1.6e15), else 0.

    The sum of squares is NaN or +Inf as soon as one term is NaN or ±Inf, it cannot cancel, and it
    exceeds `finite_bound` when an entry is beyond `finite_max`. It is summed as a balanced tree, a
    short dependency chain."""
    terms = [e * e for x in xs for e in ca.vertsplit(ca.vec(x))]
    while len(terms) > 1:
        terms = [terms[i] + terms[i + 1] if i + 1 < len(terms) else terms[i] for i in range(0, len(terms), 2)]
    return terms[0] <= scalar.finite_bound if terms else 1


def beyond(x, bound):
    """1 when any |x_i| > bound_i (a number, or one per entry; 0 for NaN, which `finite` catches)."""
    x = ca.vec(x)
    b = ca.vec(bound) if isinstance(bound, (ca.MX, ca.SX, ca.DM)) else None
    return sum(ca.fabs(x[i]) > (bound if b is None or b.numel() == 1 else b[i]) for i in range(x.numel())) > 0


def outside(x, lo, hi):
    """1 when x < lo or x > hi (0 for NaN, which `finite` catches)."""
    return ca.logic_or(x < lo, x > hi)


def fault_code(violations: dict[str, list]) -> ca.MX:
    """Sum of the bits whose list holds a violated condition (each condition: 1 = violated)."""
    code = 0
    for name, conds in violations.items():
        if conds:
            code = code + ca.if_else(sum(conds) > 0, BIT[name], 0)
    return code


def fail_safe(faulted, normal, safe):
    """`normal` unless `faulted`, else `safe` (a branch per entry: NaN in `normal` never leaks)."""
    return ca.if_else(faulted, safe, normal)


def fail_safe_state(faulted, reset, x_next, x, x0):
    """state_next: x_next unless faulted; then x (the kept state), or x0 when also `reset`.

    One selection per case, summed: exactly one of the three flags is 1, and a selection that is
    not taken gives an exact 0 (a branch, never 0·NaN), so a non-finite x never leaks."""
    ok, hold, reset = ca.logic_not(faulted), ca.logic_and(faulted, ca.logic_not(reset)), ca.logic_and(faulted, reset)
    return ca.if_else(ok, x_next, 0) + ca.if_else(hold, x, 0) + ca.if_else(reset, x0, 0)
