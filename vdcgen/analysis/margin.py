"""The stability margin of the sampled loop (E-32) at any value of the controller's tunables, over a
set of operating conditions: the free-space hold and the pressing equilibrium at each contact
stiffness, of one or more scenarios (docs/tune.md).

The loops are built once per condition and side of the valve, with the params as an input
(vdcgen.analysis.loop.bind_params); a value of the tunables costs one Newton solve (from the last
equilibrium of the same condition) and one eigen-decomposition per condition and side.

The margin of a spectrum is its least relative damping   (E-60)

    m = min over the modes outside the quasi-static cluster of  σ / max(ω, ω_min),
    σ = −ln|z| / Ts (the decay rate), ω = |arg z| / Ts (the frequency), ω_min = 2π · MARGIN_FLOOR_HZ,

over the oscillatory modes (ω ≥ ω_min) and the unstable ones (σ < 0), so m < 0 exactly when the
loop is unstable, and for an oscillatory mode m = ζ / √(1 − ζ²), its decay per radian of its
oscillation. A stable mode slower than ω_min does not ring: the task-space error's designed decay
(Λ_χ = K_d D_d⁻¹ under Condition 1 (P-33)) and the chamber pressures' slow levels would otherwise
set the margin, as they set the spectral radius ρ = max |z|, whatever the local loops do.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..controller.params import CHECK, check_function, default_params
from . import equilibrium
from .loop import bind_params
from .modes import Mode, Spectrum, spectrum
from .point import LoopAnalysis
from .tunables import Tunable, params_at, tunables

MARGIN_FLOOR_HZ = 1.0          # ω_min of (E-60)
UNSOLVED = -1.0                # the margin of a condition without an equilibrium (below every stable one)
BANDWIDTH_LO_HZ = 0.01         # the frequency grid of (E-61)
BANDWIDTH_POINTS = 80
SPAN = 10.0                    # each tunable from 1/SPAN to SPAN times the spec's value
BOX_SLACK = 1.0 + 1e-9         # the opened box's ends beyond the span (open_box)
COMMAND_LIMIT = 0.95           # |u| at an equilibrium above this share of the command's range: saturating


def damping_margin(sp: Spectrum, Ts: float) -> tuple[float, Mode | None]:
    """(m, the mode that sets it) of (E-60)."""
    w_min = 2.0 * math.pi * MARGIN_FLOOR_HZ
    best, arg = math.inf, None
    for md in sp.modes:
        z = md.z
        if abs(z) == 0.0:
            continue
        sigma = -math.log(abs(z)) / Ts
        omega = abs(math.atan2(z.imag, z.real)) / Ts
        if omega < w_min and sigma > 0:
            continue                      # slow and stable: it does not ring
        m = sigma / max(omega, w_min)
        if m < best:
            best, arg = m, md
    return (best if arg is not None else math.inf), arg


@dataclass(frozen=True)
class Condition:
    scenario: str
    k: float | None              # N/m; None: the free-space hold

    def describe(self) -> str:
        return f"{self.scenario}, " + ("free space" if self.k is None else f"k = {self.k:.3g} N/m")


@dataclass
class Evaluated:
    condition: Condition
    margin: float                # (E-60); UNSOLVED without an equilibrium
    spectral_radius: float       # nan without an equilibrium
    mode: Mode | None            # the mode that sets the margin
    command: float               # max |u| / its range at the equilibrium (the valve's, or the effort's)
    error: str | None = None
    spectrum: Spectrum | None = None
    bandwidth: np.ndarray | None = None   # Hz, per linear task axis: the free-space hold's tracking (E-61)

    @property
    def stable(self) -> bool:
        return self.error is None and self.spectral_radius < 1.0

    def line(self) -> str:
        if self.error:
            return f"{self.condition.describe()}: {self.error}"
        m = self.mode
        return (f"{self.condition.describe()}: margin {self.margin:.3f}, ρ = {self.spectral_radius:.4f}"
                + (f", mode {m.hz:.1f} Hz ζ = {m.damping:.3f} ({m.state})" if m is not None else "")
                + (f", command at {self.command:.0%} of its range" if self.command > COMMAND_LIMIT else ""))


@dataclass
class _CaseLoops:
    la: LoopAnalysis
    P0: np.ndarray
    tunables: tuple[Tunable, ...]
    conditions: list                  # (Condition, χ_d, plane, f_d)
    loops: dict = field(default_factory=dict)      # (k, side) → (loop, plant)
    warm: dict = field(default_factory=dict)       # (k, side) → the last equilibrium's X


class MarginProblem:
    """The conditions of `cases` (vdcgen.analysis.case.Case): each case's free-space hold and, if it
    presses, its pressing equilibrium at every k of `ks` (None: the case's own k)."""

    def __init__(self, cases, ks=None, span: float = SPAN, progress=lambda msg: None):
        self.cases, self.span = [], span
        for case in cases:
            la = LoopAnalysis(open_box(case, span), runtime=True)
            conds = [(Condition(case.name, None), case.start, None, None)]
            if case.hold is not None:
                for k in (ks if ks is not None else (case.k,)):
                    conds.append((Condition(case.name, float(k)), case.hold, case.plane, case.hold_force))
            self.cases.append(_CaseLoops(la, default_params(la.model), tunables(la.model), conds))
            progress(f"  {case.name}: {len(conds)} conditions, {len(la.sides)} side(s) of the valve")
        self._check = {}

    @property
    def tunables(self) -> tuple[Tunable, ...]:
        """Every tunable of any case, by name in the first case's order (a scenario's overrides may add one)."""
        seen, out = set(), []
        for c in self.cases:
            for t in c.tunables:
                if t.name not in seen:
                    seen.add(t.name)
                    out.append(t)
        return tuple(out)

    def overridden(self, spec_path) -> list[tuple[str, str]]:
        """(tunable, why) of the tunables a scenario sets itself (its spec_overrides): the spec's value
        would not reach that scenario, so neither a tuned one would."""
        from ..model import Model
        from ..spec import load_spec
        own = {t.name: t.base for t in tunables(Model(load_spec(spec_path)))}
        out = {}
        for c in self.cases:
            for t in c.tunables:
                if t.name not in own:
                    out.setdefault(t.name, f"only {c.la.case.name}'s overrides give it")
                elif t.base != own[t.name]:
                    out.setdefault(t.name, f"{c.la.case.name} overrides {t.path}")
        return list(out.items())

    def params(self, ci: int, factors: dict) -> np.ndarray:
        c = self.cases[ci]
        return params_at(c.P0, c.tunables, [factors.get(t.name, 1.0) for t in c.tunables])

    def evaluate(self, factors: dict, only: Condition | None = None) -> list[Evaluated]:
        """Every condition (or `only` that one) at the tunables' factors {name: s} (1 where absent)."""
        out = []
        for ci, c in enumerate(self.cases):
            if only is not None and all(cond != only for cond, *_ in c.conditions):
                continue
            P = self.params(ci, factors)
            refused = self._refused(ci, P)
            for cond, chi_d, plane, f_d in c.conditions:
                if only is not None and cond != only:
                    continue
                if refused:
                    out.append(Evaluated(cond, UNSOLVED, math.nan, None, 0.0, refused))
                    continue
                out.append(self._condition(c, cond, chi_d, plane, f_d, P))
        return out

    def _refused(self, ci: int, P) -> str | None:
        """Why params_check refuses P, else None. Its retune-box bit is the opened box's (open_box): a
        P outside it would make the step fault (PARAMS_INVALID) and the loop be the fail-safe's."""
        c = self.cases[ci]
        if ci not in self._check:
            self._check[ci] = check_function(c.la.model)
        code = int(self._check[ci](P))
        if not code:
            return None
        return "params_check refuses it (" + ", ".join(n for n, (b, _) in CHECK.items() if code & b) + ")"

    def _loop(self, c: _CaseLoops, k, plane, side):
        """(loop, plant) of a condition: the case's loops with the params an input (LoopAnalysis with
        runtime=True), the pressing one built once per side with k an input."""
        key = (k, side)
        if key not in c.loops:
            c.loops[key] = c.la.alone(side) if k is None else c.la.contact_loops(k)[side]
        return c.loops[key]

    def _condition(self, c: _CaseLoops, cond: Condition, chi_d, plane, f_d, P) -> Evaluated:
        la, worst = c.la, None
        K_n = float(P[la.ctrl.params_layout["K_d"]][la.case.axis])
        for side in la.sides:
            loop, plant = self._loop(c, cond.k, plane, side)
            bound = bind_params(loop, P)
            try:
                eq = self._solve(c, (cond.k, side), bound, plant, chi_d, K_n, f_d)
            except equilibrium.EquilibriumError as err:
                return Evaluated(cond, UNSOLVED, math.nan, None, 0.0, f"no equilibrium ({err})")
            X_next, A = (np.asarray(v) for v in bound.linear(eq.X, np.zeros(3), chi_d, eq.f_d)[:2])
            if not np.all(np.isfinite(A)):
                return Evaluated(cond, UNSOLVED, math.nan, None, 0.0, "the linearisation is not finite")
            sp = spectrum(A, bound.Ts, bound.names, equilibrium.scales(bound))
            m, md = damping_margin(sp, bound.Ts)
            u = _command_share(la, bound, eq.X, chi_d, eq.f_d)
            r = Evaluated(cond, m, sp.spectral_radius, md, u, spectrum=sp)
            if cond.k is None:
                r.bandwidth = _bandwidth(bound, eq, chi_d, A, la.model.spec.contact.axes)
            if worst is not None:             # the worse side, with the larger command and the lower bandwidth
                r.command = max(r.command, worst.command)
                if worst.bandwidth is not None:
                    r.bandwidth = np.minimum(r.bandwidth, worst.bandwidth) if r.bandwidth is not None else worst.bandwidth
                if (worst.margin, -worst.spectral_radius) <= (r.margin, -r.spectral_radius):
                    worst.command, worst.bandwidth = r.command, r.bandwidth
                    r = worst
            worst = r
        return worst

    def _solve(self, c: _CaseLoops, key, bound, plant, chi_d, K_n, f_d):
        la = c.la
        X0 = c.warm.get(key)
        if X0 is not None:
            try:
                eq = equilibrium.newton(bound, X0, np.zeros(3), chi_d, bound.f_d if f_d is None else f_d)
                c.warm[key] = eq.X
                return eq
            except equilibrium.EquilibriumError:
                pass                          # from the static guess instead
        eq = equilibrium.solve(bound, plant, chi_d, K_n, la.case.axis, la.q_guess, f_d=f_d)
        c.warm[key] = eq.X
        return eq


def tracking_bandwidth(A, B_ref, C, Ts: float) -> np.ndarray:
    """Hz: per linear task axis i, the lowest frequency where the loop stops following a sinusoidal
    target χ_d,i = e^{jωt} (with its rates χ̇_d = jω χ_d, χ̈_d = −ω² χ_d, as a path gives them):
    |1 − T_ii| > 1 − 1/√2 with T(ω) = C (e^{jωTs} I − A)⁻¹ (B_χ + jω B_χ̇ − ω² B_χ̈), on a log grid
    from BANDWIDTH_LO_HZ to half the Nyquist frequency, refined in log f; that end where it never does
    (E-61). B_ref = [B_χ, B_χ̇, B_χ̈], each with one column per axis of C."""
    A, B_ref, C = (np.asarray(M, float) for M in (A, B_ref, C))
    m = B_ref.shape[1] // 3
    Bx, Bv, Ba = B_ref[:, :m], B_ref[:, m:2 * m], B_ref[:, 2 * m:]
    f = np.geomspace(BANDWIDTH_LO_HZ, 0.25 / Ts, BANDWIDTH_POINTS)
    I = np.eye(A.shape[0])
    tol = 1.0 - 1.0 / math.sqrt(2.0)
    err = []
    for fk in f:
        w = 2.0 * math.pi * fk
        T = C @ np.linalg.solve(np.exp(1j * w * Ts) * I - A, Bx + 1j * w * Bv - w * w * Ba)
        err.append(np.abs(1.0 - np.diag(T)))
    err = np.array(err)
    out = np.full(err.shape[1], f[-1])
    for i in range(err.shape[1]):
        above = np.flatnonzero(err[:, i] > tol)
        if not len(above):
            continue
        k = int(above[0])
        if k == 0:
            out[i] = f[0]
            continue
        a, b = err[k - 1, i] - tol, err[k, i] - tol
        out[i] = float(np.exp(np.log(f[k - 1]) + a / (a - b) * (np.log(f[k]) - np.log(f[k - 1]))))
    return out


def _bandwidth(loop, eq, chi_d, A, axes) -> np.ndarray:
    """The free-space hold's tracking bandwidth on the linear task axes (E-61)."""
    C = np.asarray(loop.linear(eq.X, np.zeros(3), chi_d, eq.f_d)[4])
    B = np.asarray(loop.reference(eq.X, np.zeros(3), chi_d, eq.f_d))
    m, lin = len(axes), [i for i, a in enumerate(axes) if a in "xyz"]
    return tracking_bandwidth(A, B[:, [b * m + i for b in range(3) for i in lin]], C, loop.Ts)


def open_box(case, span: float):
    """The case with its controller's retune box opened to [1/span, span] times the spec's value of
    every tunable (and BOX_SLACK beyond, so that e^{±ln span} of the optimiser's bounds is inside in
    floating point): the step refuses (and fails safe on) a gain outside its box, so the loop of a
    value outside the spec's own box would be the fail-safe's, not the law's."""
    from dataclasses import replace

    from ..model import Model
    from ..spec.schema import GainRange, Retune
    spec = case.controller_spec
    names = [t.name for t in tunables(Model(spec))]
    kept = tuple((n, g) for n, g in spec.retune.gains if n not in names)
    wide = tuple((n, GainRange("scale", (1.0 / (span * BOX_SLACK),), (span * BOX_SLACK,))) for n in names)
    return replace(case, controller_spec=replace(spec, retune=Retune(kept + wide)))


def _command_share(la: LoopAnalysis, loop, X, chi_d, f_d) -> float:
    """max |u| / its limit over the actuators at the equilibrium X (where the new command is the one
    held): near 1 the valve (or the effort) saturates and the linearisation does not describe it."""
    from ..controller.step import command_limit
    u = np.asarray(loop.command(X, np.zeros(3), chi_d, f_d)).ravel()
    lims = [command_limit(j) for j in la.model.joints]
    return max((abs(v) / lim for v, lim in zip(u, lims) if lim), default=0.0)


def worst(results: list[Evaluated]) -> Evaluated:
    return min(results, key=lambda r: (r.margin, -(r.spectral_radius if math.isfinite(r.spectral_radius) else 9.0)))
