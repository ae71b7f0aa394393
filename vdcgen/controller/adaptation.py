"""Parameter adaptation by the projection function of Definition 1 (P-3) and its property (P-4).

Continuous time (for the proof, sympy):

    Ṗ = k s κ,  κ = 0 if P ≤ a and s ≤ 0;  0 if P ≥ b and s ≥ 0;  1 otherwise      (P-3)
    (P_c − P)(s − Ṗ/k) ≤ 0  for every constant a ≤ P_c ≤ b                         (P-4)

Discrete time with constant bounds (E-5), the integrator the controller runs:

    θ̂⁺ = clamp(θ̂ + Ts ρ s, lo, hi)

`projection_update` is one implementation for numpy arrays (elementwise), casadi SX/MX/DM and
sympy scalars; only the clamp dispatches on the type.
"""
from __future__ import annotations

import numpy as np

from ..mathops import is_sympy as _is_sympy, sp


def _is_casadi(*args) -> bool:
    import casadi
    return any(isinstance(a, (casadi.SX, casadi.MX, casadi.DM)) for a in args)


def clamp(x, lo, hi):
    """min(max(x, lo), hi), elementwise; casadi.fmin/fmax for casadi, Min/Max for sympy."""
    if _is_casadi(x, lo, hi):
        import casadi
        return casadi.fmin(casadi.fmax(x, lo), hi)
    if _is_sympy(x, lo, hi):
        return sp.Min(sp.Max(x, lo), hi)
    return np.minimum(np.maximum(x, lo), hi)


def projection_update(theta_hat, s, rho, Ts, lo, hi):
    """θ̂⁺ = clamp(θ̂ + Ts ρ s, lo, hi): (P-3) in discrete time, elementwise."""
    return clamp(theta_hat + Ts * rho * s, lo, hi)


# ---------------------------------------------------------------- sympy statements for the proof
def kappa(P, s, a, b) -> sp.Piecewise:
    """κ of (P-3)."""
    return sp.Piecewise((0, sp.And(P <= a, s <= 0)),
                        (0, sp.And(P >= b, s >= 0)),
                        (1, True))


def projection_rate(P, s, k, a, b):
    """Ṗ = k s κ   (P-3)"""
    return k * s * kappa(P, s, a, b)


def projection_property(P_c, P, s, k, P_dot):
    """(P_c − P)(s − Ṗ/k), which (P-4) states is ≤ 0 for a ≤ P_c ≤ b."""
    return (P_c - P) * (s - P_dot / k)


def discrete_projection_property(P_c, theta_hat, theta_next, s, rho, Ts):
    """Discrete analogue of (P-4): (P_c − θ̂⁺)(s − (θ̂⁺ − θ̂)/(Ts ρ)) ≤ 0 for lo ≤ P_c ≤ hi   (E-6)
    Elementwise for numpy arrays; it is the obtuse-angle property of the projection onto [lo, hi]."""
    return (P_c - theta_next) * (s - (theta_next - theta_hat) / (Ts * rho))
