"""Verified retuning: the sampled loop (E-32) over the spec's retune box, before `vdcgen compile`
emits it (docs/zwidth.md, Verified retuning).

The box (vdcgen.controller.params.retune_box) is checked at a finite set of gain points (E-51):

    spec       the spec's own values
    vertices   every vertex of the box, when it has at most Retune.VERTICES_MAX (2^d, d varied entries)
    design     otherwise: each varied entry at its low and its high end with the others at the spec's
               values (2d points), and the two corners all-low and all-high

and each point under Retune.STIFFNESS_POINTS contact stiffnesses log-spaced over the spec's
contact.stiffness_range (k_min, their geometric mean, k_max) and in free space. A point holds when
`params_check` without its box bit returns 0 and every equilibrium exists and is stable on both
sides of the valve (vdcgen.analysis.point). The loop is built once per stiffness and side, with the
params as an input (vdcgen.analysis.loop.bind_params); only the equilibrium and the modes are
computed per point. The interior of the box, and in the design the mixed corners, are not verified.
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, replace

import numpy as np

from ..controller.params import CHECK, check_function
from ..plant.machine import Plant
from ..spec import Spec
from ..spec.schema import Retune
from . import equilibrium
from .case import load_case
from .linearisation import linear_plant
from .loop import bind_params, build_loop
from .modes import spectrum
from .point import LoopAnalysis


@dataclass(frozen=True)
class GainPoint:
    name: str                  # "spec", "vertex D_d[1]=lo K_d[1]=hi", "D_d[1] lo", "all lo"
    params: np.ndarray


@dataclass
class Verdict:
    point: GainPoint
    k: float | None            # N/m; None: free space
    stable: bool
    spectral_radius: float
    mode_hz: float | None      # the worst mode
    mode_magnitude: float | None
    error: str | None = None   # no equilibrium, or params_check refuses the point

    def line(self) -> str:
        where = "in free space" if self.k is None else f"at k = {self.k:.4g} N/m"
        if self.error:
            return f"gain point {self.point.name} {where}: {self.error}"
        return (f"gain point {self.point.name} {where}: unstable, mode {self.mode_hz:.3g} Hz, "
                f"|z| = {self.mode_magnitude:.4f}")


@dataclass
class Verification:
    design: str                # "vertices" | "design"
    points: tuple[GainPoint, ...]
    stiffnesses: tuple[float, ...]
    verdicts: list
    seconds: float

    @property
    def failures(self) -> list:
        return [v for v in self.verdicts if not v.stable]

    @property
    def ok(self) -> bool:
        return not self.failures


def entry_name(lay, i: int) -> str:
    b = next(b for b in lay.blocks if b.start <= i < b.start + b.size)
    return b.name if b.size == 1 else f"{b.name}[{i - b.start}]"


def gain_points(lay, box) -> tuple[str, tuple[GainPoint, ...]]:
    """The points of the box that are verified (module docstring)."""
    base = box.spec_values
    varied = box.varied
    pts = [GainPoint("spec", base.copy())]

    def at(ends: dict) -> np.ndarray:
        P = base.copy()
        for k, end in ends.items():
            P[box.index[k]] = (box.lo if end == "lo" else box.hi)[k]
        return P

    names = {k: entry_name(lay, int(box.index[k])) for k in varied}
    if 2 ** len(varied) <= Retune.VERTICES_MAX:
        for ends in itertools.product(("lo", "hi"), repeat=len(varied)):
            e = dict(zip(varied, ends))
            pts.append(GainPoint("vertex " + " ".join(f"{names[k]}={v}" for k, v in e.items()), at(e)))
        return "vertices", tuple(pts)
    for k in varied:
        for end in ("lo", "hi"):
            pts.append(GainPoint(f"{names[k]}={end} (others at the spec's)", at({k: end})))
    for end in ("lo", "hi"):
        pts.append(GainPoint(f"all {end}", at({k: end for k in varied})))
    return "design", tuple(pts)


def verify(spec: Spec, spec_path, progress=lambda msg: None) -> Verification | None:
    """The retune box of `spec` verified; None when it is degenerate (only the spec's values)."""
    t0 = time.perf_counter()
    case = load_case(spec_path)
    case = replace(case, controller_spec=spec)       # the controller compile emits, not a scenario's
    la = LoopAnalysis(case)
    lay = la.ctrl.params_layout
    box = lay.box
    if box.degenerate:
        return None
    design, points = gain_points(lay, box)
    ks = tuple(float(k) for k in np.geomspace(*spec.contact.stiffness_range, Retune.STIFFNESS_POINTS))
    if case.hold is None:
        raise case.scenario.error("surface", "has no path segment that ends below it: no pressing equilibrium "
                                  "to verify the retune box at", "a surface and a segment that presses into it")
    step = la.ctrl.step_function()                    # params an input: one build for every point
    check = check_function(la.model)
    box_bit = CHECK["RETUNE_BOX"][0]
    conditions = [(None, case.start, None)] + [(k, case.hold, case.plane) for k in ks]
    progress(f"verifying the retune box of {spec.name}: {len(points)} gain points ({design}) x "
             f"{len(conditions)} conditions (free space, k = {', '.join(f'{k:.3g}' for k in ks)} N/m)")
    verdicts = []
    for ci, (k, chi_d, plane) in enumerate(conditions):
        loops = {}
        for s in la.sides:
            plant = Plant(case.plant_model, linear_plant(case.params, case.k if k is None else k, plane, s))
            loops[s] = (build_loop(la.ctrl, plant, case.substeps, case.scenario.delay, la.frozen[s], step,
                                   integrator=case.scenario.integrator), plant)
        for pt in points:
            code = int(check(pt.params)) & ~box_bit
            if code:
                bits = [n for n, (b, _) in CHECK.items() if code & b]
                verdicts.append(Verdict(pt, k, False, float("nan"), None, None,
                                        f"params_check refuses it ({', '.join(bits)})"))
                continue
            verdicts.append(_verdict(la, loops, pt, k, chi_d, case))
        progress(f"  {'free space' if k is None else f'k = {k:.3g} N/m'}: "
                 f"{sum(v.stable for v in verdicts[-len(points):])}/{len(points)} stable "
                 f"({time.perf_counter() - t0:.1f} s)")
    return Verification(design, points, ks, verdicts, time.perf_counter() - t0)


def _verdict(la, loops, pt: GainPoint, k, chi_d, case) -> Verdict:
    K_n = float(pt.params[la.ctrl.params_layout["K_d"]][case.axis])
    worst = None
    for s, (loop, plant) in loops.items():
        bound = bind_params(loop, pt.params)
        try:
            eq = equilibrium.solve(bound, plant, chi_d, K_n, case.axis, la.q_guess,
                                   f_d=None if k is None else case.hold_force)
        except equilibrium.EquilibriumError as err:
            return Verdict(pt, k, False, float("nan"), None, None, f"no equilibrium ({err})")
        A = np.asarray(bound.linear(eq.X, np.zeros(3), chi_d, eq.f_d)[1])
        if not np.all(np.isfinite(A)):           # never "not evaluated" as a pass
            return Verdict(pt, k, False, float("nan"), None, None, "the linearisation is not finite")
        sp = spectrum(A, bound.Ts, bound.names, equilibrium.scales(bound))
        if worst is None or sp.spectral_radius > worst.spectral_radius:
            worst = sp
    m = worst.worst
    return Verdict(pt, k, worst.stable, worst.spectral_radius, m.hz if m else None, m.magnitude if m else None)


# ---- the entry point of `vdcgen compile` and `export-fmu`, with its verdict kept by content ----

CACHE_SCHEME = "vdcgen-retune-1"


def box_failure(spec_path, progress=lambda msg: None, warn=lambda msg: None) -> str | None:
    """None when the spec's retune box is degenerate or verified, else the one line that names the
    first failing gain point, the stiffness and the mode. A verified box is kept by content (the key
    of vdcgen.emit.cache: the spec, vdcgen's sources, the tool versions) in $VDCGEN_CACHE/retune,
    each entry with the sha256 of its body checked before it is believed."""
    from ..spec import load_spec
    spec = load_spec(spec_path)
    if not spec.retune.gains:
        return None                   # no retune section: the box is the spec's values (Lemma 6 and check)
    if _box_of(spec).degenerate:
        return None
    entry = _cache_entry(spec)
    if entry is not None and _verified(entry, warn):
        return None                   # verified before: nothing to say
    v = verify(spec, spec_path, progress)
    progress(f"retune box of {spec.name}: {len(v.points)} gain points x {len(v.stiffnesses) + 1} conditions, "
             f"{len(v.failures)} unstable, {v.seconds:.1f} s")
    if v.failures:
        return f"{spec.file}: retune: {v.failures[0].line()} ({len(v.failures)} of {len(v.verdicts)} points fail)"
    if entry is not None:
        _keep(entry, {"spec": spec.name, "design": v.design, "points": len(v.points),
                      "stiffnesses_N_per_m": list(v.stiffnesses), "seconds": round(v.seconds, 2)})
    return None


def _box_of(spec):
    from ..controller.params import retune_box
    from ..model import Model
    return retune_box(Model(spec))


def _cache_entry(spec):
    import os
    from pathlib import Path

    from ..emit.cache import key
    name = key(spec, CACHE_SCHEME)
    if name is None:
        return None
    env = os.environ.get("VDCGEN_CACHE")
    root = (Path(env).expanduser() if env else Path.home() / ".cache" / "vdcgen") / "retune"
    return root / f"{name}.json"


def _verified(entry, warn) -> bool:
    import hashlib
    import json
    try:
        doc = json.loads(entry.read_text(encoding="utf-8"))
        body = json.dumps(doc["body"], sort_keys=True)
        if doc["sha256"] == hashlib.sha256(body.encode()).hexdigest():
            return True
    except FileNotFoundError:
        return False
    except (OSError, ValueError, KeyError, TypeError):
        pass
    warn(f"warning: {entry} does not match its hash: discarded, verifying again")
    return False


def _keep(entry, body: dict) -> None:
    import hashlib
    import json

    from ..errors import VdcgenError
    from ..output_paths import atomic_write
    text = json.dumps(body, sort_keys=True)
    try:
        atomic_write(entry, json.dumps({"body": body, "sha256": hashlib.sha256(text.encode()).hexdigest()}),
                     "the retune cache")
    except (OSError, VdcgenError):    # a cache that cannot be written only costs the next compile time
        pass
