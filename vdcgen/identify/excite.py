"""The excitation trajectory of `vdcgen excite`: a Fourier series per joint (E-67) chosen for the
condition number of the stacked base regressor (E-66) over one period, within the machine's bounds.

    minimise   log10 cond(W_1)        W_1: the base regressor (E-66) at REGRESSOR_SAMPLES times of a period
    subject to q_lo + m ≤ q(t_g) ≤ q_hi − m     m = LIMIT_MARGIN × the joint's range
               |q̇(t_g)| ≤ RATE_SHARE q̇_max(q(t_g))   q̇_max: (E-41) without its SAFETY, the valve's
                                                      full flow at the relief's drop (the joint's limits.velocity
                                                      for an ideal actuator)
               |τ(t_g)| ≤ EFFORT_SHARE τ_max(q(t_g))  τ = W θ (E-65) of the spec's bodies; τ_max the
                                                      relief's force through the lever (E-43)
               h(q(t_g)) ≥ floor      h: {G}'s height along −gravity (only with a floor)
               q̇(0) = 0, q̈(0) = 0     Σ_k a_ik = 0, Σ_k k b_ik = 0: the series starts (and, periodic, ends) at rest

on CONSTRAINT_SAMPLES times t_g of the period (each rate bound tightened by GRID_SLACK, the floor raised by FLOOR_SLACK, so that the
bounds hold between the samples too: `verify` checks them on a grid FINE times finer). scipy's
SLSQP, its derivatives by finite differences; the initial guess is a seeded random series scaled
to half of its largest feasible amplitude, so a seed gives one result.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..controller.plausibility import SAFETY, effort_bounds, joint_rate_bounds
from ..sim.joint_path import FourierPath, basis
from .base import BaseParameters, base_parameters, stacked_regressor, theta_vector

LIMIT_MARGIN = 0.05        # × the joint's range, inside either limit
RATE_SHARE = 0.3           # of the valve's full flow: 0.3 of the no-load speed leaves 0.91 of the pressure drop for force
EFFORT_SHARE = 0.6         # of the relief's effort: the rest is the force loop's (and the contact's) margin
GRID_SLACK = 0.98          # the sampled bounds' share of the bound
FLOOR_SLACK = 0.01         # m above the floor at the samples
REGRESSOR_SAMPLES = 100    # states of the period in W_1
CONSTRAINT_SAMPLES = 200   # times of the period the bounds are imposed at
FINE = 10                  # verify: that many times finer
MAX_ITERATIONS = 150


@dataclass(frozen=True)
class Bounds:
    lower: np.ndarray        # the joint limits less the margin
    upper: np.ndarray
    limits: tuple            # (lower, upper) as the spec gives them
    rate_share: float
    floor: float | None


@dataclass(frozen=True)
class Excitation:
    path: FourierPath
    initial: FourierPath
    cond: float
    cond_initial: float
    base: BaseParameters
    bounds: Bounds
    iterations: int
    seconds: float
    message: str
    worst: dict             # verify: the largest share of each bound on the fine grid


def joint_bounds(model, limit_margin: float = LIMIT_MARGIN, floor: float | None = None,
                 rate_share: float = RATE_SHARE) -> Bounds:
    """The bounds of the module docstring; a controlled joint without limits is a SpecError."""
    spec = model.spec
    for j in model.joints:
        if j.lower is None or j.upper is None:
            i = next(k for k, s in enumerate(spec.joints) if s.name == j.name)
            raise spec.error(f"joints[{i}].limits", f"joint '{j.name}' has no limits; an excitation stays "
                             "inside the joint limits", "limits: {lower: ..., upper: ...}")
    lo = np.array([j.lower for j in model.joints], float)
    hi = np.array([j.upper for j in model.joints], float)
    m = limit_margin * (hi - lo)
    return Bounds(lo + m, hi - m, (lo, hi), rate_share, floor)


def rate_limits(model, Q, share: float) -> np.ndarray:
    """share × q̇_max at the poses Q: (E-41) of vdcgen.controller.plausibility without its SAFETY."""
    return share * joint_rate_bounds(model, Q) / SAFETY


def heights(model, Q) -> np.ndarray:
    """{G}'s height along −gravity at the poses Q."""
    fk, _ = model.frame_functions(model.spec.contact.frame)
    up = -np.asarray(model.spec.gravity, float) / np.linalg.norm(model.spec.gravity)
    p = np.array(fk.map(len(Q))(np.asarray(Q, float).T)[0])     # 3 × poses
    return up @ p


class Problem:
    """The optimisation of the module docstring for one model, period and number of harmonics."""

    def __init__(self, model, period: float, harmonics: int, bounds: Bounds, base: BaseParameters):
        self.model, self.period, self.N, self.bounds, self.base = model, period, harmonics, bounds, base
        self.n = model.n_dof
        self.omega = 2 * math.pi / period
        t_reg = np.arange(REGRESSOR_SAMPLES) * period / REGRESSOR_SAMPLES
        t_con = np.arange(CONSTRAINT_SAMPLES) * period / CONSTRAINT_SAMPLES
        self.reg_basis = basis(t_reg, self.omega, harmonics)
        self.con_basis = basis(t_con, self.omega, harmonics)
        self.rest = basis([0.0], self.omega, harmonics)
        self.theta = theta_vector(model)

    # x: n × (2N + 1) rows [q0_i, a_i, b_i], flattened
    def path(self, x) -> FourierPath:
        X = np.asarray(x, float).reshape(self.n, 2 * self.N + 1)
        return FourierPath(self.period, X[:, 0].copy(), X[:, 1:self.N + 1].copy(), X[:, self.N + 1:].copy())

    def motion(self, x, B):
        X = np.asarray(x, float).reshape(self.n, 2 * self.N + 1)
        return tuple(P @ X.T for P in B)

    def cond(self, x) -> float:
        W = self.base.base_regressor(stacked_regressor(self.model, *self.motion(x, self.reg_basis)))
        s = np.linalg.svd(W, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")

    def objective(self, x) -> float:
        return math.log10(min(self.cond(x), 1e300))

    def margins(self, x, B=None, slack: float = GRID_SLACK) -> np.ndarray:
        """Every sampled bound as a value ≥ 0 where it holds (the module docstring)."""
        q, dq, ddq = self.motion(x, B or self.con_basis)
        b = self.bounds
        r = rate_limits(self.model, q, b.rate_share) * slack
        tau = (stacked_regressor(self.model, q, dq, ddq) @ self.theta).reshape(q.shape)
        e = EFFORT_SHARE * effort_bounds(self.model, q) * slack
        parts = [(b.upper - q).ravel(), (q - b.lower).ravel(), (r - dq).ravel(), (r + dq).ravel(),
                 (e - tau).ravel(), (e + tau).ravel()]
        if b.floor is not None:
            parts.append(heights(self.model, q) - b.floor - (FLOOR_SLACK if slack < 1 else 0.0))
        return np.concatenate(parts)

    def at_rest(self, x) -> np.ndarray:
        """q̇(0), q̈(0) of every joint."""
        _, dq, ddq = self.motion(x, self.rest)
        return np.concatenate([dq.ravel(), ddq.ravel()])

    def initial(self, seed: int) -> np.ndarray:
        """A seeded random series, q0 mid-range, harmonics decaying as 1/k, made to start at rest, and
        scaled to half of the largest amplitude within the bounds (bisection)."""
        rng = np.random.default_rng(seed)
        k = np.arange(1, self.N + 1)
        a, b = rng.standard_normal((self.n, self.N)) / k, rng.standard_normal((self.n, self.N)) / k
        q0 = 0.5 * (self.bounds.lower + self.bounds.upper)
        return self.scaled(self.at_rest_projection(np.hstack([q0[:, None], a, b]).ravel()), 0.5)

    def at_rest_projection(self, x) -> np.ndarray:
        """x with Σ_k a_ik = 0 and Σ_k k b_ik = 0 (the nearest such a, b): q̇(0) = q̈(0) = 0."""
        X = np.asarray(x, float).reshape(self.n, 2 * self.N + 1).copy()
        k = np.arange(1, self.N + 1)
        a, b = X[:, 1:self.N + 1], X[:, self.N + 1:]
        a -= a.mean(axis=1, keepdims=True)
        b -= (b @ k)[:, None] * k / (k @ k)
        return X.ravel()

    def scaled(self, x, share: float = 1.0, slack: float = GRID_SLACK) -> np.ndarray:
        """x with its harmonics (a, b; q0 kept, so still at rest at 0) scaled to `share` of the largest
        amplitude within the bounds (bisection on the factor)."""
        X = np.asarray(x, float).reshape(self.n, 2 * self.N + 1)

        def x_of(s):
            return np.hstack([X[:, :1], s * X[:, 1:]]).ravel()

        def ok(s):
            return np.all(self.margins(x_of(s), slack=slack) >= 0)
        lo, hi = 0.0, 1.0
        while ok(hi) and hi < 1e6:
            lo, hi = hi, 2 * hi
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        return x_of(share * lo)

    def verify(self, x) -> dict:
        """The largest share of each bound on a grid FINE times finer than the constraints' (≤ 1: held)."""
        t = np.arange(CONSTRAINT_SAMPLES * FINE) * self.period / (CONSTRAINT_SAMPLES * FINE)
        q, dq, ddq = self.motion(x, basis(t, self.omega, self.N))
        b = self.bounds
        lo, hi = b.limits
        out = {"limits": float(np.max(np.abs(q - 0.5 * (lo + hi)) / (0.5 * (hi - lo)))),
               "rates": float(np.max(np.abs(dq) / rate_limits(self.model, q, b.rate_share))),
               "efforts": float(np.max(np.abs((stacked_regressor(self.model, q, dq, ddq) @ self.theta).reshape(q.shape))
                                       / (EFFORT_SHARE * effort_bounds(self.model, q))))}
        if b.floor is not None:
            out["floor_clearance_m"] = float(np.min(heights(self.model, q) - b.floor))
        return out


def excite(model, duration: float, harmonics: int = 5, seed: int = 0, floor: float | None = None,
           progress=None, max_iterations: int = MAX_ITERATIONS) -> Excitation:
    """The excitation of `model` over one period `duration` (the module docstring)."""
    progress = progress or (lambda s: print(s, file=sys.stderr, flush=True))
    bounds = joint_bounds(model, floor=floor)
    base = base_parameters(model)
    pb = Problem(model, duration, harmonics, bounds, base)
    t0 = time.perf_counter()
    x0 = pb.initial(seed)
    if floor is not None and not np.all(pb.margins(x0) >= 0):
        raise model.spec.error("contact.frame", f"the tool point cannot stay above the floor {floor:g} m at the "
                               "mid-range pose", "a floor below the tool's reach (--floor)")
    c0 = pb.cond(x0)
    progress(f"excite: {model.name}: {base.rank} base parameters; {len(x0)} coefficients; initial cond {c0:.4g}")
    it = [0]

    def report(xk):
        it[0] += 1
        progress(f"excite: iteration {it[0]}: cond {pb.cond(xk):.4g} ({time.perf_counter() - t0:.1f} s)")
    res = scipy.optimize.minimize(pb.objective, x0, method="SLSQP", callback=report,
                                  constraints=[{"type": "ineq", "fun": pb.margins}, {"type": "eq", "fun": pb.at_rest}],
                                  options={"maxiter": max_iterations, "ftol": 1e-6, "eps": 1e-6})
    x = pb.at_rest_projection(res.x)          # SLSQP's equalities to its tolerance, then exactly
    if not np.all(pb.margins(x, slack=1.0) >= -1e-6):      # outside the bounds: its amplitude scaled back
        progress(f"excite: SLSQP ({res.message}) ended outside the bounds; its harmonics scaled back within them")
        x = pb.scaled(x, 1.0)
    if pb.cond(x) >= c0:
        progress("excite: no better than the initial guess, which is kept")
        x = x0
    return Excitation(pb.path(x), pb.path(x0), pb.cond(x), c0, base, bounds, it[0], time.perf_counter() - t0,
                      str(res.message), pb.verify(x))
