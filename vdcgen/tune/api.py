"""`vdcgen tune`: the controller's tunables chosen for the stability margin of the sampled loop over a
contact-stiffness range and scenarios, written as a tuned spec and a report (docs/tune.md).

    1. the conditions: every scenario's free-space hold and its pressing equilibrium at each k
       (vdcgen.analysis.margin, the loops built once with the params as an input)
    2. at the spec's values: the margins and each tunable's sensitivity (vdcgen.analysis.sensitivity)
    3. the optimiser over the chosen tunables (vdcgen.tune.optimise)
    4. the values rounded as written, the spec written with them (its other keys as they were)
    5. the written spec read back and evaluated from scratch: the margins after, and `vdcgen check`'s
       closed_loop item per scenario; the zwidth map before and after
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..output_paths import atomic_write, check_file_path, claim_dir
from .optimise import BANDWIDTH_KEPT, MAX_EVALUATIONS, Outcome, bandwidths, optimise

TARGET_MARGIN = 0.2      # (E-60): ζ ≈ 0.2 on the weakest ringing mode
CHOSEN = 4               # tunables optimised by default: the most sensitive ones
MAP_POINTS = 13          # the zwidth map before and after: k from 1e3 to 1e7 N/m
MARKER = "outputs.json"
OUTPUTS = ("tune.json", "tune.md", "margins.png")


@dataclass
class TuneResult:
    spec_path: Path
    output: Path
    scenarios: list
    stiffnesses: list
    before: list
    after: list
    sensitivities: list
    outcome: Outcome | None
    changes: list                     # (key, old, new)
    checks: dict = field(default_factory=dict)     # scenario → (holds, headline)
    maps: dict = field(default_factory=dict)       # "before" / "after" → [(k, ρ, stable | None)]
    excluded: list = field(default_factory=list)   # (tunable, why)
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return all(r.stable for r in self.after) and all(h for h, _ in self.checks.values())


def _progress(msg):
    print(msg, file=sys.stderr)


def tune(spec_path, output, scenarios=(), k_range=None, points: int = 3, names=None, span: float = 10.0,
         bandwidth: float | None = None, target: float = TARGET_MARGIN, max_evaluations: int = MAX_EVALUATIONS,
         report_dir=None, force: bool = False, progress=_progress) -> TuneResult:
    from ..analysis.case import load_case
    from ..analysis.margin import MarginProblem, worst
    from ..analysis.sensitivity import sensitivities
    t0 = time.perf_counter()
    spec_path, output = Path(spec_path), Path(output)
    check_file_path(output, "the tuned spec")
    if output.exists() and output.resolve() == spec_path.resolve():
        raise SpecError("command line", "-o", f"is the spec itself ({spec_path})",
                        "a new file: tune never writes over the spec it reads")
    cases = [load_case(spec_path, s) for s in (scenarios or [None])]
    report = Path(report_dir) if report_dir is not None else Path("build") / "tune" / output.stem
    claim_dir(report, MARKER, OUTPUTS, force)
    ks = _stiffnesses(cases, k_range, points)
    progress(f"tune: {spec_path} with {', '.join(c.name for c in cases)}; k = "
             + ", ".join(f"{k:.3g}" for k in ks) + " N/m")
    problem = MarginProblem(cases, ks, span, progress)
    excluded = _overridden(problem, spec_path)
    before = problem.evaluate({})
    for r in before:
        progress("  before: " + r.line())
    weak, sens = sensitivities(problem, before)
    sens = [s for s in sens if s.name not in dict(excluded)]
    progress(f"  the weakest: {weak.line()}")
    for s in sens:
        progress(f"    ∂m/∂ln {s.name} = {s.slope:+.4f}  ({s.direction} {s.key})")
    chosen = _chosen(problem, sens, names, excluded)
    b0 = bandwidths(before)
    floor = None if b0 is None else (np.full_like(b0, bandwidth) if bandwidth is not None else BANDWIDTH_KEPT * b0)
    outcome = None
    factors = {}
    if chosen and not (worst(before).margin >= target and all(r.stable for r in before)):
        progress(f"  optimising {', '.join(chosen)} (Powell, bounded to ×1/{span:g}…×{span:g}, target margin {target:g})")
        outcome = optimise(problem, chosen, target, floor, max_evaluations, progress)
        progress(f"  {outcome.message} after {outcome.evaluations} evaluations, {outcome.seconds:.0f} s")
        tun = {t.name: t for t in problem.tunables}
        factors = {n: tun[n].factor_of(f) for n, f in zip(outcome.names, outcome.factors)
                   if not math.isclose(tun[n].factor_of(f), 1.0, rel_tol=1e-9)}
    elif chosen:
        progress("  the spec already meets the target margin: nothing to change")
    changes, text = _tuned_text(problem, spec_path, factors, worst(before).margin, ks,
                                 [c.name for c in cases])
    atomic_write(output, text, "the tuned spec")
    progress(f"wrote {output}")
    after_cases = [load_case(output, s) for s in (scenarios or [None])]
    after = MarginProblem(after_cases, ks, span).evaluate({})
    for r in after:
        progress("  after: " + r.line())
    res = TuneResult(spec_path, output, [c.name for c in cases], ks, before, after, sens, outcome, changes,
                     excluded=excluded)
    res.checks = _checks(output, scenarios, progress)
    res.maps = {"before": _map(cases, progress, "before"), "after": _map(after_cases, progress, "after")}
    res.seconds = time.perf_counter() - t0
    from .report import write_report
    write_report(res, report, floor, target)
    progress(f"wrote {report}/ ({res.seconds:.0f} s)")
    return res


def _stiffnesses(cases, k_range, points: int) -> list[float]:
    if not any(c.hold is not None for c in cases):
        return []
    lo, hi = k_range if k_range is not None else cases[0].controller_spec.contact.stiffness_range
    return [float(k) for k in (np.geomspace(lo, hi, points) if hi > lo else [lo])]


def _overridden(problem, spec_path) -> list:
    """The tunables a scenario sets itself (its spec_overrides): a spec value would not reach them."""
    from ..analysis.tunables import tunables
    from ..model import Model
    from ..spec import load_spec
    own = {t.name: t.base for t in tunables(Model(load_spec(spec_path)))}
    out = []
    for c in problem.cases:
        for t in c.tunables:
            if t.name not in own:
                out.append((t.name, f"only {c.la.case.name}'s overrides give it"))
            elif t.base != own[t.name]:
                out.append((t.name, f"{c.la.case.name} overrides {t.path}"))
    return list(dict(out).items())


def _chosen(problem, sens, names, excluded) -> list[str]:
    known = [t.name for t in problem.tunables]
    if names:
        for n in names:
            if n not in known:
                from ..spec.reader import did_you_mean
                raise SpecError("command line", "--tunables", f"names {n!r}, not a tunable of this controller",
                                "some of: " + ", ".join(known), did_you_mean(n, known))
            if n in dict(excluded):
                raise SpecError("command line", "--tunables", f"names {n!r}: {dict(excluded)[n]}",
                                "a tunable the spec sets for every scenario")
        return list(names)
    return [s.name for s in sens if s.slope != 0.0][:CHOSEN]


def _tuned_text(problem, spec_path: Path, factors: dict, margin: float | None, ks, scenarios) -> tuple[list, str]:
    """(changes, the tuned spec's text): the spec's YAML tree with the overlay merged in."""
    from ..analysis.tunables import overlay
    from ..sim import overrides
    from ..sim.preflight import _spec_tree
    from ..spec.writer import spec_text
    from ..guards import read_text
    tun = [t for t in problem.tunables if t.name in factors]
    ov = overlay(tuple(tun), [factors[t.name] for t in tun])
    changes = [(t.path, _shown(t.spec_value(1.0)), _shown(t.spec_value(factors[t.name]))) for t in tun]
    text, _ = read_text(spec_path, "a YAML spec")
    tree = overrides.plain(overrides.merge(_spec_tree(text, str(spec_path)), ov, _NoScenario(), {}))
    dropped = _absolute_ranges(tree, tun)
    changes += [(f"retune.{n}", "an absolute range", "removed: it did not hold the tuned value") for n in dropped]
    header = [f"Tuned by vdcgen tune from {spec_path.name} for {', '.join(scenarios)}"
              + (f" at k = {', '.join(f'{k:.3g}' for k in ks)} N/m" if ks else "") + ".",
              *([f"The least damping margin (E-60) at the spec's values: {margin:.3f}."] if margin is not None else []),
              *([f"{k}: {a} -> {b}" for k, a, b in changes] or ["No key changed."])]
    return changes, spec_text(tree, header=header)


def _absolute_ranges(tree: dict, tun) -> list[str]:
    """Remove from `tree` the retune entries of changed tunables given as absolute [lo, hi] (the
    parser refuses a range that does not hold the spec's value; a {scale: …} range moves with it)."""
    box = tree.get("retune") or {}
    out = [t.name for t in tun if t.name in box and not isinstance(box[t.name], dict)]
    for n in out:
        del box[n]
    if "retune" in tree and not box:
        del tree["retune"]
    return out


class _NoScenario:
    """The merge's error sink: the overlay's keys come from the spec itself, so none can be wrong."""

    def error(self, *a, **k):
        raise AssertionError(a)


def _shown(v) -> str:
    return f"{v:g}" if isinstance(v, float) else "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _checks(output: Path, scenarios, progress) -> dict:
    """`vdcgen check`'s closed_loop item of the tuned spec, per scenario."""
    from ..check.closed_loop import closed_loop_item
    out = {}
    for s in (scenarios or [None]):
        item = closed_loop_item(output, s)
        out[str(s) if s is not None else "default"] = (bool(item.holds), item.headline or item.value_at_spec)
        progress(f"  check closed_loop ({s or 'default'}): {'holds' if item.holds else 'FAILS'}")
    return out


def _map(cases, progress, label: str) -> list:
    """ρ over the zwidth grid (k from 1e3 to 1e7 N/m) of the first pressing case."""
    from ..analysis.point import LoopAnalysis
    from ..analysis.zwidth import k_grid
    case = next((c for c in cases if c.hold is not None), None)
    if case is None:
        return []
    la, out = LoopAnalysis(case), []
    for k in k_grid(points=MAP_POINTS):
        p = la.contact(float(k), impedance=False)
        out.append((float(k), p.spectral_radius, p.stable if p.sides else None))
    progress(f"  zwidth map {label}: {sum(1 for _, _, s in out if s)}/{len(out)} stable")
    return out


def result_json(res: TuneResult) -> str:
    def ev(r):
        return {"condition": r.condition.describe(), "margin": _finite(r.margin), "spectral_radius": _finite(r.spectral_radius),
                "mode_hz": r.mode.hz if r.mode else None, "mode_state": r.mode.state if r.mode else None,
                "stable": r.stable, "error": r.error, "command_share": r.command,
                "bandwidth_hz": None if r.bandwidth is None else [float(b) for b in r.bandwidth]}
    o = res.outcome
    doc = {"spec": str(res.spec_path), "tuned_spec": str(res.output), "scenarios": res.scenarios,
           "stiffnesses_N_per_m": res.stiffnesses, "ok": res.ok,
           "before": [ev(r) for r in res.before], "after": [ev(r) for r in res.after],
           "sensitivities": [{"tunable": s.name, "key": s.key, "value": s.value, "unit": s.unit,
                              "d_margin_d_ln": s.slope} for s in res.sensitivities],
           "excluded": [{"tunable": n, "why": w} for n, w in res.excluded],
           "optimiser": None if o is None else {"tunables": list(o.names), "factors": list(o.factors),
                                                "evaluations": o.evaluations, "seconds": o.seconds,
                                                "reached_target": o.reached_target, "message": o.message},
           "changes": [{"key": k, "from": a, "to": b} for k, a, b in res.changes],
           "check": {s: {"holds": h, "headline": t} for s, (h, t) in res.checks.items()},
           "zwidth": {w: [{"k_N_per_m": k, "spectral_radius": _finite(r), "stable": s} for k, r, s in m]
                      for w, m in res.maps.items()},
           "seconds": res.seconds}
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def _finite(v):
    return float(v) if v is not None and math.isfinite(v) else None
