"""The Z-width map: which contact stiffnesses, and which target impedances, the sampled loop holds
stably (docs/zwidth.md; the paper's Remark 5 names the Z-width but does not compute it).

    sweep      every k of a log grid: the pressing equilibrium's PointResult (vdcgen.analysis.point),
               a point with no equilibrium from the static guess continued from its solved
               neighbours (vdcgen.analysis.continuation); its verdict is stable, unstable or
               "no equilibrium", which is neither
    boundary   the stable bands (runs of stable points, broken only by unstable ones), the first
               band's upper edge refined by BISECTIONS bisections in log k between a stable and an
               unstable point: k_max_stable is the stable end of the bracket; more than half of the
               grid without an equilibrium is no verdict
    plane      at one k, a grid over (D_d,n, K_d,n), the target impedance on the compliant task axis n
               (the one along the contact plane's normal, vdcgen.analysis.case.CompliantAxis: y on
               the rig, z for a horizontal table under a z-up arm), with Condition 1 for the gains
               (P-32), (P-33): one loop per side, the cells' gains its runtime params
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..spec.schema import GainRange, Retune
from . import continuation
from .case import Case, CompliantAxis, with_impedance
from .point import STABLE, UNSOLVED, UNSTABLE, LoopAnalysis, PointResult

K_RANGE = (1.0e3, 1.0e7)     # N/m, the default grid
K_POINTS = 25
BISECTIONS = 8               # of the first unstable grid interval: 2⁻⁸ of its log width
PLANE_POINTS = 7             # per axis, D_d,n and K_d,n each from 1/10 to 10 times the spec's
PLANE_SPAN = 10.0


def k_grid(k_min: float = K_RANGE[0], k_max: float = K_RANGE[1], points: int = K_POINTS) -> np.ndarray:
    return np.logspace(math.log10(k_min), math.log10(k_max), points) if points > 1 else np.array([k_min])


def describe(r: PointResult) -> str:
    """A point's verdict in one progress line's words."""
    if not r.solved:
        return f"no equilibrium ({r.error})"
    return f"{'stable  ' if r.stable else 'UNSTABLE'} ρ = {r.spectral_radius:.5f}" + (
        f" (continued from k = {r.continued_from:.3g})" if r.continued_from is not None else "")


def sweep(analysis: LoopAnalysis, ks, progress=print) -> list[PointResult]:
    """Every k from the static guess, then every unsolved one continued from its solved neighbours
    (vdcgen.analysis.continuation), in ascending k, so that a recovered point serves the next."""
    out = []
    for i, k in enumerate(ks):
        out.append(analysis.contact(float(k)))
        progress(f"  k = {k:9.3g} N/m: {describe(out[-1])}  ({i + 1}/{len(ks)})")
    for i in [i for i, r in enumerate(out) if not r.solved]:
        out[i] = continuation.recover(analysis, out[i], out)
        if out[i].solved:
            progress(f"  k = {out[i].k:9.3g} N/m: {describe(out[i])}")
    unsolved = [r.k for r in out if not r.solved]
    if unsolved:
        progress(f"  no equilibrium, after continuation, at {len(unsolved)} of {len(out)} k: "
                 + ", ".join(f"{k:.3g}" for k in unsolved))
    return out


@dataclass
class Boundary:
    k_max_stable: float | None        # the stable end of the refined bracket; None: unstable at the lowest
                                      # solved k, or no verdict (mostly_unsolved)
    k_first_unstable: float | None    # its unstable end; None: no unstable point above the first band
    bands: list = field(default_factory=list)     # [k_lo, k_hi]: runs of stable points, broken only by unstable ones
    unsolved: list = field(default_factory=list)  # the grid's ks without an equilibrium (after continuation)
    points: int = 0                   # of the grid
    note: str | None = None           # why the bisection stopped before BISECTIONS

    @property
    def mostly_unsolved(self) -> bool:
        """More than half of the grid has no equilibrium: not a stability verdict."""
        return 2 * len(self.unsolved) > self.points

    def headline(self) -> str:
        n = len(self.unsolved)
        if self.mostly_unsolved:
            return (f"no stability verdict: {n} of {self.points} points have no equilibrium "
                    f"(k = {', '.join(f'{k:.3g}' for k in self.unsolved)} N/m)")
        if self.k_max_stable is None:
            head = "none (unstable at the lowest k)" if self.k_first_unstable is not None else "none"
        else:
            top = " (stable over the whole grid)" if not n else " (no unstable point on the grid)"
            head = f"{self.k_max_stable:.4g} N/m" + (top if self.k_first_unstable is None
                                                    else f" (unstable from {self.k_first_unstable:.4g})")
        if n:
            head += (f"; {n} of {self.points} points have no equilibrium (k = "
                     f"{', '.join(f'{k:.3g}' for k in self.unsolved)} N/m), neither stable nor unstable")
        return head + (f"; {self.note}" if self.note else "")


def stable_bands(points: list[PointResult]) -> list:
    """[k_lo, k_hi] of every run of stable points: an unstable point ends a run, a point without an
    equilibrium does not (nor does it start or end one)."""
    bands, start, last = [], None, None
    for p in points:
        if p.verdict == STABLE:
            start = p.k if start is None else start
            last = p.k
        elif p.verdict == UNSTABLE and start is not None:
            bands.append([start, last])
            start = None
    return bands + ([[start, last]] if start is not None else [])


def boundary(analysis: LoopAnalysis, points: list[PointResult]) -> Boundary:
    """The first stable band's upper edge, refined by bisection between its last stable point and
    the first unstable one above it (a point without an equilibrium is neither: the bracket is
    always a stable/unstable pair, and a midpoint that no continuation solves stops the bisection)."""
    bands = stable_bands(points)
    unsolved = [p.k for p in points if not p.solved]
    out = Boundary(None, None, bands, unsolved, len(points))
    decided = [p for p in points if p.solved]
    if out.mostly_unsolved or not decided:
        return out
    if not decided[0].stable:
        out.k_first_unstable = decided[0].k
        return out
    lo = next(p for p in decided if p.k == bands[0][1])
    hi = next((p for p in decided if p.k > lo.k and not p.stable), None)
    if hi is None:
        out.k_max_stable = lo.k
        return out
    for _ in range(BISECTIONS):
        r = analysis.contact(math.sqrt(lo.k * hi.k), impedance=False)
        if not r.solved:
            r = continuation.recover(analysis, r, [lo, hi], impedance=False)
        if not r.solved:
            out.note = f"the bisection stopped at k = {r.k:.4g} N/m: no equilibrium there"
            break
        lo, hi = (r, hi) if r.stable else (lo, r)
    out.k_max_stable, out.k_first_unstable = lo.k, hi.k
    return out


@dataclass
class Plane:
    k: float
    axis: CompliantAxis               # the task axis whose D_d, K_d vary (vdcgen.analysis.case)
    D: np.ndarray                     # D_d,n [N s/m], the columns
    K: np.ndarray                     # K_d,n [N/m], the rows
    spectral_radius: np.ndarray       # rows K × columns D (nan: no equilibrium)
    verdict: np.ndarray               # STABLE, UNSTABLE or UNSOLVED per cell
    spec_point: tuple                 # (D_d,n, K_d,n) of the case
    errors: dict = field(default_factory=dict)    # (row, column) → why there is no equilibrium

    @property
    def stable(self) -> np.ndarray:
        return self.verdict == STABLE


def plane_axes(case: Case, points: int = PLANE_POINTS, span: float = PLANE_SPAN):
    """The grid of D_d,n and K_d,n on the compliant axis n = case.axis, and the case's (D_d,n, K_d,n)."""
    a = case.axis
    D0 = float(np.array(case.controller_spec.impedance.D_d, float)[a, a])
    K0 = float(np.array(case.controller_spec.impedance.K_d, float)[a, a])
    f = np.logspace(-math.log10(span), math.log10(span), points)
    return D0 * f, K0 * f, (D0, K0)


def plane_case(case: Case, D, K, spec_point) -> Case:
    """The case at its own (D_d,n, K_d,n) with the gains by Condition 1 (as every cell has them,
    with_impedance) and a retune box that holds the plane: D_d,n and K_d,n over their grid, every
    other gain at its value, so that the step with its params input accepts each cell's."""
    base = with_impedance(case, *spec_point)
    spec, a = base.controller_spec, case.axis

    def entry(M, values) -> GainRange:
        lo, hi = np.diag(np.array(M, float)).copy(), np.diag(np.array(M, float)).copy()
        lo[a], hi[a] = min(np.min(values), lo[a]), max(np.max(values), hi[a])
        return GainRange("absolute", tuple(lo), tuple(hi))
    box = Retune((("D_d", entry(spec.impedance.D_d, D)), ("K_d", entry(spec.impedance.K_d, K))))
    return replace(base, controller_spec=replace(spec, retune=box))


def plane(case: Case, k: float, D, K, spec_point, progress=print) -> Plane:
    """ρ and the verdict of every (D_d,n, K_d,n): the loop built once per side at k with the step's
    params an input (`plane_case`), each cell's params bound into it; a cell the static guess does
    not solve is started from its solved neighbour's equilibrium (the row's previous cell, else
    the cell above)."""
    t0 = time.perf_counter()
    analysis = LoopAnalysis(plane_case(case, D, K, spec_point), runtime=True)
    built = analysis.contact_loops(k)
    lay, P0 = analysis.ctrl.params_layout, analysis.ctrl.default_params()
    a, n = case.axis, case.compliant.name
    rho = np.full((len(K), len(D)), np.nan)
    verdict = np.full((len(K), len(D)), UNSOLVED, dtype=object)
    solved, errors = {}, {}
    for i, Kv in enumerate(K):
        for j, Dv in enumerate(D):
            P = P0.copy()
            P[lay["D_d"].start + a], P[lay["K_d"].start + a] = Dv, Kv
            r = analysis.contact_with(k, built, P, Kv)
            for nb in [(i, j - 1), (i - 1, j)]:
                if not r.solved and not r.unholdable and nb in solved:
                    r = analysis.contact_with(k, built, P, Kv, solved[nb].guesses())
            if r.solved:
                solved[i, j], rho[i, j] = r, r.spectral_radius
            else:
                errors[i, j] = r.error
            verdict[i, j] = r.verdict
        counts = {v: int(np.sum(verdict[i] == v)) for v in (STABLE, UNSTABLE, UNSOLVED)}
        progress(f"  plane at k = {k:.3g} N/m: K_d,{n} = {Kv:9.3g} N/m: D_d,{n} {counts[STABLE]} stable, "
                 f"{counts[UNSTABLE]} unstable, {counts[UNSOLVED]} no equilibrium  ({time.perf_counter() - t0:.1f} s)")
    return Plane(float(k), case.compliant, np.asarray(D, float), np.asarray(K, float), rho, verdict, spec_point,
                 errors)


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
    progress(f"  free space: {describe(free)}")
    points = sweep(analysis, k_grid() if ks is None else ks, progress)
    bound = boundary(analysis, points)
    pl = None
    if plane_points > 0:
        progress(f"  the plane varies D_d and K_d on {case.compliant.describe()}")
        D, K, spec_point = plane_axes(case, plane_points)
        pl = plane(case, case.k if plane_k is None else plane_k, D, K, spec_point, progress)
    return ZWidthMap(case, free, points, bound, pl, time.perf_counter() - t0)
