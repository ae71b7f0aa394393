"""Which spec keys move a loop's weakest mode, which way, and how far to move one so that the loop
passes (docs/tune.md, Sensitivities).

At the spec's values, the weakest condition c* (vdcgen.analysis.margin: the least damping margin
(E-60) over the conditions) is evaluated again with each tunable t (vdcgen.analysis.tunables) at
s = e^{±h}, the loop linearised exactly at each re-solved equilibrium:

    ∂m*/∂ln s_t ≈ (m*(e^{h}) − m*(e^{−h})) / 2h                        (E-62)

m* the margin of the condition c* (its weakest mode, which may change from one side to the other);
where one of the two has no equilibrium, the one-sided difference of the other.
The suggestion is for the tunable whose move helps most: its factor stepped by e^{h} in the helping
direction, up to the problem's span, until every condition is stable with a margin of at least
`target`, then bisected in ln s (BISECTIONS) to the smallest such move.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .margin import COMMAND_LIMIT, UNSOLVED, Evaluated, MarginProblem, worst

STEP = math.log(1.25)          # h of (E-62)
BISECTIONS = 4


@dataclass(frozen=True)
class Sensitivity:
    name: str                   # the tunable (params block)
    key: str                    # its spec key
    value: float                # the spec's value (K_A: its first entry)
    unit: str
    slope: float                # ∂m*/∂ln s (E-62)

    @property
    def direction(self) -> str:
        return "raise" if self.slope > 0 else "lower"


@dataclass(frozen=True)
class Suggestion:
    name: str
    key: str
    factor: float
    value: object               # the spec key's value at that factor (rounded as written)
    margin: float               # the least margin over the conditions there
    passes: bool                # every condition stable with margin >= target


def _margin_at(problem: MarginProblem, condition, factors: dict) -> float:
    return problem.evaluate(factors, only=condition)[0].margin


def sensitivities(problem: MarginProblem, at_spec: list[Evaluated] | None = None) -> tuple[Evaluated, list[Sensitivity]]:
    """(c* at the spec's values, every tunable's ∂m*/∂ln s, largest |slope| first) (E-62)."""
    results = problem.evaluate({}) if at_spec is None else at_spec
    weak = worst(results)
    out = []
    for t in problem.tunables:
        up = _margin_at(problem, weak.condition, {t.name: math.exp(STEP)})
        down = _margin_at(problem, weak.condition, {t.name: math.exp(-STEP)})
        if (up == UNSOLVED) != (down == UNSOLVED) and weak.margin != UNSOLVED:
            # one side has no equilibrium: the one-sided difference on the other, not a slope through −1
            slope = (up - weak.margin) / STEP if down == UNSOLVED else (weak.margin - down) / STEP
        else:
            slope = (up - down) / (2.0 * STEP)
        out.append(Sensitivity(t.name, t.path, t.base[0], t.unit, slope))
    out.sort(key=lambda s: -abs(s.slope))
    return weak, out


def passes(results: list[Evaluated], target: float) -> bool:
    """Every condition stable, with margin >= target, its command inside COMMAND_LIMIT of its range
    (a saturating valve's linearisation has no gain to show)."""
    return all(r.stable and r.margin >= target and r.command <= COMMAND_LIMIT for r in results)


def suggest(problem: MarginProblem, sens: list[Sensitivity], target: float, tries: int = 2) -> Suggestion | None:
    """The smallest move of one of the `tries` most helpful tunables that passes (module docstring);
    None when none does within the span."""
    tun = {t.name: t for t in problem.tunables}
    limit = math.log(problem.span)
    for s in [s for s in sens if s.slope != 0.0][:tries]:
        sign = 1.0 if s.slope > 0 else -1.0
        lo, hi, found = 0.0, None, None
        x = STEP
        while x <= limit + 1e-12:
            res = problem.evaluate({s.name: math.exp(sign * x)})
            if passes(res, target):
                hi, found = x, res
                break
            lo, x = x, x + STEP
        if hi is None:
            continue
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            res = problem.evaluate({s.name: math.exp(sign * mid)})
            if passes(res, target):
                hi, found = mid, res
            else:
                lo = mid
        t = tun[s.name]
        f = t.factor_of(math.exp(sign * hi))
        return Suggestion(s.name, s.key, f, t.spec_value(f), worst(found).margin, True)
    return None


def best_move(problem: MarginProblem, s: Sensitivity) -> Suggestion:
    """The factor of tunable `s`, in its helping direction within the span, where the least margin over
    the conditions is largest (scipy.optimize.minimize_scalar, bounded, in ln s)."""
    from scipy.optimize import minimize_scalar
    t = next(t for t in problem.tunables if t.name == s.name)
    sign = 1.0 if s.slope > 0 else -1.0
    r = minimize_scalar(lambda x: -worst(problem.evaluate({s.name: math.exp(sign * x)})).margin,
                        bounds=(0.0, math.log(problem.span)), method="bounded", options={"xatol": 0.02})
    f = t.factor_of(math.exp(sign * r.x))
    m = worst(problem.evaluate({s.name: f})).margin
    return Suggestion(s.name, s.key, f, t.spec_value(f), m, False)
