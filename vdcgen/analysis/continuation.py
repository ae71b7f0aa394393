"""Continuation in the contact stiffness: a point whose Newton solve from the static guess
(vdcgen.analysis.equilibrium) finds no equilibrium is solved again from its solved neighbours'
equilibria before it is given up (docs/zwidth.md, The map).

    direct   Newton at k from the nearest solved k's X, each side of the valve from its own
    steps    failing that, steps in log k from that neighbour towards k, each solved from the last:
             a step that fails is halved, one that succeeds doubled, until k is reached, at most
             MAX_SOLVES solves, or the step is below MIN_FRACTION of the way
    then     the same from the nearest solved k on the other side of k, if there is one

A point that none of them solves keeps its verdict "no equilibrium" and the static guess's reason.
Nor is a point tried whose static balance has no solution (an actuator cannot hold the effort at
the impedance equilibrium, vdcgen.analysis.equilibrium.Unholdable): no start changes that.
"""
from __future__ import annotations

import math

from .point import PointResult

MAX_SOLVES = 8            # Newton solves per neighbour (each builds the loop at its k)
MIN_FRACTION = 1.0 / 16   # the shortest step, as a share of the log k distance to the neighbour


def neighbours(k: float, points) -> list[PointResult]:
    """The nearest solved point below k and the nearest above, the nearer (in log k) first."""
    below = [p for p in points if p.solved and p.k is not None and p.k < k]
    above = [p for p in points if p.solved and p.k is not None and p.k > k]
    near = [max(below, key=lambda p: p.k)] if below else []
    near += [min(above, key=lambda p: p.k)] if above else []
    return sorted(near, key=lambda p: abs(math.log(p.k / k)))


def from_neighbour(analysis, k: float, start: PointResult, impedance: bool = True) -> PointResult | None:
    """The point at k continued from the solved point `start` (module docstring); None: not reached."""
    span, t, dt, at = math.log(k / start.k), 0.0, 1.0, start
    for _ in range(MAX_SOLVES):
        t_next = min(1.0, t + dt)
        last = t_next >= 1.0
        k_next = k if last else start.k * math.exp(t_next * span)
        r = analysis.contact(k_next, impedance=impedance and last, guesses=at.guesses())
        if r.solved:
            if last:
                r.continued_from = start.k
                return r
            t, at, dt = t_next, r, 2.0 * dt
        else:
            dt *= 0.5
            if dt < MIN_FRACTION:
                return None
    return None


def recover(analysis, failed: PointResult, points, impedance: bool = True) -> PointResult:
    """`failed` (no equilibrium from the static guess) solved from its neighbours among `points`,
    else `failed` with the continuation's attempt added to its reason."""
    if failed.unholdable:
        return failed
    tried = []
    for start in neighbours(failed.k, points):
        r = from_neighbour(analysis, failed.k, start, impedance)
        if r is not None:
            return r
        tried.append(f"{start.k:.3g}")
    if not tried:
        return failed
    return PointResult(failed.k, (), None, f"{failed.error}; continued from k = {' and '.join(tried)} N/m: "
                                           "no equilibrium either")
