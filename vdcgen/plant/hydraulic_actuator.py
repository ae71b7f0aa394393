"""One hydraulic cylinder actuator: valve spool + four-edge valve + chambers + piston friction.

State per cylinder: z = [s, ṡ, pa, pb] (spool position [-], spool velocity [1/s], chamber pressures
[Pa]). Inputs: the valve command u, the piston position x and velocity ẋ (from the joint, (E-38)).
Output: the rate of z and the net force of the piston rod on the mechanism, f_p − F(ẋ):

    pa, pb    = clip to [p_min, p_max]                             (E-16)
    ṡ, s̈      = spool lag, held at the stroke stops                (E-15)
    Qa, Qb    = valve flows through ν                              (E-13), (E-14)
    ṗa, ṗb    = chamber rates, held at the pressure limits         (E-16)
    force     = Aa pa − Ab pb − F(ẋ)                               (E-17), (E-18)
    after each fixed substep:  z ← Π(z), stroke and pressure limits    (E-28)

`actuator_rates` and `project_cylinder` take and return the four components of z as a tuple and
are written over `vdcgen.mathops`: the compiled plant calls them with CasADi SX. `actuator_derivative`
and `project_state` are the numpy forms on arrays whose last axis is z; with `stack(cylinders)`,
whose numeric fields are arrays over the cylinders, one call serves all of them.
"""
from __future__ import annotations

from dataclasses import fields, is_dataclass, replace
from typing import Sequence

import numpy as np

from .chambers import limit_pressures, piston_force, pressure_derivatives
from .friction import friction_force
from .params import CylinderParams
from .valve import flows, limit_spool, spool_derivative

STATE_NAMES = ("spool", "spool_velocity", "pa", "pb")
SPOOL, SPOOL_VELOCITY, PA, PB = range(4)


def stack(cylinders: Sequence[CylinderParams]) -> CylinderParams:
    """One CylinderParams whose leaves are arrays over the cylinders (strings become tuples)."""
    def merge(items):
        first = items[0]
        if is_dataclass(first):
            return replace(first, **{f.name: merge([getattr(i, f.name) for i in items]) for f in fields(first)})
        if isinstance(first, str):
            return tuple(items)
        return np.asarray(items)
    return merge(list(cylinders))


def actuator_rates(c: CylinderParams, z, u, x, xdot):
    """((ṡ, s̈, ṗa, ṗb), f_p − F(ẋ)) for the components z = (s, ṡ, pa, pb), command u, piston x, ẋ."""
    s, sv, pa, pb = z
    h = c.chambers
    pa, pb = limit_pressures(h, pa, pb)
    ds, dsv = spool_derivative(c.valve, s, sv, u)                                  # (E-15)
    qa, qb = flows(c.valve, s, pa, pb, h.p_supply, h.p_return)                    # (E-13), (E-14)
    dpa, dpb = pressure_derivatives(h, pa, pb, qa, qb, x, xdot)                   # (E-16)
    force = piston_force(h, pa, pb) - friction_force(c.friction, xdot)   # (E-17), (E-18)
    return (ds, dsv, dpa, dpb), force


def project_cylinder(c: CylinderParams, z):
    """Π of (E-28) on the components z = (s, ṡ, pa, pb): the spool stroke and the pressure limits."""
    s, sv, pa, pb = z
    return (*limit_spool(s, sv), *limit_pressures(c.chambers, pa, pb))


def _components(state):
    z = np.asarray(state, dtype=float)
    return tuple(z[..., i] for i in range(4))


def forces(c: CylinderParams, state, xdot):
    """(f_p, F(ẋ)): the hydraulic piston force (E-17) and the friction it has to overcome (E-18)."""
    _, _, pa, pb = _components(state)
    pa, pb = limit_pressures(c.chambers, pa, pb)
    return piston_force(c.chambers, pa, pb), friction_force(c.friction, xdot)


def actuator_derivative(c: CylinderParams, state, u, x, xdot):
    """(dstate/dt, f_p − F(ẋ)) of `actuator_rates` on an array whose last axis is [s, ṡ, pa, pb]."""
    rates, force = actuator_rates(c, _components(state), u, x, xdot)
    return np.stack(np.broadcast_arrays(*rates), axis=-1), force


def project_state(c: CylinderParams, state):
    """`project_cylinder` on an array whose last axis is [s, ṡ, pa, pb]."""
    return np.stack(np.broadcast_arrays(*project_cylinder(c, _components(state))), axis=-1)


class HoldingError(ValueError):
    """No rest state holds the force: a chamber pressure would lie outside [p_min, p_max].
    `index` is the first such cylinder of a stack; `pa`, `pb`, `force` are its numbers."""

    def __init__(self, index: int, force: float, pa: float, pb: float, p_min: float, p_max: float):
        self.index, self.force, self.pa, self.pb, self.p_min, self.p_max = index, force, pa, pb, p_min, p_max
        super().__init__(f"holding {force:.4g} N needs pa = {pa / 1e6:.4g} MPa, pb = {pb / 1e6:.4g} MPa, "
                         f"outside the chamber pressure limits [{p_min / 1e6:.4g}, {p_max / 1e6:.4g}] MPa")


def holding_state(c: CylinderParams, force, pb=None):
    """A rest state (spool closed and still) whose piston force is `force` [N].

    By default the low side sits at the return pressure: pb = p_R and pa = (force + Ab pb)/Aa for a
    pushing force, pa = p_R and pb = (Aa pa − force)/Ab for a pulling one. Raises HoldingError
    (a ValueError) when a needed pressure lies outside the chamber pressure limits."""
    h = c.chambers
    force = np.asarray(force, dtype=float)
    if pb is None:
        pull = force < 0
        pb = np.where(pull, (h.Aa * h.p_return - force) / h.Ab, h.p_return)
    pb = np.asarray(pb, dtype=float)
    pa = (force + h.Ab * pb) / h.Aa
    lo, hi = np.broadcast_to(h.p_min, pa.shape), np.broadcast_to(h.p_max, pa.shape)
    bad = np.atleast_1d(~((pa >= lo) & (pa <= hi) & (pb >= lo) & (pb <= hi)))
    if np.any(bad):
        i = int(np.argmax(bad))
        pick = lambda v: float(np.atleast_1d(np.broadcast_to(v, bad.shape))[i])   # noqa: E731
        raise HoldingError(i, pick(force), pick(pa), pick(pb), pick(lo), pick(hi))
    zero = np.zeros_like(pa + pb)
    return np.stack([zero, zero, pa + zero, pb + zero], axis=-1)
