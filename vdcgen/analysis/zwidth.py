"""The Z-width map: which contact stiffnesses, and which target impedances, the sampled loop holds
stably (docs/zwidth.md; the paper's Remark 5 names the Z-width but does not compute it).

    sweep      every k of a log grid: the pressing equilibrium's PointResult (vdcgen.analysis.point)
    boundary   the stable band that starts at the grid's lowest k, its upper edge refined by
               BISECTIONS bisections in log k: k_max_stable is the stable end of the bracket
    plane      at one k, a grid over (D_d,n, K_d,n), the target impedance on the compliant task axis n
               (the one along the contact plane's normal, vdcgen.analysis.case.CompliantAxis: y on
               the rig, z for a horizontal table under a z-up arm), with Condition 1 for the gains
               (P-32), (P-33)
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .case import Case, CompliantAxis, with_impedance
from .point import LoopAnalysis, PointResult

K_RANGE = (1.0e3, 1.0e7)     # N/m, the default grid
K_POINTS = 25
BISECTIONS = 8               # of the first unstable grid interval: 2⁻⁸ of its log width
PLANE_POINTS = 7             # per axis, D_d,n and K_d,n each from 1/10 to 10 times the spec's
PLANE_SPAN = 10.0


def k_grid(k_min: float = K_RANGE[0], k_max: float = K_RANGE[1], points: int = K_POINTS) -> np.ndarray:
    return np.logspace(math.log10(k_min), math.log10(k_max), points) if points > 1 else np.array([k_min])


def sweep(analysis: LoopAnalysis, ks, progress=print) -> list[PointResult]:
    out = []
    for i, k in enumerate(ks):
        r = analysis.contact(float(k))
        out.append(r)
        progress(f"  k = {k:9.3g} N/m: {'stable  ' if r.stable else 'UNSTABLE'} ρ = {r.spectral_radius:.5f}"
                 f"  ({i + 1}/{len(ks)})")
    return out


@dataclass
class Boundary:
    k_max_stable: float | None        # the stable end of the refined bracket; None: unstable at the lowest k
    k_first_unstable: float | None    # its unstable end; None: stable over the whole grid
    bands: list = field(default_factory=list)     # [k_lo, k_hi] of every run of stable grid points


def boundary(analysis: LoopAnalysis, points: list[PointResult]) -> Boundary:
    ks, ok = [p.k for p in points], [p.stable for p in points]
    bands, start = [], None
    for k, s, prev in zip(ks, ok, [None] + ks[:-1]):
        if s and start is None:
            start = k
        if not s and start is not None:
            bands.append([start, prev])
            start = None
    if start is not None:
        bands.append([start, ks[-1]])
    if not ok[0]:
        return Boundary(None, ks[0], bands)
    if all(ok):
        return Boundary(ks[-1], None, bands)
    i = ok.index(False)
    lo, hi = math.log(ks[i - 1]), math.log(ks[i])
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if analysis.contact(math.exp(mid), impedance=False).stable else (lo, mid)
    return Boundary(math.exp(lo), math.exp(hi), bands)


@dataclass
class Plane:
    k: float
    axis: CompliantAxis               # the task axis whose D_d, K_d vary (vdcgen.analysis.case)
    D: np.ndarray                     # D_d,n [N s/m], the columns
    K: np.ndarray                     # K_d,n [N/m], the rows
    spectral_radius: np.ndarray       # rows K × columns D
    stable: np.ndarray
    spec_point: tuple                 # (D_d,n, K_d,n) of the case


def plane_axes(case: Case, points: int = PLANE_POINTS, span: float = PLANE_SPAN):
    """The grid of D_d,n and K_d,n on the compliant axis n = case.axis, and the case's (D_d,n, K_d,n)."""
    a = case.axis
    D0 = float(np.array(case.controller_spec.impedance.D_d, float)[a, a])
    K0 = float(np.array(case.controller_spec.impedance.K_d, float)[a, a])
    f = np.logspace(-math.log10(span), math.log10(span), points)
    return D0 * f, K0 * f, (D0, K0)


def plane(case: Case, k: float, D, K, spec_point, progress=print) -> Plane:
    rho = np.empty((len(K), len(D)))
    t0 = time.perf_counter()
    n = case.compliant.name
    for i, Kv in enumerate(K):
        for j, Dv in enumerate(D):
            rho[i, j] = LoopAnalysis(with_impedance(case, Dv, Kv)).contact(k, impedance=False).spectral_radius
        progress(f"  plane at k = {k:.3g} N/m: K_d,{n} = {Kv:9.3g} N/m, {int(np.sum(rho[i] < 1))}/{len(D)} "
                 f"D_d,{n} stable  ({time.perf_counter() - t0:.1f} s)")
    return Plane(float(k), case.compliant, np.asarray(D, float), np.asarray(K, float), rho, rho < 1.0, spec_point)


@dataclass
class ZWidthMap:
    case: Case
    free_space: PointResult
    points: list[PointResult]
    boundary: Boundary
    plane: Plane | None
    elapsed_s: float = 0.0


def zwidth_map(case: Case, ks=None, plane_k: float | None = None, plane_points: int = PLANE_POINTS,
               progress=print) -> ZWidthMap:
    """The free-space hold, the sweep over k, the boundary and (plane_points > 0) the plane."""
    t0 = time.perf_counter()
    analysis = LoopAnalysis(case)
    progress(f"zwidth: {case.spec_path} with {case.name}")
    free = analysis.free_space()
    progress(f"  free space: {'stable' if free.stable else 'UNSTABLE'}, ρ = {free.spectral_radius:.5f}")
    points = sweep(analysis, k_grid() if ks is None else ks, progress)
    bound = boundary(analysis, points)
    pl = None
    if plane_points > 0:
        progress(f"  the plane varies D_d and K_d on {case.compliant.describe()}")
        D, K, spec_point = plane_axes(case, plane_points)
        pl = plane(case, case.k if plane_k is None else plane_k, D, K, spec_point, progress)
    return ZWidthMap(case, free, points, bound, pl, time.perf_counter() - t0)
