"""What moves a failing closed_loop item's mode, and a value that makes it pass (docs/check.md,
Remedies).

The failing case's conditions (its free-space hold and its pressing equilibrium at the scenario's
k) are evaluated with every tunable at ×1.25 and ×0.8 (vdcgen.analysis.sensitivity, (E-62)): the
keys that move the weakest mode's damping margin (E-60), and which way. The suggestion is the
smallest one-key move that brings every condition to a target margin; it is then written into a
copy of the spec (as `vdcgen tune` writes one) and the closed_loop item is evaluated again on it,
linearisation and nonlinear evidence; where that still fails, the next target (TARGETS), and last
the move of the most helpful key that maximises the margin (`best_move`). So a suggestion is one
the check holds at, not only one the margin likes.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

SHOWN = 3                     # keys named in the headline
TARGETS = (0.15, 0.2)         # the margins a suggestion aims for, in turn, until the check holds there


def remedy(spec_path, case) -> dict:
    """{"sensitivities": [...], "suggestion": {...} | None, "headline": str}."""
    from ..analysis.margin import MarginProblem
    from ..analysis.sensitivity import best_move, sensitivities, suggest
    from ..analysis.tunables import value_text
    problem = MarginProblem([case])
    weak, sens = sensitivities(problem)
    set_by_scenario = dict(problem.overridden(spec_path))
    sens = [s for s in sens if s.name not in set_by_scenario]
    moving = [s for s in sens if abs(s.slope) > 1e-4][:SHOWN]
    out = {"weakest": weak.line(),
           "sensitivities": [{"tunable": s.name, "key": s.key, "value": s.value, "unit": s.unit,
                              "d_margin_d_ln": s.slope, "move": s.direction} for s in sens]}
    head = ("moves it: " + ", ".join(f"{s.direction} {s.key} (∂m/∂ln = {s.slope:+.3f})" for s in moving)
            if moving else "no tunable moves it (docs/tune.md)")
    tried = []
    candidates = [(t, lambda t=t: suggest(problem, sens, t)) for t in TARGETS]
    if moving:
        candidates.append(("largest", lambda: best_move(problem, moving[0])))
    for target, find in candidates:
        sug = find()
        if sug is None or any(abs(sug.factor - x["factor"]) < 1e-9 and sug.key == x["key"] for x in tried):
            continue
        passes = _passes_check(spec_path, case, sug)
        tried.append({"key": sug.key, "value": sug.value, "factor": sug.factor, "margin": sug.margin,
                      "target_margin": target, "check_passes": passes})
        if passes:
            break
    out["suggestions_tried"] = tried
    out["suggestion"] = tried[-1] if tried and tried[-1]["check_passes"] else None
    if out["suggestion"] is None:
        last = (f"; {tried[-1]['key']} = {value_text(tried[-1]['value'])} reaches margin {tried[-1]['margin']:.3f} "
                "but the check still fails there") if tried else ""
        out["headline"] = head + last + "; no single key within ×10 passes: try vdcgen tune"
        return out
    sug = out["suggestion"]
    out["headline"] = (head + f"; suggested {sug['key']} = {value_text(sug['value'])} (×{sug['factor']:.3g}): "
                       f"margin {sug['margin']:.3f}, and the check holds there")
    return out


def _passes_check(spec_path, case, sug) -> bool:
    """The closed_loop item of the spec with the suggestion written in (a temporary copy)."""
    from ..analysis.tunables import tuned_spec_text, tunables
    from ..model import Model
    from .closed_loop import closed_loop_item
    _, text = tuned_spec_text(tunables(Model(case.controller_spec)), spec_path, {sug.name: sug.factor})
    with tempfile.TemporaryDirectory(prefix="vdcgen-remedy-") as d:
        p = Path(d) / Path(spec_path).name
        p.write_text(text, encoding="utf-8")
        return bool(closed_loop_item(p, case.scenario, remedies=False).holds)
