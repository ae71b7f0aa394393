"""One hydraulic cylinder actuator: valve spool + four-edge valve + chambers + piston friction.

State (last axis), per cylinder:  [s, ṡ, pa, pb]  (spool position [-], spool velocity [1/s],
chamber pressures [Pa]). Inputs: valve command u, piston position x and velocity ẋ (from the
joint through `cylinder.piston_position` / `piston_velocity`). Outputs: the state derivative and
the net force the piston rod exerts on the mechanism, f_p − F_friction(ẋ).

Composition into the machine's state derivative (done by the simulation, not here):

    x, ẋ      = piston_position(link, θ), piston_velocity(link, θ, θ̇)        (§4)
    dz, f     = actuator_derivative(cyl, z, u, x, ẋ)                          (this module)
    τ         = J_x(θ) f                                                      (§4, virtual work)
    θ̈         = ABA(θ, θ̇, τ + J_Gᵀ F_env)                                     (rigid body, Pinocchio)
    after each fixed substep:  z ← project_state(cyl, z)                      (stroke / pressure limits)

Vectorised over cylinders: `stack(cylinders)` turns a sequence of CylinderParams into one whose
numeric fields are arrays; every function here is elementwise, so with z of shape (n, 4) and u, x,
ẋ of shape (n,) one call serves all n cylinders.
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


def forces(c: CylinderParams, state, xdot):
    """(f_p, F_friction): hydraulic piston force (§5) and the friction it has to overcome."""
    z = np.asarray(state, dtype=float)
    pa, pb = limit_pressures(c.chambers, z[..., PA], z[..., PB])
    return piston_force(c.chambers, pa, pb), friction_force(c.friction, xdot)


def actuator_derivative(c: CylinderParams, state, u, x, xdot):
    """(dstate/dt, f_p − friction) for command u at piston position x, velocity ẋ."""
    z = np.asarray(state, dtype=float)
    h = c.chambers
    pa, pb = limit_pressures(h, z[..., PA], z[..., PB])
    ds, dsv = spool_derivative(c.valve, z[..., SPOOL], z[..., SPOOL_VELOCITY], u)     # spool lag
    qa, qb = flows(c.valve, z[..., SPOOL], pa, pb, h.p_supply, h.p_return)           # §5 flows
    dpa, dpb = pressure_derivatives(h, pa, pb, qa, qb, x, xdot)                      # §5 chambers
    force = piston_force(h, pa, pb) - friction_force(c.friction, xdot)
    return np.stack([ds, dsv, dpa, dpb], axis=-1), force


def project_state(c: CylinderParams, state):
    """Apply the spool stroke and pressure limits (the projection after each fixed substep)."""
    z = np.array(state, dtype=float, copy=True)
    z[..., SPOOL], z[..., SPOOL_VELOCITY] = limit_spool(z[..., SPOOL], z[..., SPOOL_VELOCITY])
    z[..., PA], z[..., PB] = limit_pressures(c.chambers, z[..., PA], z[..., PB])
    return z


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
