"""Hydraulic cylinder actuator control (E-19)-(E-21), as CasADi SX. The linkage is
vdcgen.dynamics.cylinder.

Control, Zhu–Piedboeuf style as used with VDC:
    f_pr  = f_cr + Y_f θ̂_f                               friction compensation
    uf_r  = Y_d θ̂_d + k_x (ẋ_r − ẋ) + k_f (f_pr − f_p)   force loop
    u     = uf_r / (valve model with the adapted coefficients), guarded, saturated to ±1
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics.cylinder import Linkage, piston_force
from .adaptation import projection_update
from .fault import LEVER_SIN_MIN
from .filters import lowpass, lowpass_factor

FRICTION_SMOOTHING = 1e-3   # m/s: tanh(ẋ_r / FRICTION_SMOOTHING) stands in for sign(ẋ_r)
DP_MIN = 1e4                # Pa: ν(Δp) in the valve inversion never drops below sqrt(DP_MIN)
# Hz: first-order low-pass on the backward difference that gives ḟ_pr (the Y_d θ̂_d feedforward of
# (E-20)). It sits inside the contact-force loop (Gf → χ̇_r → f_pr → ḟ_pr → valve → Gf), whose limit
# cycle on the reference rig is at ≈ 12 Hz: a 30 Hz cutoff lags 22° there and tipped stiff contact
# (k = 1e6 N/m) into that limit cycle; 150 Hz (α = 0.06 at Ts = 3 ms) lags 5° and keeps only a light
# smoothing of the difference. f_pr carries no pressure noise directly (docs/simulation.md, Tuning).
DERIVATIVE_CUTOFF = 150.0


def friction_regressor(v):
    """Y_f(v) = [tanh(v/ε), v]: Coulomb (smoothed) and viscous friction, Y_f θ_f with θ_f = [Fc, Fv]   (E-19)"""
    return ca.horzcat(ca.tanh(v / FRICTION_SMOOTHING), v)


def lever_bound(k: Linkage) -> float:
    """|J_x| below this is a lever fault: |sin q| = LEVER_SIN_MIN at the longest triangle side."""
    if not k.revolute:
        return 0.0
    return k.L1 * k.L11 * LEVER_SIN_MIN / (k.L1 + k.L11)


def _nu(dp):
    """ν(Δp) = sqrt(Δp), guarded below by DP_MIN so the inversion never divides by zero."""
    return ca.sqrt(ca.fmax(dp, DP_MIN))


def theta_d_nominal(h) -> np.ndarray:
    """θ_d = [1/β, Aa, Ab, cl]."""
    return np.array([1.0 / h.beta, h.Aa, h.Ab, h.leakage])


def friction_bounds(h):
    f_max = 0.1 * h.Aa * h.p_supply
    return np.array([0.0, 0.0]), np.array([f_max, f_max / 0.1])


def theta_v_nominal(h) -> np.ndarray:
    """θ_v = [cp1, cn1, cp2, cn2], the valve's edge coefficients."""
    v = h.valve
    return np.array([v.cp1, v.cn1, v.cp2, v.cn2])


def actuator_control_function(name: str, h, ctrl, Ts: float) -> ca.Function:
    """One cylinder's control step. State: θ̂_f (2), θ̂_d (4), f_pr of the last step, filtered ḟ_pr,
    θ̂_v (4)."""
    th_f, th_d, th_v = ca.SX.sym("theta_f", 2), ca.SX.sym("theta_d", 4), ca.SX.sym("theta_v", 4)
    fpr_prev, dfpr_prev = ca.SX.sym("f_pr_prev"), ca.SX.sym("df_pr_prev")
    first = ca.SX.sym("first")      # 1 on the controller's first step: start the derivative at rest
    x, dx, dx_r, f_cr = ca.SX.sym("x"), ca.SX.sym("dx"), ca.SX.sym("dx_r"), ca.SX.sym("f_cr")
    pa, pb = ca.SX.sym("pa"), ca.SX.sym("pb")
    k_x, k_f = ca.SX.sym("k_x"), ca.SX.sym("k_f")      # runtime parameters (vdcgen.controller.params)
    Aa, Ab, l, Va0, Vb0 = h.Aa, h.Ab, h.stroke, h.Va0, h.Vb0
    # friction compensation, adapted with s_f = Y_fᵀ (ẋ_r − ẋ)
    Y_f = friction_regressor(dx_r)
    f_pr = f_cr + ca.mtimes(Y_f, th_f)
    f_lo, f_hi = friction_bounds(h)
    s_f = ca.mtimes(Y_f.T, dx_r - dx)
    th_f_next = projection_update(th_f, s_f, ctrl.rho_friction, Ts,
                                  ca.DM(f_lo), ca.DM(f_hi))
    # filtered derivative of f_pr
    alpha = lowpass_factor(DERIVATIVE_CUTOFF, Ts)
    dfpr = lowpass(dfpr_prev, (f_pr - ca.if_else(first > 0.5, f_pr, fpr_prev)) / Ts, alpha)     # (E-25)
    # force loop (E-20)
    f_p = piston_force(Aa, Ab, pa, pb)                                            # (E-17)
    ha, hb = Va0 / Aa + x, Vb0 / Ab + l - x
    Y_d = ca.horzcat(dfpr, dx / ha, dx / hb,
                     (pa - pb) * (Aa * Vb0 + Ab * Va0 + Aa * Ab * l) / ((Va0 + Aa * x) * (Vb0 + Ab * (l - x))))
    uf_r = ca.mtimes(Y_d, th_d) + k_x * (dx_r - dx) + k_f * (f_pr - f_p)
    d_nom = theta_d_nominal(h)
    s_d = ca.mtimes(Y_d.T, f_pr - f_p)
    th_d_next = projection_update(th_d, s_d, ctrl.rho_pressure, Ts,
                                  ca.DM(0.5 * d_nom), ca.DM(1.5 * d_nom + 1e-30))
    # valve-command inversion with the adapted coefficients θ̂_v, guarded and saturated:
    # Qa/ha − Qb/hb = u Y_v θ_v, with Y_v = [S(u)ν(pS−pa)/ha, S(−u)ν(pa−pR)/ha, S(−u)ν(pS−pb)/hb, S(u)ν(pb−pR)/hb]
    pos = uf_r >= 0
    Y_v = ca.horzcat(ca.if_else(pos, _nu(h.p_supply - pa) / ha, 0), ca.if_else(pos, 0, _nu(pa - h.p_return) / ha),
                     ca.if_else(pos, 0, _nu(h.p_supply - pb) / hb), ca.if_else(pos, _nu(pb - h.p_return) / hb, 0))
    den = ca.mtimes(Y_v, th_v)                        # > 0: ν ≥ sqrt(DP_MIN) and θ̂_v ≥ θ_v,nom / 2
    u_unsat = uf_r / den
    u = ca.fmin(ca.fmax(u_unsat, -1.0), 1.0)
    # θ̂_v adapted with −u Y_vᵀ (f_pr − f_p): a weaker valve than modelled leaves f_p behind f_pr
    v_nom = theta_v_nominal(h)
    s_v = -u * Y_v.T * (f_pr - f_p)
    th_v_next = projection_update(th_v, s_v, ctrl.rho_valve, Ts, ca.DM(0.5 * v_nom), ca.DM(1.5 * v_nom))
    # what the saturations and projections would hide: the step's fault monitor checks it is finite
    unclamped = ca.vertcat(u_unsat, s_f, s_d, s_v)
    return ca.Function(
        f"{name}_control",
        [th_f, th_d, fpr_prev, dfpr_prev, x, dx, dx_r, f_cr, pa, pb, first, th_v, k_x, k_f],
        [u, th_f_next, th_d_next, f_pr, dfpr, f_p, th_v_next, unclamped],
        ["theta_f", "theta_d", "f_pr_prev", "df_pr_prev", "x", "dx", "dx_r", "f_cr", "pa", "pb", "first", "theta_v",
         "k_x", "k_f"],
        ["u", "theta_f_next", "theta_d_next", "f_pr", "df_pr", "f_p", "theta_v_next", "unclamped"])
