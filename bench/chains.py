"""Random non-planar serial chains: the benchmark's machines of N = 2 ... 32 moving joints.

`chain_spec_data(n, seed)` is the spec of a random, non-planar serial chain of n moving joints:
random origins (offsets and rpy), random unit joint axes (never axis-aligned on purpose), about
one prismatic joint in six, random masses, COMs and full (non-diagonal, physically consistent)
inertia tensors; a tool frame on the last link with a 3-axis contact, a target impedance and
ideal actuators, so `vdcgen compile` emits the controller step too. `chain_spec_text` writes it
with vdcgen's spec writer (the one the URDF importer uses); `chain_model` parses it.
"""
from __future__ import annotations

import math

import numpy as np

from vdcgen.spec.schema import Spec, default
from vdcgen.spec.writer import spec_text


def _r(x) -> float:
    """The number as the chain has always been written: 12 significant digits (13 below 1e-4)."""
    x = float(x)
    return float(f"{x:.12g}") if abs(x) >= 1e-4 or x == 0 else float(f"{x:.12e}")


def _v(v) -> list[float]:
    return [_r(x) for x in v]


def _random_rotation(rng) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def _link(rng, k: int, n: int) -> tuple[dict, dict]:
    """Body k + 1 and the joint that moves it."""
    m = rng.uniform(0.5, 3.0) * (1.0 - 0.5 * k / max(1, n))
    com = rng.uniform(-0.08, 0.08, size=3) + np.array([0.0, 0.0, 0.05])
    a, b = rng.uniform(0.004, 0.04, size=2)
    c = rng.uniform(abs(a - b) + 1e-3, a + b - 1e-4) if a + b - 1e-4 > abs(a - b) + 1e-3 else (a + b) / 2
    Rb = _random_rotation(rng)
    I = Rb @ np.diag([a, b, c]) * m @ Rb.T
    body = {"name": f"link{k + 1}", "mass": _r(m), "com": _v(com),
            "inertia": {"ixx": _r(I[0, 0]), "iyy": _r(I[1, 1]), "izz": _r(I[2, 2]),
                        "ixy": _r(I[0, 1]), "ixz": _r(I[0, 2]), "iyz": _r(I[1, 2])}}
    prismatic = k > 0 and rng.uniform() < 1 / 6
    d = rng.normal(size=3)
    xyz = d / np.linalg.norm(d) * rng.uniform(0.08, 0.25) if k > 0 else np.array([0.0, 0.0, 0.1])
    rpy = rng.uniform(-math.pi, math.pi, size=3)
    ax = rng.normal(size=3)
    ax /= np.linalg.norm(ax)
    joint = {"name": f"j{k + 1}", "type": "prismatic" if prismatic else "revolute",
             "parent": "base" if k == 0 else f"link{k}", "child": f"link{k + 1}",
             "origin": {"xyz": _v(xyz), "rpy": _v(rpy)}, "axis": _v(ax),
             "limits": {"lower": -0.2, "upper": 0.2} if prismatic else {"lower": -3.1, "upper": 3.1}}
    return body, joint


def chain_spec_data(n: int, seed: int = 0, name: str | None = None) -> dict:
    """The spec of a random non-planar serial chain with n moving joints, as plain data."""
    rng = np.random.default_rng([n, seed])
    links = [_link(rng, k, n) for k in range(n)]
    return {
        "name": name or f"chain{n}", "gravity": list(default(Spec, "gravity")), "sample_time": 0.001,
        "bodies": [b for b, _ in links], "joints": [j for _, j in links],
        "actuators": [{"name": f"m{k + 1}", "joint": f"j{k + 1}", "type": "ideal"} for k in range(n)],
        "frames": [{"name": "tool", "body": f"link{n}", "origin": {"xyz": [0.0, 0.0, 0.08]}}],
        "contact": {"frame": "tool", "axes": ["x", "y", "z"], "force": "measured"},
        "impedance": {"D_d": [400.0, 400.0, 400.0], "K_d": [4000.0, 4000.0, 4000.0], "gains": "condition_1"},
        "control": {"default": {"K": [200.0, 200.0, 200.0, 20.0, 20.0, 20.0], "rho": 1.0e-3}},
    }


def chain_spec_text(n: int, seed: int = 0, name: str | None = None) -> str:
    """YAML text of `chain_spec_data(n, seed)`."""
    return spec_text(chain_spec_data(n, seed, name),
                     header=[f"Random non-planar serial chain, {n} moving joints, seed {seed} (bench/chains.py)."])


def chain_model(n: int, seed: int = 0):
    from vdcgen.model import Model
    from vdcgen.spec import parse_spec
    return Model(parse_spec(chain_spec_text(n, seed), f"<chain{n}>"))


def random_state(model, seed: int = 0):
    """(q, q̇, q̈): q uniform within the joint limits, q̇ and q̈ standard normal."""
    rng = np.random.default_rng(seed)
    lo = np.array([j.lower for j in model.joints])
    hi = np.array([j.upper for j in model.joints])
    q = rng.uniform(lo, hi)
    dq, ddq = rng.normal(size=(2, model.n_dof))
    return q, dq, ddq
