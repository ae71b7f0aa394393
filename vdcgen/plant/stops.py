"""End stops: a state kept in [lo, hi] by holding its outward rate and projecting after each substep.

The spool stroke (E-15) and the chamber pressures (E-16) are held this way:

- `hold` is the rate inside the model: zeroed where the value is at or past a stop and the rate
  points further out, so that the right-hand side is well-posed for any state;
- `project` is the projection Π of (E-28): the value clipped to [lo, hi] and the outward rate
  zeroed, applied by the fixed-step integrator after every substep.

Written once over `vdcgen.mathops`: numpy (elementwise) and CasADi (the compiled plant).
"""
from __future__ import annotations

from ..mathops import ops


def outward(value, rate, lo, hi):
    """True where `value` is at or past a stop and `rate` points further out of [lo, hi]."""
    m = ops(value, rate)
    return m.logic_or(m.logic_and(value >= hi, rate > 0.0), m.logic_and(value <= lo, rate < 0.0))


def hold(value, rate, lo, hi):
    """The rate of `value`, zeroed where it would push `value` further out of [lo, hi]."""
    return ops(value, rate).where(outward(value, rate, lo, hi), 0.0, rate)


def project(value, rate, lo, hi):
    """(value clipped to [lo, hi], its rate zeroed where it points out of a stop it sits at)."""
    clipped = ops(value, rate).clip(value, lo, hi)
    return clipped, hold(clipped, rate, lo, hi)
