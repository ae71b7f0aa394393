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


def _cylinder_torques(ctl, q, pa, pb, friction=None):
    """τ_act = J_x (f_p − f̂_friction) per joint (0 without a cylinder)   (E-11), (E-17)
    friction: joint name → the friction force to remove (None: none)."""
    tau, k = [], 0
    for j in ctl.model.joints:
        if j.name in ctl.links:
            _, Jx = ctl.cylinder_kinematics(j, q)
            h = j.actuator.hydraulics
            f = piston_force(h.Aa, h.Ab, pa[k], pb[k])
            tau.append(Jx * (f - friction[j.name](Jx) if friction else f))
            k += 1
        else:
            tau.append(ca.MX(0))
    return ca.vertcat(*tau)


def _damped_task_force(ctl, q, tau, lam):
    """Gf from Jᵀ Gf = τ, solved damped: (J Jᵀ + λ² I)⁻¹ J τ"""
    J = ctl.task_jacobian(q)
    return ctl.task_solve(ca.mtimes(J, J.T) + lam ** 2 * ca.DM.eye(ctl.m), ca.mtimes(J, tau))


def contact_force_estimate(ctl, q, pa, pb, lam):
    """Gf = (J Jᵀ + λ² I)⁻¹ J (τ_act − τ_g(q)),  τ_act = J_x f_p per cylinder   (E-26)"""
    return _damped_task_force(ctl, q, _cylinder_torques(ctl, q, pa, pb) - ctl.model.recursion.gravity_torques(q), lam)


def dynamic_force_estimate(ctl, q, dq, ddq, pa, pb, theta_f: dict, lam):
    """Jᵀ Gf = τ_act − τ̂_friction − (M q̈ + C q̇ + g), solved damped like (E-26)   (E-31)

    τ_act = J_x f_p and τ̂_friction = J_x Y_f(ẋ) θ̂_f per cylinder, with the measured ẋ = J_x q̇ and
    the controller's adapted friction coefficients; M q̈ + C q̇ + g is the VDC inverse dynamics at the
    nominal parameters, with q̈ a filtered difference of q̇."""
    friction = {j.name: (lambda Jx, j=j: ca.mtimes(friction_regressor(Jx * dq[j.index]), theta_f[j.name]))  # (E-19)
                for j in ctl.model.joints if j.name in ctl.links}
    tau_dyn = ctl.model.recursion.inverse_dynamics()(q, dq, ddq)
    return _damped_task_force(ctl, q, _cylinder_torques(ctl, q, pa, pb, friction) - tau_dyn, lam)
