"""Piston friction (E-18): the smooth Stribeck/Tustin law (default) and an optional LuGre model.

Stribeck/Tustin, regularised at zero velocity (so an ODE integrator never meets a jump):

    g(v)  = Fc + (Fs − Fc) exp(−(v/vs)²)              Stribeck curve: Fs at rest → Fc at speed
    F(v)  = g(v) tanh(v/v_eps) + Fv v                 friction force, opposing the motion   (E-18)

F is odd, F(0) = 0, its slope at 0 is Fs/v_eps + Fv, and for |v| ≫ vs it is Fc sign(v) + Fv v.
The defaults are the reference rig's Coulomb 1.5 kN and viscous 5 kN·s/m, with a Stribeck peak
(breakaway) of 2.0 kN at vs = 0.01 m/s and v_eps = 1 mm/s. Smaller v_eps sticks better but is
stiffer (slope Fs/v_eps = 2e6 N·s/m by default).

The piston pushes on the load with f_p − F(ẋ).

LuGre (optional, one extra state z per cylinder, the bristle deflection [m]):

    ż = v − σ0 |v| z / g(v),        F = σ0 z + σ1 ż + Fv v

At constant v the steady state is z = g(v) sign(v)/σ0, so F → g(v) sign(v) + Fv v, the same
curve as the Tustin law away from v = 0.

Written once over `vdcgen.mathops`: numpy for the Python plant, CasADi SX for the compiled plant.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..mathops import ops


@dataclass(frozen=True)
class PlantFriction:
    coulomb: float = 1500.0            # Fc [N]
    viscous: float = 5000.0            # Fv [N·s/m]
    static: float = 2000.0             # Fs, Stribeck peak / breakaway force [N]
    stribeck_velocity: float = 0.01    # vs [m/s]
    smoothing_velocity: float = 1e-3   # v_eps of the tanh [m/s]


@dataclass(frozen=True)
class LuGreFriction:
    coulomb: float = 1500.0
    viscous: float = 5000.0
    static: float = 2000.0
    stribeck_velocity: float = 0.01
    sigma0: float = 1.0e7              # bristle stiffness [N/m]
    sigma1: float = 3.0e4              # bristle damping [N·s/m]


def stribeck_curve(f, v):
    """g(v) = Fc + (Fs − Fc) exp(−(v/vs)²) [N]   (E-18)"""
    m = ops(v)
    v = m.asarray(v)
    return f.coulomb + (f.static - f.coulomb) * m.exp(-(v / f.stribeck_velocity) ** 2)


def friction_force(f: PlantFriction, v):
    """Tustin friction F(v) = g(v) tanh(v/v_eps) + Fv v [N] of piston velocity v [m/s]   (E-18)"""
    m = ops(v)
    v = m.asarray(v)
    return stribeck_curve(f, v) * m.tanh(v / f.smoothing_velocity) + f.viscous * v


def lugre_state_derivative(f: LuGreFriction, z, v):
    """ż = v − σ0 |v| z / g(v), the LuGre bristle state (E-18)."""
    m = ops(z, v)
    v = m.asarray(v)
    return v - f.sigma0 * m.fabs(v) * z / stribeck_curve(f, v)


def lugre_force(f: LuGreFriction, z, v):
    """LuGre friction F = σ0 z + σ1 ż + Fv v [N]   (E-18)"""
    v = ops(z, v).asarray(v)
    return f.sigma0 * z + f.sigma1 * lugre_state_derivative(f, z, v) + f.viscous * v
