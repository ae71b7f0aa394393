"""The choice of the tunables: the least damping margin (E-60) of the sampled loop over the
conditions, maximised up to a target, subject to the tracking bandwidth (E-61), the command's range
at every equilibrium and the params check (Lemma 6 or Condition 1 (P-32)-(P-36), the filters (E-50))
(docs/tune.md, The optimiser).

The variables are the log-factors x_t = ln s_t of the chosen tunables, bounded by ±ln span. The
objective, minimised by scipy.optimize.minimize's bounded Powell method (derivative-free: the
margin is a minimum over modes, not smooth where the weakest mode changes), is

    J(x) = −(m̃ + MEAN_WEIGHT · (mean_c min(m_c(x), target) − m̃))
           + PENALTY · (Σ_i max(0, 1 − b_i(x)/b_i,min) + Σ_c max(0, u_c(x) − u_max))
           + KEEP_PENALTY · max(0, min(m₀, target) − m(x))

m̃ = min(m(x), target), m the least margin over the conditions and m_c each condition's (UNSOLVED
where an equilibrium is missing or params_check refuses the gains), b_i the free-space tracking
bandwidth on linear task axis i and b_i,min its floor (the spec's times BANDWIDTH_KEPT, or the user's), u_c the largest command share at condition
c's equilibrium and u_max = COMMAND_LIMIT, m₀ the least margin at the spec's values: a bandwidth
floor the spec misses is never met by giving up margin. It stops once J reaches −target with no
penalty.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..analysis.margin import COMMAND_LIMIT, Evaluated, MarginProblem, worst

PENALTY = 1.0
MEAN_WEIGHT = 0.5           # the conditions' mean margin (each capped at the target) beside the least: the
                            # other conditions still gain where the least is held by one (a contact mode
                            # near Nyquist on the stiffest table)
KEEP_PENALTY = 10.0          # per unit of margin lost below the spec's: the bandwidth is never bought with it
BANDWIDTH_KEPT = 0.9          # the tracking bandwidth floor: this share of the spec's on each axis
MAX_EVALUATIONS = 120
XTOL = 0.02                   # in ln s: 2 %
FTOL = 1e-3


@dataclass
class Outcome:
    names: tuple[str, ...]
    factors: tuple[float, ...]
    objective: float
    evaluations: int
    seconds: float
    reached_target: bool
    message: str


class _Reached(Exception):
    pass


def bandwidths(results: list[Evaluated]) -> np.ndarray | None:
    """The least tracking bandwidth per linear axis over the free-space conditions (E-61)."""
    bs = [r.bandwidth for r in results if r.bandwidth is not None]
    return np.min(np.array(bs), axis=0) if bs else None


def objective(results: list[Evaluated], target: float, floor, keep: float | None = None) -> tuple[float, float]:
    """(J, the penalty) of the module docstring; `keep` the least margin the tuning may not go below
    (the spec's, up to the target)."""
    m = worst(results).margin
    capped = [min(r.margin, target) for r in results]
    pen = sum(max(0.0, r.command - COMMAND_LIMIT) for r in results)
    if keep is not None and m < keep:
        pen += KEEP_PENALTY * (keep - m)
    b = bandwidths(results)
    if floor is not None and b is not None:
        pen += float(np.sum(np.maximum(0.0, 1.0 - b / floor)))
    return -(min(m, target) + MEAN_WEIGHT * (sum(capped) / len(capped) - min(m, target))) + PENALTY * pen, pen


def optimise(problem: MarginProblem, names: list[str], target: float, floor, max_evaluations: int = MAX_EVALUATIONS,
             progress=print, start: dict | None = None, keep: float | None = None) -> Outcome:
    """The factors of `names` that minimise J (module docstring), from the factors `start` (default 1);
    the other tunables of `start` are held at their factors (they are part of what is evaluated)."""
    t0, count = time.perf_counter(), [0]
    held = dict(start or {})
    x0 = np.log([float(held.get(n, 1.0)) for n in names])
    best = {"J": math.inf, "x": x0.copy()}
    lim = math.log(problem.span)

    def J(x):
        count[0] += 1
        res = problem.evaluate({**held, **dict(zip(names, np.exp(x)))})
        val, pen = objective(res, target, floor, keep)
        if val < best["J"]:
            best.update(J=val, x=np.array(x, float))
            w = worst(res)
            progress(f"  [{count[0]:3d}] margin {w.margin:7.3f} ({w.condition.describe()})"
                     + (f", penalty {pen:.3f}" if pen else "") + "  "
                     + ", ".join(f"{n} ×{math.exp(v):.3g}" for n, v in zip(names, x) if abs(v) > 1e-9)
                     + f"  ({time.perf_counter() - t0:.0f} s)")
        if val <= -target + 1e-12 and pen == 0.0:
            raise _Reached
        if count[0] >= max_evaluations:
            raise StopIteration
        return val

    msg, reached = "", False
    try:
        r = minimize(J, x0, method="Powell", bounds=[(-lim, lim)] * len(names),
                     options={"xtol": XTOL, "ftol": FTOL, "maxfev": max_evaluations})
        msg = str(r.message)
    except _Reached:
        msg, reached = f"the target margin {target:g} is reached", True
    except StopIteration:
        msg = "stopped: the evaluation budget (--max-evals) is spent"
    x = best["x"]
    return Outcome(tuple(names), tuple(float(v) for v in np.exp(x)), best["J"], count[0],
                   time.perf_counter() - t0, reached, msg)
