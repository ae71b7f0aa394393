"""One valve-controlled hydraulic actuator in its own coordinate x: valve spool + four-edge valve +
chambers + friction. A cylinder (x the piston position, vdcgen.plant.actuators.hydraulic_cylinder)
and a motor (x the shaft angle, vdcgen.plant.actuators.hydraulic_motor) are this, each with its
own kinematics and chamber volumes.

State: z = [s, ṡ, pa, pb] (spool position [-], spool velocity [1/s], chamber pressures [Pa]).
Inputs: the valve command u, the actuator's x and ẋ (from the joint), the chamber volumes Va, Vb.
Output: the rate of z and the net force (torque) of the actuator on the mechanism, f_p − F(ẋ):

    pa, pb    = clip to [p_min, p_max]                             (E-16)
    ṡ, s̈      = spool lag, held at the stroke stops                (E-15)
    Qa, Qb    = valve flows through ν                              (E-13), (E-14)
    ṗa, ṗb    = chamber rates, held at the pressure limits         (E-16), (E-54)
    force     = Aa pa − Ab pb − F(ẋ)                               (E-17), (E-18)
    after each fixed substep:  z ← Π(z), stroke and pressure limits    (E-28)

`valve_chamber_rates` and `project_hydraulic` take and return the four components of z as a tuple
and are written over `vdcgen.mathops`: the compiled plant calls them with CasADi SX.
`actuator_rates` is a cylinder's (its volumes at x). `actuator_derivative` and `project_state` are
the numpy forms on arrays whose last axis is z; with `stack(cylinders)`, whose numeric fields are
arrays over the cylinders, one call serves all of them. The parameters `c` are any with `chambers`
(ChamberParams), `valve` (ValveParams) and `friction` (PlantFriction): both hydraulic kinds'.
"""
from __future__ import annotations

from dataclasses import fields, is_dataclass, replace
from typing import Sequence

import numpy as np

from .chambers import limit_pressures, piston_force, pressure_rates, volumes
from .friction import friction_force
from .overrides import apply, error, join
from .valve import flows, limit_spool, spool_derivative

STATE_NAMES = ("spool", "spool_velocity", "pa", "pb")
SPOOL, SPOOL_VELOCITY, PA, PB = range(4)
PRESSURES = (PA, PB)
GROUPS = ("friction", "hydraulics", "valve")      # the override groups of a hydraulic actuator
SCALES = ("friction", "valve", "beta")            # the PlantScale factors that act on it


def stack(cylinders: Sequence):
    """One CylinderParams whose leaves are arrays over the cylinders (strings become tuples)."""
    def merge(items):
        first = items[0]
        if is_dataclass(first):
            return replace(first, **{f.name: merge([getattr(i, f.name) for i in items]) for f in fields(first)})
        if isinstance(first, str):
            return tuple(items)
        return np.asarray(items)
    return merge(list(cylinders))


def valve_chamber_rates(c, z, u, xdot, va, vb):
    """((ṡ, s̈, ṗa, ṗb), f_p − F(ẋ)) for the components z = (s, ṡ, pa, pb), command u, the
    actuator's ẋ and the chamber volumes va, vb."""
    s, sv, pa, pb = z
    h = c.chambers
    pa, pb = limit_pressures(h, pa, pb)
    ds, dsv = spool_derivative(c.valve, s, sv, u)                                  # (E-15)
    qa, qb = flows(c.valve, s, pa, pb, h.p_supply, h.p_return)                    # (E-13), (E-14)
    dpa, dpb = pressure_rates(h, pa, pb, qa, qb, va, vb, xdot)                    # (E-16), (E-54)
    force = piston_force(h, pa, pb) - friction_force(c.friction, xdot)           # (E-17), (E-18)
    return (ds, dsv, dpa, dpb), force


def actuator_rates(c, z, u, x, xdot):
    """`valve_chamber_rates` of a cylinder at piston position x (its volumes (E-16))."""
    return valve_chamber_rates(c, z, u, xdot, *volumes(c.chambers, x))


def project_hydraulic(c, z):
    """Π of (E-28) on the components z = (s, ṡ, pa, pb): the spool stroke and the pressure limits."""
    s, sv, pa, pb = z
    return (*limit_spool(s, sv), *limit_pressures(c.chambers, pa, pb))


def _components(state):
    z = np.asarray(state, dtype=float)
    return tuple(z[..., i] for i in range(4))


def forces(c, state, xdot):
    """(f_p, F(ẋ)): the hydraulic piston force (E-17) and the friction it has to overcome (E-18)."""
    _, _, pa, pb = _components(state)
    pa, pb = limit_pressures(c.chambers, pa, pb)
    return piston_force(c.chambers, pa, pb), friction_force(c.friction, xdot)


def actuator_derivative(c, state, u, x, xdot):
    """(dstate/dt, f_p − F(ẋ)) of a cylinder's `actuator_rates` on an array whose last axis is [s, ṡ, pa, pb]."""
    rates, force = actuator_rates(c, _components(state), u, x, xdot)
    return np.stack(np.broadcast_arrays(*rates), axis=-1), force


def project_state(c, state):
    """`project_hydraulic` on an array whose last axis is [s, ṡ, pa, pb]."""
    return np.stack(np.broadcast_arrays(*project_hydraulic(c, _components(state))), axis=-1)


class HoldingError(ValueError):
    """No rest state holds the force: a chamber pressure would lie outside [p_min, p_max].
    `index` is the first such entry of a stack; `pa`, `pb`, `force` are its numbers; `actuator`
    its name, when known."""

    def __init__(self, index: int, force: float, pa: float, pb: float, p_min: float, p_max: float,
                 actuator: str | None = None):
        self.index, self.force, self.pa, self.pb, self.p_min, self.p_max = index, force, pa, pb, p_min, p_max
        self.actuator = actuator
        super().__init__(f"holding {force:.4g} N needs pa = {pa / 1e6:.4g} MPa, pb = {pb / 1e6:.4g} MPa, "
                         f"outside the chamber pressure limits [{p_min / 1e6:.4g}, {p_max / 1e6:.4g}] MPa")


def holding_state(c, force, pb=None):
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


def rest(c, force, pressures=None) -> tuple:
    """(s, ṡ, pa, pb) at rest delivering `force` (its own coordinate): `holding_state`, or the
    pressures `pressures(c, force)` → (pa, pb) with the spool closed. HoldingError names `c`."""
    if pressures is not None:
        return (0.0, 0.0, *map(float, pressures(c, force)))
    try:
        return tuple(map(float, holding_state(c, force)))
    except HoldingError as err:
        err.actuator = c.name
        raise


# ------------------------------------------------------------------ overrides and variants
def with_overrides(c, layers, hydraulics: dict | None = None):
    """`c` with the override groups friction, hydraulics, valve of every layer (mapping, key path)
    applied in order. `hydraulics` passes `overrides.apply`'s aliases and hidden fields for the
    chambers (a motor's displacement)."""
    for d, path in layers:
        for key in d:
            if key not in GROUPS:
                raise error(join(path, key), "unknown key", "one of: " + ", ".join(GROUPS))
        friction = apply(c.friction, d.get("friction", {}), join(path, "friction"))
        chambers = apply(c.chambers, d.get("hydraulics", {}), join(path, "hydraulics"), **(hydraulics or {}))
        if chambers.p_return >= chambers.p_supply:
            raise error(join(path, "hydraulics"), f"p_return {chambers.p_return:g} Pa is not below "
                        f"p_supply {chambers.p_supply:g} Pa", "p_return < p_supply")
        valve = apply(c.valve, d.get("valve", {}), join(path, "valve"), {"c": ("cp1", "cn1", "cp2", "cn2")})
        c = replace(c, friction=friction, chambers=chambers, valve=valve)
    return c


def scaled(c, scale):
    """`c` with the PlantScale factors: Coulomb, static and viscous friction, the four edges, β."""
    f, v = c.friction, c.valve
    friction = replace(f, coulomb=f.coulomb * scale.friction, static=f.static * scale.friction,
                       viscous=f.viscous * scale.friction)
    valve = replace(v, cp1=v.cp1 * scale.valve, cn1=v.cn1 * scale.valve, cp2=v.cp2 * scale.valve,
                    cn2=v.cn2 * scale.valve)
    return replace(c, friction=friction, valve=valve, chambers=replace(c.chambers, beta=c.chambers.beta * scale.beta))


def without_coulomb(c, leakage):
    """`c` for a linear model: Coulomb and Stribeck friction 0 (viscous kept), the leakage
    coefficient cl replaced by leakage(cl)."""
    return replace(c, friction=replace(c.friction, coulomb=0.0, static=0.0),
                   chambers=replace(c.chambers, leakage=leakage(c.chambers.leakage)))
