"""The desired task path χ_d(t) of a scenario: quintic rest-to-rest segments, on the task axes of
the spec (x, y, z linear; rx, ry, rz rotational, vdcgen.controller.orientation).

A linear component moves along a straight line. The rotational components, taken together as the
rotation vector φ of the orientation R = exp(φ×) (components a task leaves out are 0), move along
the geodesic of SO(3):

    R(s) = R_0 exp(s ψ×),  ψ = log(R_0ᵀ R_1),   ω = ṡ R_0 ψ,   ω̇ = s̈ R_0 ψ      (base axes)

with s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ the quintic of both. χ_d carries log(R(s)), χ̇_d and χ̈_d carry
ω and ω̇ (on the task's rotational axes). A segment's `to` gives R_1 = exp(φ_1×); its `delta`
turns R_0 by exp(δ×) about the base axes: R_1 = exp(δ×) R_0. Without rotational axes every
component is linear and `delta` adds.

The desired contact force Gf_d of (P-21), (P-30) follows the path too: a segment's `f_d` is its
value at the segment's end, reached along the same quintic from the value before (the spec's
impedance f_d at the start); a segment without one holds it.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

ROTATIONAL = ("rx", "ry", "rz")


@dataclass(frozen=True)
class Segment:
    duration: float
    start: np.ndarray        # χ at the start (task components)
    end: np.ndarray          # χ at the end
    t0: float
    R0: np.ndarray | None = None     # rotation at the start (rotational tasks)
    psi: np.ndarray | None = None    # log(R_0ᵀ R_1), body axes of R_0
    f0: np.ndarray | None = None     # Gf_d at the start and the end (None: the spec's throughout)
    f1: np.ndarray | None = None

    @cached_property
    def delta(self) -> np.ndarray:
        """end − start, once per segment (`sample` runs every controller period)."""
        return self.end - self.start


def rotational_axes(axes) -> list[int]:
    """Indices of the rotational components of a task vector (none without axes)."""
    return [k for k, a in enumerate(axes or ()) if a in ROTATIONAL]


def rotation_of(axes, chi) -> np.ndarray:
    """R = exp(φ×) of the rotational components of χ (zeros for the axes the task leaves out)."""
    phi = np.zeros(3)
    for k in rotational_axes(axes):
        phi[ROTATIONAL.index(axes[k])] = chi[k]
    return pin.exp3(phi)


def _rotation_components(axes, R) -> np.ndarray:
    phi = pin.log3(R)
    return np.array([phi[ROTATIONAL.index(axes[k])] for k in rotational_axes(axes)])


def task_coordinates(axes, p, R) -> np.ndarray:
    """χ of the pose (p, R) on the task axes: p's components, and the rotation vector log(R)'s (E-35)."""
    lin = [k for k, a in enumerate(axes) if a in "xyz"]
    chi = np.zeros(len(axes))
    chi[lin] = [float(p["xyz".index(axes[k])]) for k in lin]
    if rotational_axes(axes):
        chi[rotational_axes(axes)] = _rotation_components(axes, np.asarray(R, float))
    return chi


def target(axes, pos, kind: str, v) -> np.ndarray:
    """χ at the end of a segment from χ = pos: `to` v, `delta` v, or a hold."""
    v = np.asarray(v, float) if v is not None else None
    if kind == "hold":
        return pos.copy()
    rot = rotational_axes(axes)
    lin = [k for k in range(len(pos)) if k not in rot]
    end = v.copy() if kind == "to" else pos + v
    if rot and kind == "delta":
        d = np.zeros(3)
        for k in rot:
            d[ROTATIONAL.index(axes[k])] = v[k]
        end[rot] = _rotation_components(axes, pin.exp3(d) @ rotation_of(axes, pos))
    end[lin] = (v if kind == "to" else pos + v)[lin]
    return end


def segment(axes, duration, start, end, t0, f0=None, f1=None) -> Segment:
    if not rotational_axes(axes):
        return Segment(duration, start, end, t0, f0=f0, f1=f1)
    R0 = rotation_of(axes, start)
    return Segment(duration, start, end, t0, R0, pin.log3(R0.T @ rotation_of(axes, end)), f0, f1)


def force(seg: Segment, tau: float):
    """Gf_d on `seg` at τ ∈ [0, 1] (None: the spec's)."""
    if seg.f0 is None:
        return None
    return seg.f0 + quintic(tau, seg.duration)[0] * (seg.f1 - seg.f0)


def quintic(tau: float, duration: float) -> tuple[float, float, float]:
    """s, ṡ, s̈ of the rest-to-rest quintic at τ = (t − t0) / duration."""
    return (10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5,
            (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4) / duration,
            (60 * tau - 180 * tau ** 2 + 120 * tau ** 3) / duration ** 2)


def sample(axes, seg: Segment, tau: float):
    """χ_d, χ̇_d, χ̈_d on `seg` at τ ∈ [0, 1] (module docstring)."""
    s, ds, dds = quintic(tau, seg.duration)
    d = seg.delta
    chi, dchi, ddchi = seg.start + s * d, ds * d, dds * d
    rot = rotational_axes(axes)
    if rot:
        R = seg.R0 @ pin.exp3(s * seg.psi)
        w = seg.R0 @ seg.psi
        chi[rot] = _rotation_components(axes, R)
        idx = [ROTATIONAL.index(axes[k]) for k in rot]
        dchi[rot], ddchi[rot] = ds * w[idx], dds * w[idx]
    return chi, dchi, ddchi


def quintic_series(tau: np.ndarray, duration: float) -> np.ndarray:
    """`quintic` at every τ of `tau` → (len(tau), 3). Evaluated per τ with `quintic`'s own float
    operations: numpy's vectorised power differs from libm's pow in the last bit, and the record
    must not change."""
    return np.array([quintic(x, duration) for x in tau.tolist()], float).reshape(len(tau), 3)


def sample_series(axes, seg: Segment, tau: np.ndarray):
    """`sample` at every τ of `tau` → χ_d, χ̇_d, χ̈_d of shape (len(tau), m), equal to it to the last
    bit: the same operations, elementwise (the SO(3) exp and log of a rotational task per τ)."""
    q = quintic_series(tau, seg.duration)
    s, ds, dds = q[:, :1], q[:, 1:2], q[:, 2:]
    d = seg.delta
    chi, dchi, ddchi = seg.start + s * d, ds * d, dds * d
    rot = rotational_axes(axes)
    if rot:
        idx = [ROTATIONAL.index(axes[k]) for k in rot]
        w = (seg.R0 @ seg.psi)[idx]
        chi[:, rot] = [pin.log3(seg.R0 @ pin.exp3(sk * seg.psi))[idx] for sk in s[:, 0].tolist()]
        dchi[:, rot], ddchi[:, rot] = ds * w, dds * w
    return chi, dchi, ddchi


def force_series(seg: Segment, tau: np.ndarray):
    """`force` at every τ of `tau` → (len(tau), m) (None: the spec's)."""
    if seg.f0 is None:
        return None
    return seg.f0 + quintic_series(tau, seg.duration)[:, :1] * (seg.f1 - seg.f0)
