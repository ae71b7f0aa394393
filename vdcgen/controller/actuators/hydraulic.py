"""The valve-controlled hydraulic actuator's control (E-19)-(E-21), as CasADi SX, shared by the
kinds that have one (vdcgen.controller.actuators.hydraulic_cylinder, .hydraulic_motor). It works in
the actuator's own coordinate x (a piston's stroke [m], a motor shaft's angle [rad]) and effort
f (N, N m), with the chamber volumes V_a(x), V_b(x) of the kind:

Control, Zhu–Piedboeuf style as used with VDC:
    f_pr  = f_cr + Y_f θ̂_f                               friction compensation
    uf_r  = Y_d θ̂_d + k_x (ẋ_r − ẋ) + k_f (f_pr − f_p)   force loop
    u     = uf_r / (valve model with the adapted coefficients), guarded, saturated to ±1
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ...dynamics.cylinder import piston_force
from ...spec.schema import ActuatorControl
from ..adaptation import projection_update
from ..filters import lowpass, lowpass_factor

DP_MIN = 1e4                # Pa: ν(Δp) in the valve inversion never drops below sqrt(DP_MIN)
# the ḟ_pr filter's cutoff is the spec's actuator key control.force_rate_cutoff (its default, and why:
# vdcgen.spec.schema.ActuatorControl), a runtime parameter like k_x and k_f


def friction_regressor(v, smoothing: float):
    """Y_f(v) = [tanh(v/ε), v]: Coulomb (smoothed, ε = the spec's control.friction_smoothing) and
    viscous friction, Y_f θ_f with θ_f = [Fc, Fv]   (E-19)"""
    return ca.horzcat(ca.tanh(v / smoothing), v)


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


STATE_BLOCKS = (("theta_f", 2), ("theta_d", 4), ("f_pr_prev", 1), ("df_pr_filtered", 1), ("theta_v", 4))
CLAMPED = ("theta_f", "theta_d", "theta_v")       # held in bounds by the projection (E-5)
BRIDGING = ("f_pr_prev", "df_pr_filtered")        # a difference and its filter: re-initialised on a fault
GAINS = ActuatorControl.RUNTIME_GAINS             # runtime parameters (vdcgen.controller.params), ≥ 0


def initial_state(a) -> dict:
    """θ̂_f at the spec's nominal friction, θ̂_d, θ̂_v at the nominal hydraulics."""
    return {"theta_f": [a.control.friction_coulomb, a.control.friction_viscous],
            "theta_d": theta_d_nominal(a.hydraulics), "theta_v": theta_v_nominal(a.hydraulics)}


def gain_defaults(a) -> dict:
    return {"k_x": a.control.k_x, "k_f": a.control.k_f, "force_rate_cutoff": a.control.force_rate_cutoff}


def adaptation_gains(a) -> dict:
    """The update gains of (E-19)-(E-21), for the projection's check (P-4)."""
    c = a.control
    return {"rho_friction": c.rho_friction, "rho_pressure": c.rho_pressure, "rho_valve": c.rho_valve}


def actuator_control_function(name: str, h, ctrl, Ts: float, volumes) -> ca.Function:
    """One hydraulic actuator's control step, its chambers' volumes (V_a, V_b) = volumes(x).
    State: θ̂_f (2), θ̂_d (4), f_pr of the last step, filtered ḟ_pr, θ̂_v (4)."""
    th_f, th_d, th_v = ca.SX.sym("theta_f", 2), ca.SX.sym("theta_d", 4), ca.SX.sym("theta_v", 4)
    fpr_prev, dfpr_prev = ca.SX.sym("f_pr_prev"), ca.SX.sym("df_pr_prev")
    first = ca.SX.sym("first")      # 1 on the controller's first step: start the derivative at rest
    x, dx, dx_r, f_cr = ca.SX.sym("x"), ca.SX.sym("dx"), ca.SX.sym("dx_r"), ca.SX.sym("f_cr")
    pa, pb = ca.SX.sym("pa"), ca.SX.sym("pb")
    k_x, k_f = ca.SX.sym("k_x"), ca.SX.sym("k_f")      # runtime parameters (vdcgen.controller.params)
    f_rate = ca.SX.sym("force_rate_cutoff")             # Hz, a runtime parameter too
    Aa, Ab = h.Aa, h.Ab
    # friction compensation, adapted with s_f = Y_fᵀ (ẋ_r − ẋ)
    Y_f = friction_regressor(dx_r, ctrl.friction_smoothing)
    f_pr = f_cr + ca.mtimes(Y_f, th_f)
    f_lo, f_hi = friction_bounds(h)
    s_f = ca.mtimes(Y_f.T, dx_r - dx)
    th_f_next = projection_update(th_f, s_f, ctrl.rho_friction, Ts,
                                  ca.DM(f_lo), ca.DM(f_hi))
    # filtered derivative of f_pr
    alpha = lowpass_factor(f_rate, Ts)
    dfpr = lowpass(dfpr_prev, (f_pr - ca.if_else(first > 0.5, f_pr, fpr_prev)) / Ts, alpha)     # (E-25)
    # force loop (E-20)
    f_p = piston_force(Aa, Ab, pa, pb)                                            # (E-17)
    Va, Vb = volumes(x)
    ha, hb = Va / Aa, Vb / Ab                       # the chambers' heights: ḟ_p/β = Q_a/h_a + Q_b/h_b − ...
    Y_d = ca.horzcat(dfpr, dx / ha, dx / hb, (pa - pb) * (1.0 / ha + 1.0 / hb))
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
        [th_f, th_d, fpr_prev, dfpr_prev, x, dx, dx_r, f_cr, pa, pb, first, th_v, k_x, k_f, f_rate],
        [u, th_f_next, th_d_next, f_pr, dfpr, f_p, th_v_next, unclamped],
        ["theta_f", "theta_d", "f_pr_prev", "df_pr_prev", "x", "dx", "dx_r", "f_cr", "pa", "pb", "first", "theta_v",
         "k_x", "k_f", "force_rate_cutoff"],
        ["u", "theta_f_next", "theta_d_next", "f_pr", "df_pr", "f_p", "theta_v_next", "unclamped"])


# ------------------------------------------------------------------ the kinds' shared protocol entries
def command_limit(a) -> float:
    return 1.0


def command_unit(a, j) -> str:
    return "valve command [-1, 1]"


def slew(a, Ts) -> float:
    """2π f_spool: a command faster than the spool's bandwidth only excites it (E-45)."""
    return 2.0 * np.pi * a.hydraulics.valve.spool_frequency


def slew_floor(a) -> float:
    """Full scale per second: a slower limit would hold a valve where it is while the law asks for
    the opposite."""
    return 1.0


def pressure_bounds(a):
    """(p_lo, p_hi, p_rate) of its chambers   (E-40), (E-42)"""
    from ..plausibility import PRESSURE_OFFSET, pressure_rate_bound
    h = a.hydraulics
    return -PRESSURE_OFFSET * h.p_max, (1 + PRESSURE_OFFSET) * h.p_max, pressure_rate_bound(h)


def control(c, volumes):
    """f_cr = τ_r / J_x (E-11), then (E-19)-(E-21) at x, ẋ = J_x q̇, ẋ_r = J_x q̇_r; the VPF
    (ẋ_r − ẋ)(f_pr − f_p) of the actuator."""
    from .protocol import LawOutput
    a = c.j.actuator
    xp, Jx = c.x
    f_cr = c.tau_r / Jx                                                                         # (E-11)
    dx, dx_r = Jx * c.dq, Jx * c.dq_r                                                           # (E-11)
    fn = actuator_control_function(f"{c.name}_{a.name}", a.hydraulics, a.control, c.Ts, volumes)
    st = c.state
    u, thf, thd, fpr, dfpr, f_p, thv, raw = fn(
        st["theta_f"], st["theta_d"], st["f_pr_prev"], st["df_pr_filtered"], xp, dx, dx_r, f_cr, c.pa, c.pb,
        c.first, st["theta_v"], c.gains["k_x"], c.gains["k_f"], c.gains["force_rate_cutoff"])
    nxt = {"theta_f": thf, "theta_d": thd, "f_pr_prev": fpr, "df_pr_filtered": dfpr, "theta_v": thv}
    return LawOutput(u, nxt, f_cr, fpr, (dx_r - dx) * (fpr - f_p), [raw])


def effort(a, J_x, dq, pa, pb, theta_f=None):
    """τ = J_x (f_p − Y_f(ẋ) θ̂_f), ẋ = J_x q̇: the joint effort from the chamber pressures, the
    adapted friction removed when θ̂_f is given   (E-11), (E-17), (E-19)"""
    h = a.hydraulics
    f = piston_force(h.Aa, h.Ab, pa, pb)                                                        # (E-17)
    if theta_f is not None:
        f = f - ca.mtimes(friction_regressor(J_x * dq, a.control.friction_smoothing), theta_f)                                 # (E-19)
    return J_x * f
