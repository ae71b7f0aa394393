"""What stands between the sensors, the runtime parameters and the valves: glitch screening with
hold, bumpless recovery, the command slew limit and the blending of retuned gains (docs/c-api.md).
CasADi, elementwise; the bounds are runtime parameters (vdcgen.controller.plausibility).

    screen     a sample is good when finite, inside [lo, hi] and, against the last good one k
               samples before, |s − s_held| ≤ rate · k Ts; a bad one is replaced by s_held (a
               joint angle carried forward with its measured rate, s_held + q̇ k Ts), and
               only more than N bad samples in a row (or one with no good sample before it) is a
               fault                                                                         (E-44)
    recovery   after a fault the command is λ u_law, λ rising from 0 to 1 over the recovery time;
               the adaptation waits for λ = 1                                                  (E-45)
    slew       u = u_prev + clip(λ u_law − u_prev, ±s Ts)                                       (E-45)
    blend      a retuned gain approaches its new value through two first-order lags of time
               constant T_b / 2 each (P⁺ = P + β (P_new − P), β = min(1, 2 Ts / T_b)): its rate
               starts from 0, so no derivative of the law (q̈_r) steps                          (E-46)
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..scalar import DOUBLE, Scalar

AGE_CAP = 1.0e6        # samples: a held value's age stops counting here (the rate tolerance with it)


@dataclass
class Screened:
    """One sensor's screening: the values the step uses, the next hold and age, and (1 = true)
    per entry whether it was held and why a persistent bad sample faults."""
    used: ca.MX
    held_next: ca.MX
    age_next: ca.MX
    held: ca.MX            # 1: this entry was replaced by its last good value
    nonfinite: ca.MX       # 1: a persistent non-finite entry
    out_of_range: ca.MX    # 1: a persistent finite entry outside [lo, hi]
    too_fast: ca.MX        # 1: a persistent entry in range whose change exceeds the rate bound


def screen(s, held, age, lo, hi, rate, Ts: float, n_hold, drift=None, scalar: Scalar = DOUBLE) -> Screened:
    """(E-44) for one sensor vector s. age < 0: no good sample yet (after the initial state or a
    reset): nothing to compare the rate with, nor to hold. `drift`: the entries' measured rate, with
    which a held value is carried forward (a joint that moves on while its angle is held), else a
    zero-order hold. Finite: s² at most the type's finite_bound (fault.finite's, per entry)."""
    finite = s * s <= scalar.finite_bound
    in_range = ca.logic_and(s >= lo, s <= hi)
    valid = age >= 0
    slow = ca.fabs(s - held) <= rate * Ts * (age + 1)
    rate_ok = ca.logic_or(ca.logic_not(valid), slow)
    good = ca.logic_and(finite, ca.logic_and(in_range, rate_ok))
    bad = ca.logic_not(good)
    fallback = held if drift is None else held + drift * Ts * (age + 1)
    used = ca.if_else(good, s, fallback)              # a branch per entry: a NaN sample never leaks
    held_next = ca.if_else(good, s, held)             # the last good value
    age_next = ca.if_else(good, 0, ca.if_else(valid, ca.fmin(age + 1, AGE_CAP), -1))
    persistent = ca.logic_and(bad, ca.logic_or(ca.logic_not(valid), age + 1 > n_hold))
    nonfinite = ca.logic_and(persistent, ca.logic_not(finite))
    out_of_range = ca.logic_and(persistent, ca.logic_and(finite, ca.logic_not(in_range)))
    too_fast = ca.logic_and(persistent, ca.logic_and(finite, ca.logic_and(in_range, ca.logic_not(rate_ok))))
    return Screened(used, held_next, age_next, bad, nonfinite, out_of_range, too_fast)


def any_of(flags) -> ca.MX:
    """1 when any entry of the flags is 1."""
    flags = ca.vec(flags)
    return ca.mmax(flags) > 0 if flags.numel() else ca.MX(0)


def clamp(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def recovery_level(level, Ts: float, T):
    """λ⁺ = min(1, λ + Ts / T)   (E-45); T ≤ Ts recovers at once."""
    return ca.fmin(1.0, level + Ts / ca.fmax(T, Ts))


def slew_limit(u_target, u_prev, slew, Ts: float):
    """u_prev + clip(u_target − u_prev, ±slew Ts)   (E-45)"""
    d = slew * Ts
    return u_prev + ca.fmin(ca.fmax(u_target - u_prev, -d), d)


def blend(P_prev, P_new, beta):
    """(E-46): P_prev + β (P_new − P_prev), three operations an entry; at P_prev = P_new it is
    P_new exactly. β = blend_factor(...), 1 on the first sample."""
    return P_prev + beta * (P_new - P_prev)


def blend_factor(Ts: float, T, tiny: float):
    """β = min(1, 2 Ts / T_b), each of the two lags' (T_b / 2 apiece): T_b ≤ 2 Ts takes the new
    gains at once (`tiny`: the type's smallest normal, the divisor's floor)."""
    return ca.fmin(1.0, 2.0 * Ts / ca.fmax(T, tiny))
