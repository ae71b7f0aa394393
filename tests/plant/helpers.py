"""Shared helpers of the plant tests."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vdcgen.plant import plant_params_from_spec
from vdcgen.plant.integrator import rk4_step
from vdcgen.spec import load_spec

SPEC = Path(__file__).resolve().parents[2] / "specs" / "hydraulic_2dof.yaml"


def reference_spec():
    return load_spec(SPEC)


def reference_plant(overrides=None):
    return plant_params_from_spec(reference_spec(), overrides)


def of_type(p, type_: str) -> tuple:
    """The actuators of one kind of a PlantParams (its `actuators`) or a Plant (its drives), in
    spec (joint) order."""
    acts = p.actuators if hasattr(p, "actuators") else [d.params for d in p.drives]
    return tuple(a for a in acts if a.type == type_)


def cylinders(p) -> tuple:
    return of_type(p, "hydraulic_cylinder")


def ideals(p) -> tuple:
    return of_type(p, "ideal")


def reference_cylinders(overrides=None) -> tuple:
    return cylinders(reference_plant(overrides))


def rk4(f, z, h, n, project=lambda z: z):
    """n substeps of the plant's RK4 with projection (E-28) of ż = f(z); the trajectory (n+1, ...)."""
    out = [np.asarray(z, dtype=float)]
    for _ in range(n):
        out.append(rk4_step(f, out[-1], h, project))
    return np.array(out)
