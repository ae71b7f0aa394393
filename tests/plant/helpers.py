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


def rk4(f, z, h, n, project=lambda z: z):
    """n substeps of the plant's RK4 with projection (E-28) of ż = f(z); the trajectory (n+1, ...)."""
    out = [np.asarray(z, dtype=float)]
    for _ in range(n):
        out.append(rk4_step(f, out[-1], h, project))
    return np.array(out)
