"""A filter on the contact force, and what it does to the paper's statements (beyond the paper).

(P-31) is fed a filtered force Gf_f. Theorem 1, Lemmas 5-6 and Theorem 2 then hold for Gf_f, not
for the raw Gf, so the item is stated, never hidden. Its properties are checked as well: the
filter passes a constant force unchanged (unit DC gain, sympy) and, for the ramp filter (E-30),
follows a ramp without steady-state error in continuous time; the lag of the emitted discrete
filter to a ramp is measured on its own matrices.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from ..controller.filters import lowpass_factor, ramp_filter_matrices
from .report import CheckItem


def _transfer(ff):
    """H(s) of the filter, and its lag to a ramp in continuous time, lim (1 − H)/s at s = 0."""
    s = sp.Symbol("s")
    w, z = 2 * sp.pi * sp.nsimplify(ff.cutoff), sp.nsimplify(ff.damping)
    H = 1 / (1 + s / w) if ff.type == "lowpass" else (w ** 2 + 2 * z * w * s) / (s ** 2 + 2 * z * w * s + w ** 2)
    dc = sp.simplify(H.subs(s, 0))
    lag = sp.limit(sp.simplify((1 - H) / s), s, 0)
    return H, dc, lag


def discrete_ramp_lag(ff, Ts: float, steps: int = 4000) -> float:
    """How far behind a unit ramp the emitted discrete filter settles, in seconds."""
    x = np.arange(steps) * Ts
    if ff.type == "lowpass":
        a, y = lowpass_factor(ff.cutoff, Ts), 0.0
        for xk in x:
            y = a * y + (1 - a) * xk
        return float(x[-1] - y)
    Phi, c = ramp_filter_matrices(ff.cutoff, ff.damping, Ts)
    state = np.zeros(2)
    for xk in x:
        state = Phi @ np.array([state[0], state[1], xk])
    return float(x[-1] - c @ state)


def force_filter_item(spec) -> CheckItem:
    ff, Ts = spec.contact.force_filter, spec.sample_time
    H, dc, lag = _transfer(ff)
    dlag = discrete_ramp_lag(ff, Ts)
    if ff.type == "lowpass":
        what = (f"a first-order low-pass Gf_f of the contact force, Gf_f⁺ = β Gf_f + (1 − β) Gf with "
                f"f_c = {ff.cutoff:g} Hz, β = {lowpass_factor(ff.cutoff, Ts):.4f} (E-25)")
    else:
        what = (f"the ramp-tracking filter (E-30) of the contact force, f_c = {ff.cutoff:g} Hz, ζ = {ff.damping:g}: "
                "unit gain to a constant force, no steady-state error to a ramp")
    return CheckItem(
        name="force_filter",
        statement=(f"(P-31) is fed {what}. Theorem 1, Lemmas 5–6 and Theorem 2 then hold for Gf_f, not for the "
                   "raw Gf: the realised impedance equals (P-30) only below f_c, and p_G (the step's diagnostic "
                   "uses Gf_f) is no longer identically zero for the raw force."),
        derived=f"Gf_f(s) = H(s) Gf(s), H(s) = {sp.sstr(sp.simplify(H))}; H(0) = {dc}; ramp lag lim (1 − H)/s = {lag}",
        value_at_spec=(f"DC gain {dc}; lag to a ramp {float(lag) * 1e3:.1f} ms continuous, {dlag * 1e3:.2f} ms "
                       f"for the emitted filter at Ts = {Ts * 1e3:g} ms"),
        holds=False, required=False,
        details={"type": ff.type, "cutoff_hz": ff.cutoff, "damping": ff.damping, "dc_gain": float(dc),
                 "ramp_lag_s": float(lag), "discrete_ramp_lag_s": dlag})
