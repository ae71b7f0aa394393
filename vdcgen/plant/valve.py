"""Four-edge proportional valve: orifice flows Qa, Qb (equations.md §5) and the spool lag.

Flows (§5), with s the spool position in [−1, 1] (the saturated, lagged command):

    Qa =  cp1 ν(pS − pa) max(s, 0) + cn1 ν(pa − pR) min(s, 0)
    Qb = −cn2 ν(pb − pR) max(s, 0) − cp2 ν(pS − pb) min(s, 0)

so s > 0 connects A to supply and B to return (Qa > 0 fills A, Qb < 0 drains B), s < 0 the reverse.

ν(Δp) = sign(Δp)·sqrt|Δp| has an infinite slope at Δp = 0, which makes the pressure ODE
arbitrarily stiff when a chamber reaches supply or return pressure. Below a transition pressure
p_t the plant replaces it by the laminar (linear-dominated) odd cubic that matches value and slope
at |Δp| = p_t (a C¹ blend):

    ν(Δp) = Δp/sqrt(p_t) · (5/4 − Δp²/(4 p_t²))     for |Δp| < p_t
    ν(Δp) = sign(Δp) sqrt|Δp|                       otherwise

It is odd, strictly increasing, and its slope at 0 is 1.25/sqrt(p_t) (the laminar conductance).
Default p_t = 5e4 Pa (0.28 % of the 18 MPa supply-return span). The worst flow error against the
turbulent law is 0 at both ends of the band and at most 0.20·sqrt(p_t) inside it (at |Δp| ≈ 0.17 p_t).

Spool: a second-order lag of the saturated command (natural frequency f_n, damping ζ),

    s̈ = ω_n² (sat(u) − s) − 2 ζ ω_n ṡ,     ω_n = 2π f_n,      sat(u) = clip(u, −1, 1)

with a hard stroke limit |s| ≤ 1, treated as an inelastic end stop:
- `spool_derivative` is well-posed for any state: it uses clip(s) and freezes outward motion at a
  stop (ṡ := 0 in the position equation when s is at or past ±1 and moving outwards). Because
  |sat(u)| ≤ 1, the acceleration at a stop always points inwards or is zero, so the spool leaves
  the stop only when the command pulls it back.
- `limit_spool` is the projection that makes the stop exact: clip s to [−1, 1] and zero an
  outward velocity. A fixed-step loop applies it after every (sub)step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spec.schema import Valve

DEFAULT_TRANSITION_PRESSURE = 5.0e4   # Pa, laminar blend of ν below |Δp| = p_t


@dataclass(frozen=True)
class ValveParams:
    cp1: float                 # A ← supply  [m³/(s·√Pa)]
    cn1: float                 # A → return
    cp2: float                 # B ← supply
    cn2: float                 # B → return
    spool_frequency: float = 40.0     # Hz
    spool_damping: float = 0.7
    transition_pressure: float = DEFAULT_TRANSITION_PRESSURE   # Pa

    @classmethod
    def from_spec(cls, v: Valve, transition_pressure: float = DEFAULT_TRANSITION_PRESSURE) -> "ValveParams":
        return cls(v.cp1, v.cn1, v.cp2, v.cn2, v.spool_frequency, v.spool_damping, transition_pressure)


def signed_sqrt(dp, transition_pressure=DEFAULT_TRANSITION_PRESSURE):
    """ν(Δp) of §5, regularised below |Δp| = p_t by the C¹ laminar cubic (module docstring)."""
    dp = np.asarray(dp, dtype=float)
    pt = np.asarray(transition_pressure, dtype=float)
    turbulent = np.sign(dp) * np.sqrt(np.abs(dp))
    laminar = dp / np.sqrt(pt) * (1.25 - 0.25 * (dp / pt) ** 2)
    return np.where(np.abs(dp) < pt, laminar, turbulent)


def saturate_command(u):
    """Valve command saturated to ±1 before it reaches the spool."""
    return np.clip(np.asarray(u, dtype=float), -1.0, 1.0)


def flows(v: ValveParams, spool, pa, pb, p_supply, p_return):
    """Qa, Qb [m³/s] into chambers A and B (§5). `spool` is clipped to the stroke ±1."""
    s = np.clip(np.asarray(spool, dtype=float), -1.0, 1.0)
    sp, sn = np.maximum(s, 0.0), np.minimum(s, 0.0)         # S(u) u  and  S(−u) u
    nu = lambda dp: signed_sqrt(dp, v.transition_pressure)  # noqa: E731
    qa = v.cp1 * nu(p_supply - pa) * sp + v.cn1 * nu(pa - p_return) * sn
    qb = -v.cn2 * nu(pb - p_return) * sp - v.cp2 * nu(p_supply - pb) * sn
    return qa, qb


def spool_derivative(v: ValveParams, spool, spool_velocity, u):
    """(ṡ, s̈) of the spool lag with an inelastic stroke stop at ±1 (module docstring)."""
    s = np.asarray(spool, dtype=float)
    sv = np.asarray(spool_velocity, dtype=float)
    wn = 2.0 * np.pi * v.spool_frequency
    sc = np.clip(s, -1.0, 1.0)
    acc = wn ** 2 * (saturate_command(u) - sc) - 2.0 * v.spool_damping * wn * sv
    outward = ((s >= 1.0) & (sv > 0.0)) | ((s <= -1.0) & (sv < 0.0))
    return np.where(outward, 0.0, sv), acc


def limit_spool(spool, spool_velocity):
    """Projection onto the stroke: clip s to [−1, 1] and zero the velocity pointing out of a stop."""
    s = np.asarray(spool, dtype=float)
    sv = np.asarray(spool_velocity, dtype=float)
    sc = np.clip(s, -1.0, 1.0)
    outward = ((sc >= 1.0) & (sv > 0.0)) | ((sc <= -1.0) & (sv < 0.0))
    return sc, np.where(outward, 0.0, sv)
