"""The tracking stage of `vdcgen tune` (docs/tune.md): the scenarios' own tracking targets
(vdcgen.sim.api.targets, those in mm) met in the closed-loop simulation, keeping the margin.

The linearised loop has no Coulomb friction (docs/zwidth.md), and on a machine without friction
compensation it is the friction that sets the tracking error; the tracking bandwidth (E-61) does
not see it. So the tracking error is measured where it happens, in the simulation as `simulate`
runs it: the excess of a spec is

    e = max over scenarios and their tracking targets of value / limit        (met: e < 1)

When the margin stage leaves e ≥ 1, each group of tunables of one kind (the local gains K_A, the
force loops' k_x, their k_f, their ḟ_pr cutoffs, the filter cutoff, the force filter's cutoff) is moved together by ×2 and ×½;
a move whose least margin (E-60) falls below the floor (vdcgen.tune.api: MIN_MARGIN, or the spec's
own margin if lower: the tracking may take back margin the margin stage gained, never more) is not
run. The group and direction with the least e is then searched along in ln s
(scipy.optimize.minimize_scalar, bounded, at most SEARCH_RUNS runs) up to the span, and the best run
kept; then once more from there (PASSES).
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

GROUPS = (("local gains K_A", ".K"), ("force-loop k_x", ".k_x"), ("force-loop k_f", ".k_f"),
          ("ḟ_pr cutoffs", ".force_rate_cutoff"), ("filter cutoff", "filter_cutoff"),
          ("force filter cutoff", "force_filter_cutoff"))
SEARCH_RUNS = 6
REFUSED = 1e3                # the excess the search sees where the margin floor refuses a move (finite for Brent)
PASSES = 2                   # screen the groups, search along the best; again from there


def tracking_targets(name: str, summary: dict) -> list[tuple[str, float, float]]:
    from ..sim.api import targets
    return [t for t in targets(name, summary) if "mm" in t[0]]


def excess(spec_path, scenarios) -> tuple[float, list]:
    """(e of the module docstring, [(scenario, label, value, limit)]) of `spec_path`'s simulations."""
    from ..sim import loop as sim_loop
    from ..sim.summary import analyse
    rows = []
    with tempfile.TemporaryDirectory(prefix="vdcgen-tune-run-") as tmp:
        for sc in scenarios:
            rec, info = sim_loop.run(spec_path, sc, Path(tmp) / "generated", lambda *a: None)
            s = analyse(rec, info, info.pop("scenario"))
            if not info["finite"] or s.get("oscillating"):
                rows.append((sc.name, "settles", math.inf, 1.0))
            rows += [(sc.name, lbl, v, lim) for lbl, v, lim in tracking_targets(sc.name, s)]
    return max((v / lim for _, _, v, lim in rows), default=0.0), rows


def track(problem, spec_path: Path, factors: dict, scenarios, floor_margin: float, span: float, extra,
          progress, excluded=()) -> tuple[dict, float, list, list]:
    """(factors, e, rows, the trials [(what, e)]) after the tracking stage, from the margin stage's
    `factors`; unchanged when the scenarios have no tracking targets or they are met. The tunables
    `excluded` (a scenario sets them itself: the spec's value would not reach its simulation) never move."""
    from scipy.optimize import minimize_scalar

    from ..analysis.margin import worst
    from ..analysis.tunables import tuned_spec_text
    names = [t.name for t in problem.tunables if t.name not in excluded]
    runs = [0]

    def run(f: dict) -> tuple[float, list]:
        runs[0] += 1
        _, text = tuned_spec_text(problem.tunables, spec_path, f, extra=extra)
        with tempfile.TemporaryDirectory(prefix="vdcgen-tune-track-") as d:
            p = Path(d) / spec_path.name
            p.write_text(text, encoding="utf-8")
            return excess(p, scenarios)

    def moved(base: dict, group: str, s: float) -> dict | None:
        members = [n for n in names if (n.endswith(group) if group.startswith(".") else n == group)]
        if not members:
            return None
        f = dict(base)
        for n in members:
            f[n] = min(max(f.get(n, 1.0) * s, 1.0 / span), span)
        return f

    def margin_ok(f: dict) -> bool:
        return worst(problem.evaluate(f)).margin >= floor_margin

    e0, rows0 = run(factors)
    trials = [("the margin stage's values", e0)]
    progress(f"  tracking: excess {e0:.3f} of the scenarios' tracking targets (met below 1)")
    if e0 < 1.0 or not any(math.isfinite(v) for _, _, v, _ in rows0):
        return factors, e0, rows0, trials
    best = {"e": e0, "f": factors, "rows": rows0}
    for sweep in range(PASSES):
        start = best["e"]
        moves = []
        for label, group in GROUPS:
            for s in (2.0, 0.5):
                f = moved(best["f"], group, s)
                if f is None or not margin_ok(f):
                    continue
                e, rows = run(f)
                trials.append((f"{label} ×{s:g}", e))
                progress(f"    {label} ×{s:g}: excess {e:.3f}")
                moves.append((e, group, s, f, rows))
        if not moves or min(moves, key=lambda m: m[0])[0] >= best["e"]:
            break
        e, group, s, f, rows = min(moves, key=lambda m: m[0])
        base = dict(best["f"])
        best.update(e=e, f=f, rows=rows)

        def objective(x: float, group=group, s=s, base=base) -> float:
            f = moved(base, group, s ** x)
            if f is None or not margin_ok(f):
                return REFUSED
            e, rows = run(f)
            trials.append((f"{group} ×{s ** x:.3g}", e))
            if e < best["e"]:
                best.update(e=e, f=f, rows=rows)
            return e
        minimize_scalar(objective, bounds=(1.0, math.log(span) / abs(math.log(s))), method="bounded",
                        options={"maxiter": SEARCH_RUNS, "xatol": 0.1})
        progress(f"  tracking, pass {sweep + 1}: {group} moved, excess {start:.3f} -> {best['e']:.3f}")
        if best["e"] < 1.0:
            break
    progress(f"  tracking: excess {e0:.3f} -> {best['e']:.3f} ({runs[0]} runs)")
    return best["f"], best["e"], best["rows"], trials
