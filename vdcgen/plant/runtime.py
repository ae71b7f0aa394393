"""The compiled plant's runtime parameters θ_p: the numbers of the machine a study varies, inputs
of one build instead of constants of a build per draw.

    drives    each actuator's friction (Fc, Fv, Fs) (E-18), its valve's four edge
              coefficients (E-14), its bulk modulus β (E-16), a passive joint's damping, and the
              (k, d) of its own end stops (E-37)
    stops     the (k, d) of every limited joint's end stops (E-37)
    contact   the plane's k, λ, μ and the point it passes through (E-27)
    bodies    every joint's body: its mass m, centre of mass c and rotational inertia I_c about c
              (vdcgen.plant.rnea), the payload override included

`symbolic(plant)` is a view of the plant with those numbers CasADi SX symbols, the symbols' vector
θ_p and the bodies for vdcgen.plant.rnea.Rnea; `values(plant)` is θ_p's numbers, in the same order,
and `keyed(plant)` the plant's parameters and rigid body with them zeroed, what the build is made
of besides θ_p. Everything else (the geometry, pressures, the spool, the contact's normal and
exponent, the integrator) stays a constant of the C: a change of it is a new build.
"""
from __future__ import annotations

import copy
from dataclasses import fields, is_dataclass, replace

import casadi as ca
import numpy as np

FIELDS = frozenset({"coulomb", "viscous", "static", "cp1", "cn1", "cp2", "cn2", "beta", "damping", "k", "mu"})
POINTS = frozenset({"point"})     # a point of the contact's plane: its three coordinates
INERTIA = ("xx", "xy", "xz", "yy", "yz", "zz")      # the upper triangle of I_c


def _dataclass(obj, path: str, leaf):
    """obj with every float field named in FIELDS (in nested dataclasses too) replaced by leaf(path, value)."""
    changes = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        if is_dataclass(v) and not isinstance(v, type):
            changes[f.name] = _dataclass(v, f"{path}.{f.name}", leaf)
        elif f.name in FIELDS and isinstance(v, float):
            changes[f.name] = leaf(f"{path}.{f.name}", v)
        elif f.name in POINTS and v is not None:
            changes[f.name] = tuple(leaf(f"{path}.{f.name}[{a}]", float(x)) for a, x in zip("xyz", v))
    return replace(obj, **changes) if changes else obj


def _nonzero(leaf):
    """leaf for the numbers that are not 0; a 0 stays a constant 0 of the build (the zero products
    of inertia, the lever's zero components, a law's absent term), which CasADi folds away."""
    return lambda name, value: leaf(name, value) if value != 0.0 else 0.0


def _walk(plant, leaf):
    """(drives, joint stops, contact, bodies) of `plant`, each runtime number that is not 0 replaced
    by leaf(name, value), in θ_p's order."""
    leaf = _nonzero(leaf)
    names = [j.name for j in plant.model.joints]
    drives = tuple(replace(d, params=_dataclass(d.params, f"drives[{names[d.joint]}]", leaf),
                           gains=tuple(leaf(f"drives[{names[d.joint]}].stop[{i}]", float(g))
                                       for i, g in enumerate(d.gains)))
                   for d in plant.drives)
    stops = {j: (lo, hi, leaf(f"stops[{names[j]}].k", ks), leaf(f"stops[{names[j]}].d", ds))
             for j, (lo, hi, ks, ds) in plant.joint_stops.items()}
    contact = _dataclass(plant.contact, "contact", leaf) if plant.contact.active else plant.contact
    pm, bodies = plant.pin, []
    for i in range(1, pm.njoints):
        I, body = pm.inertias[i], f"bodies[{pm.names[i]}]"
        c, Ic = np.asarray(I.lever, float), np.asarray(I.inertia, float)
        m = leaf(f"{body}.m", float(I.mass))
        lever = [leaf(f"{body}.c[{a}]", float(c[k])) for k, a in enumerate("xyz")]
        upper = {e: leaf(f"{body}.I[{e}]", float(Ic["xyz".index(e[0]), "xyz".index(e[1])])) for e in INERTIA}
        bodies.append((m, lever, [[upper["".join(sorted(a + b, key="xyz".index))] for b in "xyz"] for a in "xyz"]))
    return drives, stops, contact, bodies


def symbolic(plant):
    """(view, θ_p, bodies): a shallow copy of `plant` whose drives, joint stops and contact hold SX
    symbols for their runtime numbers, the vector of those symbols (with the bodies' last) and the
    bodies as (m, c, I_c) of SX symbols, for Rnea."""
    symbols = []

    def leaf(name, value):
        symbols.append(ca.SX.sym(name))
        return symbols[-1]
    drives, stops, contact, bodies = _walk(plant, leaf)
    view = copy.copy(plant)
    view.drives, view.joint_stops, view.contact = drives, stops, contact
    rigid = [(m, ca.vertcat(*c), ca.vertcat(*[ca.horzcat(*row) for row in I])) for m, c, I in bodies]
    return view, ca.vertcat(*symbols), rigid


def values(plant) -> np.ndarray:
    """θ_p of `plant`: the numbers `symbolic` makes symbols, in its order."""
    out = []

    def leaf(name, value):
        out.append(float(value))
        return value
    _walk(plant, leaf)
    return np.array(out, float)


def names(plant) -> tuple[str, ...]:
    """A name for every entry of θ_p: drives[lift].friction.coulomb, bodies[tilt].m, ..."""
    out = []

    def leaf(name, value):
        out.append(name)
        return value
    _walk(plant, leaf)
    return tuple(out)


def keyed(plant):
    """(the plant's parameters, its Pinocchio model) with every runtime number 1 where it is not 0:
    what its build is made of besides θ_p (vdcgen.plant.compiled.inputs_key), the pattern of its
    zeros (constants of the build) included."""
    mark = lambda n, v: float(v != 0.0)                            # noqa: E731
    params = replace(plant.params, actuators=tuple(_dataclass(a, "", mark) for a in plant.params.actuators),
                     contact=_dataclass(plant.params.contact, "", mark), payload_mass=None, nominal_payload_mass=None)
    pm = plant.pin.copy()
    for i in range(1, pm.njoints):
        I = pm.inertias[i]
        pm.inertias[i] = I.__class__(float(I.mass != 0.0), (np.asarray(I.lever) != 0.0).astype(float),
                                     (np.asarray(I.inertia) != 0.0).astype(float))
    return params, pm
