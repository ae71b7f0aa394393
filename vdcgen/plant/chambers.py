"""Cylinder chambers: pressure dynamics, leakage, piston force and stored energy (equations.md §5).

    Va = Va0 + Aa x,    Vb = Vb0 + Ab (l − x)                 (x clipped to the stroke [0, l])
    QL = cl (pa − pb)                                          internal leakage A → B
    ṗa = β (Qa − Aa ẋ − QL) / Va
    ṗb = β (Qb + Ab ẋ + QL) / Vb
    f_p = Aa pa − Ab pb

Pressure limits. The chamber pressures are kept in [p_min, p_max] with
    p_max = p_supply + margin            (a relief valve: pressure cannot build further)
    p_min = max(p_return − margin, 0)    (cavitation / anti-cavitation check: never negative)
and margin = 1 MPa by default, so 0 ≤ p ≤ 20 MPa for the reference rig (inside the 0–25 MPa
transmitter span). It is done in two parts, the same way as the spool stroke:
- `pressure_derivatives` takes pressures already clipped to the limits and zeroes a derivative that
  would push a pressure further out of them (ṗ := 0 at/above p_max when ṗ > 0, at/below p_min when
  ṗ < 0). The fluid the chamber can no longer absorb is taken to leave through the relief (or enter
  through the check valve), so the model stays well-posed and the limit is dissipative.
- `limit_pressures` is the projection (a clip) a fixed-step loop applies after every (sub)step, so
  an intermediate Runge–Kutta overshoot never survives a step.
A hard clip rather than a smooth barrier keeps the in-range dynamics exactly the §5 model; a smooth
relief flow c_r·max(p − p_max, 0) would add an eigenvalue β c_r / V that is stiffer than anything
else in the plant for a tight limit.

Stored energy. For constant β and a fixed mass of fluid, V·exp(p/β) is invariant, and the
energy released by expanding a chamber from p down to 0 is

    W(p, V) = V β (exp(p/β) − 1 − p/β)  ≈  V p² / (2β)

which obeys dW/dt = −p dV/dt exactly along ṗ = −β V̇ / V (closed valve, no leakage), so
W_a + W_b + kinetic energy is conserved in a frictionless free oscillation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spec.schema import Hydraulics

DEFAULT_PRESSURE_MARGIN = 1.0e6   # Pa beyond [p_return, p_supply]


@dataclass(frozen=True)
class ChamberParams:
    Aa: float                 # piston-side area [m²]
    Ab: float                 # rod-side (annulus) area [m²]
    stroke: float             # l [m]
    Va0: float                # dead volumes [m³]
    Vb0: float
    beta: float               # effective bulk modulus [Pa]
    leakage: float            # cl [m³/(s·Pa)]
    p_supply: float           # [Pa]
    p_return: float
    pressure_margin: float = DEFAULT_PRESSURE_MARGIN

    @classmethod
    def from_spec(cls, h: Hydraulics, pressure_margin: float = DEFAULT_PRESSURE_MARGIN) -> "ChamberParams":
        return cls(h.Aa, h.Ab, h.stroke, h.Va0, h.Vb0, h.beta, h.leakage, h.p_supply, h.p_return,
                   pressure_margin)

    @property
    def p_min(self):
        return np.maximum(self.p_return - self.pressure_margin, 0.0)

    @property
    def p_max(self):
        return self.p_supply + self.pressure_margin


def volumes(c: ChamberParams, x):
    """Va, Vb [m³]; x is clipped to [0, stroke], so both stay at least their dead volumes."""
    xc = np.clip(np.asarray(x, dtype=float), 0.0, c.stroke)
    return c.Va0 + c.Aa * xc, c.Vb0 + c.Ab * (c.stroke - xc)


def leakage_flow(c: ChamberParams, pa, pb):
    """QL = cl (pa − pb), from A to B (§5)."""
    return c.leakage * (np.asarray(pa, dtype=float) - pb)


def limit_pressures(c: ChamberParams, pa, pb):
    """Projection onto [p_min, p_max] (module docstring)."""
    return np.clip(pa, c.p_min, c.p_max), np.clip(pb, c.p_min, c.p_max)


def _hold_at_limits(c: ChamberParams, p, dp):
    out = ((p >= c.p_max) & (dp > 0.0)) | ((p <= c.p_min) & (dp < 0.0))
    return np.where(out, 0.0, dp)


def pressure_derivatives(c: ChamberParams, pa, pb, qa, qb, x, xdot):
    """ṗa, ṗb [Pa/s] (§5), held at the pressure limits. Give pressures already clipped."""
    va, vb = volumes(c, x)
    ql = leakage_flow(c, pa, pb)
    dpa = c.beta * (qa - c.Aa * xdot - ql) / va
    dpb = c.beta * (qb + c.Ab * xdot + ql) / vb
    return _hold_at_limits(c, pa, dpa), _hold_at_limits(c, pb, dpb)


def piston_force(c: ChamberParams, pa, pb):
    """f_p = Aa pa − Ab pb [N] (§5), positive extending."""
    return c.Aa * np.asarray(pa, dtype=float) - c.Ab * np.asarray(pb, dtype=float)


def hydraulic_stiffness(c: ChamberParams, x):
    """Hydraulic spring of the closed cylinder, k_h = β (Aa²/Va + Ab²/Vb) [N/m]."""
    va, vb = volumes(c, x)
    return c.beta * (c.Aa ** 2 / va + c.Ab ** 2 / vb)


def stored_energy(c: ChamberParams, pa, pb, x):
    """W_a + W_b [J], W = V β (exp(p/β) − 1 − p/β) ≈ V p²/(2β) (module docstring)."""
    va, vb = volumes(c, x)
    w = lambda v, p: v * c.beta * (np.expm1(p / c.beta) - p / c.beta)  # noqa: E731
    return w(va, np.asarray(pa, dtype=float)) + w(vb, np.asarray(pb, dtype=float))
