"""Chambers (E-16): volumes, leakage, pressure rates held at the limits, stored energy; of a
cylinder, and of a motor, whose chambers keep their volumes (E-54).

    Va = Va0 + Aa x,    Vb = Vb0 + Ab (l − x)       x clipped to the stroke [0, l]
    QL = cl (pa − pb)                                internal leakage A → B
    ṗa = β (Qa − Aa ẋ − QL) / Va,   ṗb = β (Qb + Ab ẋ + QL) / Vb

    f_p = Aa pa − Ab pb                             the piston force (E-17), `piston_force`

A motor's chambers (Aa = Ab = D, its displacement per radian of its shaft, x the shaft angle)
have the constant volumes Va0, Vb0 (`pressure_rates` at those volumes) and f_p = D (pa − pb) its
hydraulic torque (E-54). Qa flows into A and Qb into B (vdcgen.plant.valve), for both.

Pressure limits [p_min, p_max] = [max(pR − margin, 0), pS + margin], margin 1 MPa by default (a
relief valve above, an anti-cavitation check below; 0…20 MPa for the reference rig, inside the
transmitter span). As for the spool stroke (vdcgen.plant.stops): `pressure_derivatives` takes
pressures already clipped and holds a rate that would push one further out, and `limit_pressures`
is the projection after every substep. The fluid a chamber cannot take leaves through the relief,
so a limit dissipates. A hard limit keeps the in-range dynamics exactly (E-16); a smooth relief
flow c_r max(p − p_max, 0) would add an eigenvalue β c_r / V, stiffer than the rest of the plant.

Stored energy: W = V β (exp(p/β) − 1 − p/β) ≈ V p²/(2β), with dW/dt = −p dV/dt along (E-16) for a
closed valve and no leakage, so W_a + W_b + the mechanical energy is conserved in a frictionless
free oscillation. In chambers of constant volume (E-54) the compressed oil stores exactly
W = V0 p²/(2β): along ṗ = −β D ẋ / V0 its rate is −p D ẋ, the work the shaft takes out.

The laws are written once over `vdcgen.mathops` (numpy and CasADi SX); `stored_energy` is numpy.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mathops import ops
from ..spec.schema import Hydraulics, MotorHydraulics
from . import stops

DEFAULT_PRESSURE_MARGIN = 1.0e6   # Pa beyond [p_return, p_supply]


@dataclass(frozen=True)
class ChamberParams:
    Aa: float                 # piston-side area [m²] (a motor: its displacement D [m³/rad])
    Ab: float                 # rod-side (annulus) area [m²] (a motor: D)
    stroke: float | None      # l [m]; None: a motor's, no stroke
    Va0: float                # dead volumes [m³]
    Vb0: float
    beta: float               # effective bulk modulus [Pa]
    leakage: float            # cl [m³/(s·Pa)]
    p_supply: float           # [Pa]
    p_return: float
    pressure_margin: float = DEFAULT_PRESSURE_MARGIN

    @classmethod
    def from_spec(cls, h: Hydraulics | MotorHydraulics, pressure_margin: float = DEFAULT_PRESSURE_MARGIN) -> "ChamberParams":
        return cls(h.Aa, h.Ab, h.stroke, h.Va0, h.Vb0, h.beta, h.leakage, h.p_supply, h.p_return,
                   pressure_margin)

    @property
    def p_min(self):
        return np.maximum(self.p_return - self.pressure_margin, 0.0)

    @property
    def p_max(self):
        return self.p_supply + self.pressure_margin


def volumes(c: ChamberParams, x):
    """Va, Vb [m³] (E-16); x is clipped to [0, stroke], so both stay at least their dead volumes."""
    m = ops(x)
    xc = m.clip(m.asarray(x), 0.0, c.stroke)
    return c.Va0 + c.Aa * xc, c.Vb0 + c.Ab * (c.stroke - xc)


def leakage_flow(c: ChamberParams, pa, pb):
    """QL = cl (pa − pb), from A to B (E-16)."""
    m = ops(pa, pb)
    return c.leakage * (m.asarray(pa) - pb)


def limit_pressures(c: ChamberParams, pa, pb):
    """Projection onto [p_min, p_max] (E-16), (E-28)."""
    m = ops(pa, pb)
    return m.clip(pa, c.p_min, c.p_max), m.clip(pb, c.p_min, c.p_max)


def piston_force(c: ChamberParams, pa, pb):
    """f_p = Aa pa − Ab pb [N]: pa on the bore pushes the rod out, pb on the annulus pulls it in   (E-17)"""
    return c.Aa * pa - c.Ab * pb


def pressure_derivatives(c: ChamberParams, pa, pb, qa, qb, x, xdot):
    """ṗa, ṗb [Pa/s] of a cylinder at piston position x (E-16), held at the pressure limits. Give
    pressures already clipped."""
    return pressure_rates(c, pa, pb, qa, qb, *volumes(c, x), xdot)


def constant_volumes(c: ChamberParams):
    """Va0, Vb0 [m³]: the volumes of a motor's chambers, at every angle (E-54)."""
    return c.Va0, c.Vb0


def pressure_rates(c: ChamberParams, pa, pb, qa, qb, va, vb, xdot):
    """ṗa = β (Qa − Aa ẋ − QL)/Va, ṗb = β (Qb + Ab ẋ + QL)/Vb [Pa/s] at the chamber volumes va, vb,
    held at the pressure limits (E-16), (E-54). Give pressures already clipped."""
    ql = leakage_flow(c, pa, pb)
    dpa = c.beta * (qa - c.Aa * xdot - ql) / va
    dpb = c.beta * (qb + c.Ab * xdot + ql) / vb
    return stops.hold(pa, dpa, c.p_min, c.p_max), stops.hold(pb, dpb, c.p_min, c.p_max)


def hydraulic_stiffness(c: ChamberParams, x):
    """Hydraulic spring of the closed cylinder, k_h = β (Aa²/Va + Ab²/Vb) [N/m]."""
    va, vb = volumes(c, x)
    return c.beta * (c.Aa ** 2 / va + c.Ab ** 2 / vb)


def stored_energy(c: ChamberParams, pa, pb, x):
    """W_a + W_b [J], W = V β (exp(p/β) − 1 − p/β) ≈ V p²/(2β) (module docstring)."""
    va, vb = volumes(c, x)
    w = lambda v, p: v * c.beta * (np.expm1(p / c.beta) - p / c.beta)  # noqa: E731
    return w(va, np.asarray(pa, dtype=float)) + w(vb, np.asarray(pb, dtype=float))


def constant_volume_energy(c: ChamberParams, pa, pb):
    """W_a + W_b = (Va0 pa² + Vb0 pb²)/(2β) [J] of chambers of constant volume (E-54)."""
    pa, pb = np.asarray(pa, dtype=float), np.asarray(pb, dtype=float)
    return (c.Va0 * pa ** 2 + c.Vb0 * pb ** 2) / (2.0 * c.beta)
