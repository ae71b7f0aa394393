"""The contact force from the chamber pressures: with gravity removed (E-26), as in the paper, where
inertia and friction are ignored; or with the model's inertia, Coriolis and gravity and the
adapted piston friction removed as well (E-31), beyond the paper."""
from __future__ import annotations

import casadi as ca

from ..dynamics.cylinder import piston_force
from .actuator import friction_regressor


def contact_force_estimate_function(ctl) -> ca.Function:
    """(E-26) as a Function of (q, pa, pb), with the spec's Jacobian damping λ."""
    q = ca.MX.sym("q", ctl.n)
    ncyl = len(ctl.layout.cylinders)
    pa, pb = ca.MX.sym("pa", max(ncyl, 1)), ca.MX.sym("pb", max(ncyl, 1))
    f = contact_force_estimate(ctl, q, pa, pb, ctl.model.spec.control.jacobian_damping)
    return ca.Function(f"{ctl.model.name}_contact_force_estimate", [q, pa, pb], [f], ["q", "pa", "pb"], ["f"])


def contact_force_estimate(ctl, q, pa, pb, lam):
    """Gf = (J Jᵀ + λ² I)⁻¹ J (τ_act − τ_g(q)),  τ_act = J_x f_p per cylinder   (E-26)"""
    model = ctl.model
    tau_act, k = [], 0
    for j in model.joints:
        if j.name in ctl.links:
            _, Jx = ctl.cylinder_kinematics(j, q)
            h = j.actuator.hydraulics
            tau_act.append(Jx * piston_force(h.Aa, h.Ab, pa[k], pb[k]))                 # (E-11), (E-17)
            k += 1
        else:
            tau_act.append(ca.MX(0))
    tau_g = model.recursion.gravity_torques(q)
    J = ctl.task_jacobian(q)
    return ctl.task_solve(ca.mtimes(J, J.T) + lam ** 2 * ca.DM.eye(ctl.m), ca.mtimes(J, ca.vertcat(*tau_act) - tau_g))


def dynamic_force_estimate(ctl, q, dq, ddq, pa, pb, theta_f: dict, lam):
    """Jᵀ Gf = τ_act − τ̂_friction − (M q̈ + C q̇ + g), solved damped like (E-26)   (E-31)

    τ_act = J_x f_p and τ̂_friction = J_x Y_f(ẋ) θ̂_f per cylinder, with the measured ẋ = J_x q̇ and
    the controller's adapted friction coefficients; M q̈ + C q̇ + g is the VDC inverse dynamics at the
    nominal parameters, with q̈ a filtered difference of q̇."""
    model = ctl.model
    tau, k = [], 0
    for j in model.joints:
        if j.name in ctl.links:
            _, Jx = ctl.cylinder_kinematics(j, q)
            h = j.actuator.hydraulics
            friction = ca.mtimes(friction_regressor(Jx * dq[j.index]), theta_f[j.name])             # (E-19)
            tau.append(Jx * (piston_force(h.Aa, h.Ab, pa[k], pb[k]) - friction))                   # (E-11), (E-17)
            k += 1
        else:
            tau.append(ca.MX(0))
    tau_dyn = model.recursion.inverse_dynamics()(q, dq, ddq)
    J = ctl.task_jacobian(q)
    return ctl.task_solve(ca.mtimes(J, J.T) + lam ** 2 * ca.DM.eye(ctl.m), ca.mtimes(J, ca.vertcat(*tau) - tau_dyn))
