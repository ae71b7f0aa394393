"""End stops. A state kept in [lo, hi] by holding its outward rate and projecting after each substep,
and the stiff, damped end stops of the joint limits and the cylinder strokes (E-37).

The spool stroke (E-15) and the chamber pressures (E-16) are held this way:

- `hold` is the rate inside the model: zeroed where the value is at or past a stop and the rate
  points further out, so that the right-hand side is well-posed for any state;
- `project` is the projection Π of (E-28): the value clipped to [lo, hi] and the outward rate
  zeroed, applied by the fixed-step integrator after every substep.

The joint limits and the strokes are not clipped: `end_stop_force` is a spring-damper that pushes
back beyond them (E-37), so the motion stays smooth and the stop's energy is accounted for.

Written once over `vdcgen.mathops`: numpy (elementwise) and CasADi (the compiled plant).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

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


# ---------------------------------------------------------------- stiff, damped end stops
@dataclass(frozen=True)
class StopParams:
    """The end stops of the joint limits and the cylinder strokes (E-37): a spring-damper that
    engages beyond a limit, tuned per joint to `frequency` and `damping` against the joint's
    inertia (vdcgen.plant.machine); a cylinder's stroke end gets the stiffness of its joint's stop
    through the lever, k_x = k / J_x²."""
    frequency: float = 200.0        # Hz, the stop's natural frequency against the joint inertia
    damping: float = 0.7            # ζ of the stop


def stop_gains(p: StopParams, inertia):
    """(k, d) of a stop against `inertia` [kg m² or kg]: k = I (2π f)², d = 2 ζ sqrt(k I)."""
    k = inertia * (2.0 * math.pi * p.frequency) ** 2
    return k, 2.0 * p.damping * (k * inertia) ** 0.5


def end_stop_force(value, rate, lo, hi, k, d):
    """The stop's force (torque) on `value`: −max(k δ + d v, 0) past hi with δ = value − hi,
    +max(k δ − d v, 0) past lo with δ = lo − value, 0 inside; it never pulls   (E-37)"""
    m = ops(value, rate)
    over, under = value - hi, lo - value
    push_down = m.where(over > 0.0, -m.fmax(k * over + d * rate, 0.0), 0.0)
    push_up = m.where(under > 0.0, m.fmax(k * under - d * rate, 0.0), 0.0)
    return push_down + push_up


def stop_energy(value, lo, hi, k):
    """½ k δ² beyond either limit [J], the potential of the stop's spring."""
    m = ops(value)
    over, under = m.fmax(value - hi, 0.0), m.fmax(lo - value, 0.0)
    return 0.5 * k * (over * over + under * under)
