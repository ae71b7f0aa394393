"""Four-edge proportional valve: the orifice law (E-13), the flows Qa, Qb (E-14), the spool lag (E-15).

    ν(Δp) = sign(Δp) sqrt|Δp|                      for |Δp| ≥ p_t           (E-13)
          = Δp/sqrt(p_t) · (5/4 − Δp²/(4 p_t²))    below: the C¹ laminar blend
    Qa =  cp1 ν(pS − pa) max(s, 0) + cn1 ν(pa − pR) min(s, 0)                 (E-14)
    Qb = −cn2 ν(pb − pR) max(s, 0) − cp2 ν(pS − pb) min(s, 0)
    s̈  = ω_n² (clip(u, −1, 1) − s) − 2 ζ ω_n ṡ,   ω_n = 2π f_n                (E-15)

s > 0 connects A to supply and B to return. The blend keeps the pressure ODE finite-stiff where a
chamber reaches pS or pR: it matches ν's value and slope at |Δp| = p_t, is odd and increasing, has
the slope 1.25/sqrt(p_t) at 0, and differs from the turbulent law by at most 0.20 sqrt(p_t). The
default p_t = 5e4 Pa is 0.28 % of the reference rig's 18 MPa supply-return span.

The stroke |s| ≤ 1 is an inelastic end stop (vdcgen.plant.stops): `spool_derivative` holds an
outward ṡ at a stop, `limit_spool` is the projection after each substep. As |clip(u)| ≤ 1, the
acceleration at a stop points inwards or is zero.

Each law is written once over `vdcgen.mathops`: numpy for the Python plant (elementwise over a
stack of cylinders) and CasADi SX for the compiled plant.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mathops import ops
from ..spec.schema import Valve
from . import stops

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
    """ν(Δp) (E-13): sign(Δp) sqrt|Δp|, the laminar cubic below |Δp| = p_t."""
    m = ops(dp, transition_pressure)
    dp, pt = m.asarray(dp), m.asarray(transition_pressure)
    laminar = dp / m.sqrt(pt) * (1.25 - 0.25 * (dp / pt) ** 2)
    turbulent = m.sign(dp) * m.sqrt(m.fabs(dp))
    return m.where(m.fabs(dp) < pt, laminar, turbulent)


def saturate_command(u):
    """The valve command saturated to ±1 before it reaches the spool (E-15)."""
    m = ops(u)
    return m.clip(m.asarray(u), -1.0, 1.0)


def flows(v: ValveParams, spool, pa, pb, p_supply, p_return):
    """Qa, Qb [m³/s] into chambers A and B (E-14); `spool` is clipped to the stroke ±1."""
    m = ops(spool, pa, pb)
    s = m.clip(m.asarray(spool), -1.0, 1.0)
    sp, sn = m.fmax(s, 0.0), m.fmin(s, 0.0)                 # S(u) u  and  S(−u) u
    nu = lambda dp: signed_sqrt(dp, v.transition_pressure)  # noqa: E731
    qa = v.cp1 * nu(p_supply - pa) * sp + v.cn1 * nu(pa - p_return) * sn
    qb = -v.cn2 * nu(pb - p_return) * sp - v.cp2 * nu(p_supply - pb) * sn
    return qa, qb


def spool_derivative(v: ValveParams, spool, spool_velocity, u):
    """(ṡ, s̈) of the spool lag (E-15), ṡ held at the stroke stops ±1."""
    m = ops(spool, spool_velocity, u)
    s, sv = m.asarray(spool), m.asarray(spool_velocity)
    wn = 2.0 * np.pi * v.spool_frequency
    acc = wn ** 2 * (saturate_command(u) - m.clip(s, -1.0, 1.0)) - 2.0 * v.spool_damping * wn * sv
    return stops.hold(s, sv, -1.0, 1.0), acc


def limit_spool(spool, spool_velocity):
    """Projection onto the stroke (E-28): s clipped to [−1, 1], a velocity out of a stop zeroed."""
    m = ops(spool, spool_velocity)
    return stops.project(m.asarray(spool), m.asarray(spool_velocity), -1.0, 1.0)
