"""Shared helpers of the plant tests."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vdcgen.plant import plant_params_from_spec
from vdcgen.spec import load_spec

SPEC = Path(__file__).resolve().parents[2] / "specs" / "hydraulic_2dof.yaml"


def reference_spec():
    return load_spec(SPEC)


def reference_plant(overrides=None):
    return plant_params_from_spec(reference_spec(), overrides)


def rk4(f, z, h, n, project=lambda z: z):
    """n fixed RK4 steps of ż = f(z), projecting after each; returns the trajectory (n+1, ...)."""
    out = [np.asarray(z, dtype=float)]
    z = out[0]
    for _ in range(n):
        k1 = f(z)
        k2 = f(z + 0.5 * h * k1)
        k3 = f(z + 0.5 * h * k2)
        k4 = f(z + h * k3)
        z = project(z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))
        out.append(z)
    return np.array(out)
