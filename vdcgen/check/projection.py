"""The projection function (P-3): property (P-4) by cases, and its discrete-time integrator."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from vdcgen.controller.actuators import kind
from vdcgen.controller.adaptation import (discrete_projection_property, kappa, projection_property,
                                        projection_rate, projection_update)

from .report import CheckItem, fmt_num


@lru_cache(maxsize=None)
def projection_proof() -> dict:
    """(P-4) over the three cases of κ, and its discrete analogue over the three cases of the clamp.
    Each case is written with non-negative slack symbols, so sympy decides the sign exactly."""
    a = sp.Symbol("a", real=True)
    k = sp.Symbol("k", positive=True)
    c, u, w, sigma = sp.symbols("c u w sigma", nonnegative=True)   # b = a + c ≥ a
    b = a + c
    s_free, P_free = sp.Symbol("s", real=True), sp.Symbol("P", real=True)
    cases = {
        # P ≤ a, s ≤ 0 ⇒ κ = 0; a ≤ P_c
        "P ≤ a and s ≤ 0 (κ = 0)": dict(P=a - u, s=-sigma, P_c=a + w),
        # P ≥ b, s ≥ 0 ⇒ κ = 0; P_c ≤ b
        "P ≥ b and s ≥ 0 (κ = 0)": dict(P=b + u, s=sigma, P_c=b - w),
    }
    out = {}
    for name, v in cases.items():
        kap = kappa(v["P"], v["s"], a, b)
        expr = sp.factor(projection_property(v["P_c"], v["P"], v["s"], k,
                                             projection_rate(v["P"], v["s"], k, a, b)))
        out[name] = {"kappa": str(kap), "expression": str(expr), "holds": bool(kap == 0 and expr.is_nonpositive)}
    # otherwise κ = 1: Ṗ = k s, so s − Ṗ/k = 0
    expr = sp.simplify(projection_property(sp.Symbol("P_c"), P_free, s_free, k, k * s_free * 1))
    out["otherwise (κ = 1)"] = {"kappa": "1", "expression": str(expr), "holds": expr == 0}

    # discrete: θ̂⁺ = clamp(y, lo, hi), y = θ̂ + Ts ρ s, θ̂ = y − Ts ρ s
    y, s = sp.Symbol("y", real=True), sp.Symbol("s", real=True)
    Ts, rho, du, dv = sp.symbols("T_s rho u v", positive=True)
    theta = y - Ts * rho * s
    discrete = {"y < lo": dict(lo=y + du, hi=y + du + c, P_c=y + du + w),
                "y > hi": dict(lo=y - du - c, hi=y - du, P_c=y - du - w),
                "lo ≤ y ≤ hi": dict(lo=y - du, hi=y + dv, P_c=sp.Symbol("P_c", real=True))}
    out_d = {}
    for name, v in discrete.items():
        nxt = projection_update(theta, s, rho, Ts, v["lo"], v["hi"])
        expr = sp.factor(sp.simplify(discrete_projection_property(v["P_c"], theta, nxt, s, rho, Ts)))
        out_d[name] = {"theta_next": str(sp.simplify(nxt)), "expression": str(expr),
                       "holds": bool(expr == 0 or expr.is_nonpositive)}
    return {"continuous": out, "discrete": out_d,
            "holds": all(c["holds"] for c in out.values()) and all(c["holds"] for c in out_d.values())}


def projection_trial(n_updates: int, rng: np.random.Generator, Ts: float, rho, n_params: int = 13) -> dict:
    """Discrete-time property test: run θ̂ ← clamp(θ̂ + Ts ρ s, lo, hi) with random, heavy-tailed s
    for n_updates scalar updates (n_params in parallel); θ̂ must stay in [lo, hi] and the discrete
    (P-4) expression must be ≤ 0 (to rounding) for a random P_c in [lo, hi] at every step."""
    rho = np.broadcast_to(np.asarray(rho, float), (n_params,))
    centre = rng.normal(size=n_params) * 10.0 ** rng.uniform(-3, 3, n_params)
    half = np.abs(centre) * rng.uniform(0.05, 1.0, n_params) + 1e-6
    lo, hi = centre - half, centre + half
    theta = rng.uniform(lo, hi)
    steps = -(-n_updates // n_params)
    inside, p4_ok, worst, clamped = True, True, -np.inf, 0
    for _ in range(steps):
        s = rng.standard_cauchy(n_params) * 0.1 * half / (Ts * rho)
        nxt = projection_update(theta, s, rho, Ts, lo, hi)
        P_c = rng.uniform(lo, hi)
        prop = discrete_projection_property(P_c, theta, nxt, s, rho, Ts)
        rounding = 8 * np.finfo(float).eps * (np.abs(theta) + np.abs(Ts * rho * s) + np.abs(hi)) / (Ts * rho)
        allowance = np.abs(P_c - nxt) * rounding
        p4_ok &= bool(np.all(prop <= allowance))
        worst = max(worst, float(np.max(prop / (np.abs(P_c - nxt) * np.abs(s) + allowance + 1e-300))))
        inside &= bool(np.all((nxt >= lo) & (nxt <= hi)))
        clamped += int(np.count_nonzero((nxt == lo) | (nxt == hi)))
        theta = nxt
    return {"updates": steps * n_params, "inside_bounds": inside, "clamped_updates": clamped,
            "worst_relative_P4": worst, "P4_holds": p4_ok, "holds": bool(inside and p4_ok)}


def adaptation_gains(spec) -> np.ndarray:
    """Every update gain ρ of the spec: the 13 of each object's θ̂ (control.default and
    control.objects) and each actuator's own (a hydraulic one's rho_friction, rho_pressure and
    rho_valve): (E-5), (E-19)-(E-21)."""
    gains = list(spec.control.default.rho)
    for _, oc in spec.control.objects:
        gains += list(oc.rho)
    for a in spec.actuators:
        gains += list(kind(a).adaptation_gains(a).values())
    return np.array(gains, float)


def projection_item(spec, n_updates: int = 20000, seed: int = 0) -> CheckItem:
    """(P-4) proven for every ρ > 0, and tried with the spec's positive gains. A parameter with
    ρ = 0 is not adapted: θ̂ stays at its initial value, its term θ̃ᵀθ̃/(2ρ) is absent from the
    Lyapunov function, and (P-4) is vacuous for it. No adaptation at all is a valid choice."""
    proof = projection_proof()
    gains = adaptation_gains(spec)
    rho = gains[gains > 0]
    lines = [f"  {name}: κ = {c['kappa']}, (P_c − P)(s − Ṗ/k) = {c['expression']} ≤ 0: {c['holds']}"
             for name, c in proof["continuous"].items()]
    lines += [f"  discrete, {name}: θ̂⁺ = {c['theta_next']}, (P_c − θ̂⁺)(s − (θ̂⁺ − θ̂)/(Ts ρ)) = "
              f"{c['expression']} ≤ 0: {c['holds']}" for name, c in proof["discrete"].items()]
    derived = ("a ≤ P_c ≤ b; slack symbols u, w, σ, c ≥ 0 (b = a + c):\n" + "\n".join(lines))
    unadapted = f"{gains.size - rho.size} of {gains.size} update gains are ρ = 0 (not adapted: (P-4) is vacuous for them)"
    if rho.size == 0:
        value = (f"no adaptation: every update gain ρ is 0 ({gains.size} gains), so θ̂ stays at its initial "
                 "value and the Lyapunov function has no adaptation term; (P-4) is vacuous and holds")
        return CheckItem("projection", _STATEMENT, derived, value, bool(proof["holds"]),
                         {"proof": proof, "trial": None, "adapted_gains": 0})
    trial = projection_trial(n_updates, np.random.default_rng(seed), spec.sample_time, rho, n_params=rho.size)
    value = (f"θ̂ ← clamp(θ̂ + Ts ρ s, lo, hi) with Ts = {fmt_num(spec.sample_time)} s and the spec's "
             f"{rho.size} positive ρ over {trial['updates']} random updates ({trial['clamped_updates']} clamped): "
             f"stays in bounds: {trial['inside_bounds']}, discrete (P-4) holds: {trial['P4_holds']}"
             + (f"; {unadapted}" if rho.size < gains.size else ""))
    return CheckItem("projection", _STATEMENT, derived, value, bool(proof["holds"] and trial["holds"]),
                     {"proof": proof, "trial": trial, "adapted_gains": int(rho.size)})


_STATEMENT = ("Projection function (P-3): for every a ≤ P_c ≤ b, (P_c − P)(s − Ṗ/k) ≤ 0 (P-4); its discrete "
              "integrator θ̂⁺ = clamp(θ̂ + Ts ρ s, lo, hi) keeps θ̂ in [lo, hi] and meets the discrete (P-4); "
              "a parameter with ρ = 0 is not adapted and (P-4) is vacuous for it")
