"""TRAJ.yaml of `vdcgen excite`: the excitation as a scenario `vdcgen simulate` runs (free space,
its path the joint-space Fourier series of vdcgen.sim.joint_path) and a rig can play (q(t) from
the coefficients by (E-67)), with a header of what was achieved and the bounds it keeps."""
from __future__ import annotations

import numpy as np

from ..output_paths import atomic_write
from ..sim.joint_path import FourierPath
from ..sim.path import task_coordinates
from ..sim.scenario import MAX_DURATION
from .excite import EFFORT_SHARE, Excitation

SETTLE = 1.0          # s held at rest after the last cycle


def _row(v) -> str:
    return "[" + ", ".join(repr(float(x)) for x in np.ravel(v)) + "]"


def start_of(model, path: FourierPath) -> np.ndarray:
    """χ(q(0)): the task coordinates of {G} where the series begins."""
    frame, axes = model.spec.contact.frame, model.spec.contact.axes
    p, R = model.forward_kinematics(frame, path.series([0.0])[0][0])
    return task_coordinates(axes, p, R)


def scenario_text(model, ex: Excitation, spec_name: str) -> str:
    p, b = ex.path, ex.bounds
    lo, hi = b.limits
    joints = ", ".join(f"{j.name} [{lo[k]:g}, {hi[k]:g}] within [{b.lower[k]:.4g}, {b.upper[k]:.4g}]"
                       for k, j in enumerate(model.joints))
    floor = (f"{{G}} at or above {b.floor:g} m along -gravity (least clearance {ex.worst['floor_clearance_m']:.3g} m)"
             if b.floor is not None else "no floor given (--floor): the joint limits bound the workspace")
    lines = [
        f"# vdcgen excite {spec_name}: an excitation trajectory for the {ex.base.rank} base parameters (E-66)",
        f"# condition number of the stacked base regressor over one period: {ex.cond:.6g} "
        f"(the seeded initial guess: {ex.cond_initial:.6g}); {ex.iterations} SLSQP iterations, {ex.seconds:.1f} s",
        f"# duration: a period of {p.period:g} s (omega_f = {p.omega:.6g} rad/s), {p.harmonics} harmonics, "
        f"then {SETTLE:g} s at rest",
        f"# bounds: joints {joints}",
        f"# rates: |dq| <= {b.rate_share:g} x the valve's full flow (E-41) at each pose "
        f"(largest share on a fine grid: {ex.worst['rates']:.3f})",
        f"# efforts: |tau| <= {EFFORT_SHARE:g} x the relief's effort through the lever (E-43) at each pose "
        f"(largest share: {ex.worst['efforts']:.3f})",
        f"# workspace: {floor}",
        "# q_i(t) = q0_i + sum_k a_ik/(omega_f k) sin(omega_f k t) - b_ik/(omega_f k) cos(omega_f k t)   (E-67)",
        f"name: excite-{spec_name}",
        f"description: \"Excitation for identification ({ex.base.rank} base parameters, cond {ex.cond:.4g})\"",
        f"start: {_row(start_of(model, p))}   # chi(q(0)): the machine starts at rest there",
        f"duration: {p.duration + SETTLE!r}",
        "path:",
        "  joints:                # " + ", ".join(j.name for j in model.joints),
        f"    period: {p.period!r}",
        f"    cycles: {p.cycles}",
        f"    q0: {_row(p.q0)}",
        "    a:",
        *[f"      - {_row(r)}" for r in p.a],
        "    b:",
        *[f"      - {_row(r)}" for r in p.b],
        "surface: null           # free space",
        "force: measured         # an ideal force sensor (zero in free space): the impedance sees no estimate's error",
        "delay: 1",
        "noise: true",
    ]
    return "\n".join(lines) + "\n"


def write(path, model, ex: Excitation, spec_name: str):
    return atomic_write(path, scenario_text(model, ex, spec_name), "the trajectory")


__all__ = ["write", "scenario_text", "start_of", "MAX_DURATION"]
