"""The contact force from the chamber pressures: with gravity removed (E-26), as in the paper, where
inertia and friction are ignored; or with the model's inertia, Coriolis and gravity and the
adapted friction removed as well (E-31), beyond the paper; or, under a valve dither, with the
friction read from the dither's response (E-63, vdcgen.controller.dither). Each actuator's
measured effort is its kind's (vdcgen.controller.actuators: joint_effort)."""
from __future__ import annotations

import casadi as ca

from . import actuators as kinds
from .dither import in_phase_slope, period_mean


def contact_force_estimate_function(ctl) -> ca.Function:
    """(E-26) as a Function of (q, pa, pb), with the spec's Jacobian damping λ."""
    q = ca.MX.sym("q", ctl.n)
    npr = len(ctl.pressured)
    pa, pb = ca.MX.sym("pa", max(npr, 1)), ca.MX.sym("pb", max(npr, 1))
    f = contact_force_estimate(ctl, q, pa, pb, ctl.model.spec.control.jacobian_damping)
    return ca.Function(f"{ctl.model.name}_contact_force_estimate", [q, pa, pb], [f], ["q", "pa", "pb"], ["f"])


def _actuator_torques(ctl, q, pa, pb, dq=None, theta_f=None):
    """τ_act per joint: what each actuator's sensors measure, J_x (f_p − Y_f(ẋ) θ̂_f) of a hydraulic
    one (the friction only with θ̂_f)   (E-11), (E-17), (E-19)"""
    tau = []
    for j in ctl.model.joints:
        if j.name in ctl.pressured:
            k = ctl.pressured.index(j.name)
            th = theta_f[j.name] if theta_f else None
            tau.append(kinds.of(j).joint_effort(j.actuator, j, q[j.index], None if dq is None else dq[j.index],
                                                pa[k], pb[k], th))
        else:
            tau.append(ca.MX(0))
    return ca.vertcat(*tau)


def _damped_task_force(ctl, q, tau, lam):
    """Gf from Jᵀ Gf = τ, solved damped: (J Jᵀ + λ² I)⁻¹ J τ"""
    J = ctl.task_jacobian(q)
    return ctl.task_solve(ca.mtimes(J, J.T) + lam ** 2 * ca.DM.eye(ctl.m), ca.mtimes(J, tau))


def contact_force_estimate(ctl, q, pa, pb, lam):
    """Gf = (J Jᵀ + λ² I)⁻¹ J (τ_act − τ_g(q)),  τ_act = J_x f_p per hydraulic actuator   (E-26)"""
    return _damped_task_force(ctl, q, _actuator_torques(ctl, q, pa, pb) - ctl.model.recursion.gravity_torques(q), lam)


def dynamic_force_estimates(ctl, q, dq, ddq, pa, pb, theta_f: dict, lam):
    """Jᵀ Gf = τ_act − τ̂_friction − (M q̈ + C q̇ + g), solved damped like (E-26)   (E-31)
    and the same without τ̂_friction (the `bare` estimate of (E-63)), from one evaluation of the
    inverse dynamics (an output the step does not use is not in its graph).

    τ_act = J_x f_p and τ̂_friction = J_x Y_f(ẋ) θ̂_f per hydraulic actuator, with the measured
    ẋ = J_x q̇ and the controller's adapted friction coefficients; M q̈ + C q̇ + g is the VDC
    inverse dynamics at the nominal parameters, with q̈ a filtered difference of q̇."""
    tau_dyn = ctl.model.recursion.inverse_dynamics()(q, dq, ddq)
    return tuple(_damped_task_force(ctl, q, _actuator_torques(ctl, q, pa, pb, dq, th) - tau_dyn, lam)
                 for th in (theta_f, None))


CREEP_SHARE = 0.75     # the middle of the describing-function bracket [1/2, 1] of (E-63)


def friction_force_estimate(ctl, bare, v, v_mean, sliding, axis: int):
    """Gf of (E-63) from one period (N samples, newest first) of the estimates of (E-31) without
    friction (`bare`, m each) and of the tool's rates (`v` = J q̇ per sample, m each, J at the newest q;
    `v_mean` their period mean), and (E-31) itself (`sliding`):

    creep    (the dither swings the tool through rest: |mean χ̇| < A_n on every axis, and D_n > 0)
             Gf = mean(bare) − ¾ D_n mean(χ̇_n) e_n       D_n, A_n the dither's slope and speed along n
    else     Gf = (E-31), the adapted friction removed"""
    D, A = in_phase_slope([b[axis] for b in bare], [w[axis] for w in v])
    creeping = ca.logic_and(ca.mmax(ca.fabs(v_mean)) < A, D > 0)
    e = ca.DM([1.0 if i == axis else 0.0 for i in range(ctl.m)])
    return ca.if_else(creeping, period_mean(bare) - CREEP_SHARE * D * v_mean[axis] * e, sliding)
