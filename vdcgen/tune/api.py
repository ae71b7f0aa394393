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
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..output_paths import _is_device, _real_file, atomic_write, check_file_path, check_owned, claim_dir
from .optimise import BANDWIDTH_KEPT, MAX_EVALUATIONS, Outcome, bandwidths, optimise

TARGET_MARGIN = 0.2      # (E-60): ζ ≈ 0.2 on the weakest ringing mode
CHOSEN = 4               # tunables optimised by default: the most sensitive ones
MIN_MARGIN = 0.05        # the tracking stage may give margin back down to this (or to the larger of the spec's
                         # and the margin stage's, if that is lower)
EXTRA_ROUNDS = 2         # rounds with a higher target when the check fails at the tuned values
ROUND_STEP = 0.05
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
    structure: str | None = None                   # the force filter put in, if any
    rounds: list = field(default_factory=list)     # the target margins of the optimiser's rounds
    tracking: dict = field(default_factory=dict)   # the tracking stage: excess, rows, trials
    box_failure: str | None = None                 # compile's retune-box verification of the tuned spec
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        met = self.tracking.get("excess", 0.0) < 1.0
        return (all(r.stable for r in self.after) and all(h for h, _ in self.checks.values()) and met
                and self.box_failure is None)


def _progress(msg):
    print(msg, file=sys.stderr)


def tune(spec_path, output, scenarios=(), k_range=None, points: int = 3, names=None, span: float = 10.0,
         bandwidth: float | None = None, target: float = TARGET_MARGIN, max_evaluations: int = MAX_EVALUATIONS,
         report_dir=None, force: bool = False, track: bool = True, progress=_progress) -> TuneResult:
    """The module docstring's steps; the candidates' specs in a temporary directory removed at the end."""
    import shutil
    import tempfile
    work = Path(tempfile.mkdtemp(prefix="vdcgen-tune-"))
    try:
        return _tune(work, spec_path, output, scenarios, k_range, points, names, span, bandwidth, target,
                     max_evaluations, report_dir, force, track, progress)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _tune(work: Path, spec_path, output, scenarios, k_range, points, names, span, bandwidth, target,
          max_evaluations, report_dir, force, track, progress) -> TuneResult:
    from ..analysis.case import load_case
    from ..analysis.margin import MarginProblem, worst
    from ..analysis.sensitivity import sensitivities
    from ..analysis.tunables import tuned_spec_text
    t0 = time.perf_counter()
    check_file_path(output, "the tuned spec")          # before Path(): it keeps a trailing '/'
    if _is_device(os.fspath(output)):
        raise SpecError("command line", "-o", f"is {output}, not a regular file",
                        "a file path: tune reads the tuned spec back")
    spec_path, output = Path(spec_path), Path(output)
    if output.exists() and output.resolve() == spec_path.resolve():
        raise SpecError("command line", "-o", f"is the spec itself ({spec_path})",
                        "a new file: tune never writes over the spec it reads")
    cases = [load_case(spec_path, s) for s in (scenarios or [None])]
    found = [c.scenario for c in cases]          # bound once: the tuned spec's name need not find them
    report = Path(report_dir) if report_dir is not None else Path("build") / "tune" / output.stem
    real_out, real_report = _real_file(output), Path(os.path.realpath(report))
    if real_out == real_report or real_report in real_out.parents:
        raise SpecError("command line", "--report", f"is {report}, which is or holds the tuned spec ({output})",
                        "a report directory apart from -o")
    check_owned(report, MARKER, force, None, "use --force to write into it anyway")   # claimed when written
    _known(cases, names)
    ks = _stiffnesses(cases, k_range, points)
    progress(f"tune: {spec_path} with {', '.join(c.name for c in cases)}; k = "
             + (", ".join(f"{k:.3g}" for k in ks) + " N/m" if ks else "none (free space)"))
    problem = MarginProblem(cases, ks, span, progress)
    before = problem.evaluate({})
    for r in before:
        progress("  before: " + r.line())
    structure, problem, at_start, base = _structure(problem, before, spec_path, found, ks, span, target, progress,
                                                    work)
    excluded = problem.overridden(base)
    weak, sens = sensitivities(problem, at_start)
    sens = [s for s in sens if s.name not in dict(excluded)]
    progress(f"  the weakest: {weak.line()}")
    for s in sens:
        progress(f"    ∂m/∂ln {s.name} = {s.slope:+.4f}  ({s.direction} {s.key})")
    chosen = _chosen(problem, sens, names, excluded)
    b0 = bandwidths(before)
    floor = None if b0 is None else (np.full_like(b0, bandwidth) if bandwidth is not None else BANDWIDTH_KEPT * b0)
    outcome, factors, rounds, res_track = None, {}, [], {}
    goal = target
    while True:
        if chosen and not (worst(at_start).margin >= goal and all(r.stable for r in at_start)):
            progress(f"  optimising {', '.join(chosen)} (Powell, bounded to ×1/{span:g}…×{span:g}, target margin {goal:g})")
            outcome = optimise(problem, chosen, goal, floor, max_evaluations, progress, start=factors,
                               keep=min(worst(at_start).margin, goal))
            progress(f"  {outcome.message} after {outcome.evaluations} evaluations, {outcome.seconds:.0f} s")
            tun = {t.name: t for t in problem.tunables}
            # the chosen tunables as the optimiser left them; the others (a tracking stage's moves) kept
            factors = {n: f for n, f in factors.items() if n not in outcome.names}
            factors.update({n: tun[n].factor_of(f) for n, f in zip(outcome.names, outcome.factors)
                            if not math.isclose(tun[n].factor_of(f), 1.0, rel_tol=1e-9)})
            factors = _pruned(problem, factors, goal, floor, progress, keep=min(worst(at_start).margin, goal))
        elif chosen and not rounds:
            progress("  the spec already meets the target margin: nothing to change")
        if track and not rounds:
            from .tracking import track as tracking_stage
            floor_m = min(MIN_MARGIN, max(worst(before).margin, worst(problem.evaluate(factors)).margin))
            factors, res_track["excess"], res_track["rows"], res_track["trials"] = tracking_stage(
                problem, spec_path, factors, found, floor_m, span, structure[1] if structure else None, progress,
                excluded=dict(excluded))
        changes, text = tuned_spec_text(problem.tunables, spec_path, factors, worst(before).margin, ks,
                                        [c.name for c in cases], extra=structure[1] if structure else None)
        if not rounds:
            claim_dir(report, MARKER, OUTPUTS, force)
        atomic_write(output, text, "the tuned spec")
        progress(f"wrote {output}")
        after_cases = [load_case(output, s) for s in found]
        after = MarginProblem(after_cases, ks, span).evaluate({})
        for r in after:
            progress("  after: " + r.line())
        checks = _checks(output, found, progress)
        rounds.append(goal)
        held = all(r.stable for r in after) and all(h for h, _ in checks.values())
        if not held and all(r.stable for r in after) and _friction_cycle(checks):
            # a friction limit cycle (E-55) the linear margin does not see: widen the compensation's tanh
            widened = _widen_smoothing(problem, spec_path, factors, found, structure, before, ks, cases, output,
                                       progress)
            if widened is not None:
                structure, changes, after, checks = widened
                held = True
        # the check's nonlinear evidence (E-55) may fail where the margin is met: aim higher, from here
        if held or outcome is None or len(rounds) > EXTRA_ROUNDS or worst(after).margin < goal - 0.02:
            break
        goal += ROUND_STEP
        at_start = after
    if res_track and len(rounds) > 1:
        # the tracking stage measured the first round's values: measure the spec as it is written
        from .tracking import excess
        res_track["excess"], res_track["rows"] = excess(output, found)
        res_track["trials"].append(("the tuned spec as written", res_track["excess"]))
        progress(f"  tracking: excess {res_track['excess']:.3f} of the tuned spec as written")
    res = TuneResult(spec_path, output, [c.name for c in cases], ks, before, after, sens, outcome, changes,
                     excluded=excluded, structure=structure[0] if structure else None)
    res.checks, res.rounds, res.tracking = checks, rounds, res_track
    res.maps = {"before": _map(cases, progress, "before"), "after": _map(after_cases, progress, "after")}
    from ..analysis.retune import box_failure     # what `vdcgen compile` verifies (and refuses) of the tuned spec
    res.box_failure = box_failure(output, progress)
    if res.box_failure:
        progress(f"  the tuned spec's retune box fails compile's verification: {res.box_failure}")
    res.seconds = time.perf_counter() - t0
    from .report import write_report
    write_report(res, report, floor, target)
    progress(f"wrote {report}/ ({res.seconds:.0f} s)")
    return res


# the contact-force filters tune may put in, when the spec's is not one of them and no scenario sets its own
# (the ramp-tracking filter (E-30) of the rig's scenarios; first-order low-passes (E-25))
FORCE_FILTERS = (("ramp 2 Hz", {"cutoff": 2.0, "type": "ramp", "damping": 0.5}),
                 ("ramp 8 Hz", {"cutoff": 8.0, "type": "ramp", "damping": 0.5}),
                 ("low-pass 8 Hz", {"cutoff": 8.0, "type": "lowpass"}),
                 ("low-pass 30 Hz", {"cutoff": 30.0, "type": "lowpass"}))
STRUCTURE_GAIN = 0.02        # a filter is put in only when it raises the least margin by more than this


def _structure(problem, before, spec_path: Path, scenarios, ks, span, target, progress, work: Path):
    """(None or (label, overlay), the problem to optimise, its evaluation at the start, the spec path
    its tunables are read from): the spec as it is, or with the contact-force filter of FORCE_FILTERS
    that gives the largest least margin (E-60) at the spec's other values, when the spec falls short of
    the target and that gain exceeds STRUCTURE_GAIN."""
    from ..analysis.case import load_case
    from ..analysis.margin import MarginProblem, worst
    from ..analysis.tunables import tuned_spec_text
    from ..spec import load_spec
    m0 = worst(before).margin
    own = load_spec(spec_path).contact.force_filter          # the spec's own, not a scenario's
    set_by_scenario = any(c.la.case.controller_spec.contact.force_filter != own for c in problem.cases)
    if (m0 >= target and all(r.stable for r in before)) or set_by_scenario:
        return None, problem, before, spec_path
    best = (m0 + STRUCTURE_GAIN, None, problem, before, spec_path)
    for label, ff in FORCE_FILTERS:
        if own is not None and (own.type, own.cutoff) == (ff["type"], ff["cutoff"]):
            continue
        overlay = {"contact": {"force_filter": ff}}
        _, text = tuned_spec_text((), spec_path, {}, extra=overlay)
        path = work / f"{label.replace(' ', '-')}-{spec_path.name}"
        path.write_text(text, encoding="utf-8")
        try:
            p = MarginProblem([load_case(path, s) for s in scenarios], ks, span)
        except SpecError as err:
            progress(f"  force filter {label}: not possible ({err})")
            continue
        res = p.evaluate({})
        m = worst(res).margin
        progress(f"  force filter {label}: least margin {m:.3f} (the spec's filter: {m0:.3f})")
        if m > best[0]:
            best = (m, (f"contact.force_filter: {label}", overlay), p, res, path)
    return best[1:]


SMOOTHING_FACTORS = (5.0, 10.0, 20.0)   # friction_smoothing of the compensated actuators, tried in turn


def _friction_cycle(checks: dict) -> bool:
    """A check failed on the friction's describing function (E-55) alone, not on the linear loop."""
    return any(not h and "describing function" in (t or "") and "Hz mode, |z|" not in (t or "")
               for h, t in checks.values())


def _widen_smoothing(problem, spec_path, factors, found, structure, before, ks, cases, output, progress):
    """(structure, changes, after, checks) with every compensating hydraulic actuator's friction_smoothing
    ε (E-19) times the first of SMOOTHING_FACTORS at which every scenario's closed_loop item holds
    (the compensation's gain at rest F̂_c/ε is what the describing function finds too high); None when
    none does. ε is no runtime parameter: each try is a spec written and checked."""
    from ..analysis.case import _deep_merge, load_case
    from ..analysis.margin import MarginProblem, worst
    from ..analysis.tunables import tuned_spec_text
    from ..spec import load_spec
    spec = load_spec(spec_path)
    comp = [a for a in spec.actuators if getattr(getattr(a, "control", None), "friction_smoothing", None)
            and (a.control.rho_friction > 0 or a.control.friction_coulomb > 0)]
    if not comp:
        return None
    for f in SMOOTHING_FACTORS:
        ov = {"actuators": {a.name: {"control": {"friction_smoothing": float(f"{a.control.friction_smoothing * f:.4g}")}}
                            for a in comp}}
        extra = _deep_merge(structure[1] if structure else {}, ov)
        changes, text = tuned_spec_text(problem.tunables, spec_path, factors, worst(before).margin, ks,
                                        [c.name for c in cases], extra=extra)
        atomic_write(output, text, "the tuned spec")
        checks = _checks(output, found, progress)
        progress(f"  friction_smoothing ×{f:g} (the compensation's tanh, E-19): "
                 + ("the check holds" if all(h for h, _ in checks.values()) else "the check still fails"))
        if all(h for h, _ in checks.values()):
            after = MarginProblem([load_case(output, s) for s in found], ks).evaluate({})
            label = (structure[0] + "; " if structure else "") + f"friction_smoothing ×{f:g}"
            return (label, extra), changes, after, checks
    return None


PRUNE_BELOW = math.log(1.25)     # a change smaller than ×1.25 is kept only if it is needed
PRUNE_COST = 2e-3                # … that is, if undoing it costs more than this of the objective


def _pruned(problem, factors: dict, target: float, floor, progress, keep=None) -> dict:
    """The optimiser's factors without the small moves that do not matter (Powell's line searches leave
    tunables at ×1.001 …): each factor within ×1.25 of 1, smallest first, is set back to 1 when the
    objective (vdcgen.tune.optimise.objective) gets no worse than PRUNE_COST."""
    from .optimise import objective
    best = objective(problem.evaluate(factors), target, floor, keep)[0]
    for n in sorted((n for n, f in factors.items() if abs(math.log(f)) < PRUNE_BELOW), key=lambda n: abs(math.log(factors[n]))):
        trial = {k: v for k, v in factors.items() if k != n}
        J = objective(problem.evaluate(trial), target, floor, keep)[0]
        if J <= best + PRUNE_COST:
            progress(f"  {n} ×{factors[n]:.4g} set back to the spec's value (it moves the objective by {J - best:+.4f})")
            factors, best = trial, min(best, J)
    return factors


def _stiffnesses(cases, k_range, points: int) -> list[float]:
    if not any(c.hold is not None for c in cases):
        return []
    lo, hi = k_range if k_range is not None else cases[0].controller_spec.contact.stiffness_range
    return [float(k) for k in (np.geomspace(lo, hi, points) if hi > lo else [lo])]


def _unknown(n: str, known) -> SpecError:
    from ..spec.reader import did_you_mean
    return SpecError("command line", "--tunables", f"names {n!r}, not a tunable of this controller",
                     "some of: " + ", ".join(known), hint=did_you_mean(n, known))


def _known(cases, names) -> None:
    """--tunables checked before any work: each a tunable of some case's controller, or the cutoff of
    a low-pass force filter _structure may put in (checked again once the problem is known)."""
    from ..analysis.tunables import tunables
    from ..model import Model
    known = list(dict.fromkeys(t.name for c in cases for t in tunables(Model(c.controller_spec))))
    extra = ["force_filter_cutoff"] if any(ff["type"] == "lowpass" for _, ff in FORCE_FILTERS) else []
    for n in names or ():
        if n not in known + extra:
            raise _unknown(n, known)


def _chosen(problem, sens, names, excluded) -> list[str]:
    known = [t.name for t in problem.tunables]
    if names:
        for n in names:
            if n not in known:
                raise _unknown(n, known)
            if n in dict(excluded):
                raise SpecError("command line", "--tunables", f"names {n!r}: {dict(excluded)[n]}",
                                "a tunable the spec sets for every scenario")
        return list(names)
    return [s.name for s in sens if s.slope != 0.0][:CHOSEN]


def _checks(output: Path, scenarios, progress) -> dict:
    """`vdcgen check`'s closed_loop item of the tuned spec, per scenario (bound Scenario objects)."""
    from ..check.closed_loop import closed_loop_item
    out = {}
    for s in scenarios:
        item = closed_loop_item(output, s, remedies=False)
        out[s.name] = (bool(item.holds), item.headline or item.value_at_spec)
        progress(f"  check closed_loop ({s.name}): {'holds' if item.holds else 'FAILS'}")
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
           "structure": res.structure, "rounds_target_margin": res.rounds,
           "tracking": None if not res.tracking else {
               "excess": _finite(res.tracking["excess"]),
               "targets": [{"scenario": sc, "target": lbl, "value": _finite(v), "limit": lim}
                           for sc, lbl, v, lim in res.tracking["rows"]],
               "trials": [{"move": w, "excess": _finite(e)} for w, e in res.tracking["trials"]]},
           "changes": [{"key": k, "from": a, "to": b} for k, a, b in res.changes],
           "check": {s: {"holds": h, "headline": t} for s, (h, t) in res.checks.items()},
           "retune_box_failure": res.box_failure,
           "zwidth": {w: [{"k_N_per_m": k, "spectral_radius": _finite(r), "stable": s} for k, r, s in m]
                      for w, m in res.maps.items()},
           "seconds": res.seconds}
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def _finite(v):
    return float(v) if v is not None and math.isfinite(v) else None
