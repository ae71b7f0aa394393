"""A low-pass on the contact force, and what it does to the paper's statements (beyond the paper)."""
from __future__ import annotations

import numpy as np

from ..controller.filters import lowpass_factor
from .report import CheckItem


def force_filter_item(spec) -> CheckItem:
    fc = spec.contact.force_filter
    Ts = spec.sample_time
    beta = lowpass_factor(fc, Ts)                                                # (E-25)
    return CheckItem(
        name="force_filter",
        statement=("(P-31) is fed a first-order low-pass Gf_f of the contact force, "
                   f"Gf_f⁺ = β Gf_f + (1 − β) Gf with f_c = {fc:g} Hz. Theorem 1, Lemmas 5–6 and Theorem 2 then hold "
                   "for Gf_f, not for the raw Gf: the realised impedance equals (P-30) only below f_c, and p_G "
                   "(the step's diagnostic uses Gf_f) is no longer identically zero for the raw force."),
        derived="Gf_f(s) = Gf(s) / (1 + s / (2π f_c)) in continuous time",
        value_at_spec=f"β = {beta:.4f} per Ts = {Ts * 1e3:g} ms; the force loop lags by about {1e3 / (2 * np.pi * fc):.1f} ms",
        holds=False, required=False,
        details={"cutoff_hz": fc, "beta": beta, "lag_ms": 1e3 / (2 * np.pi * fc)})
