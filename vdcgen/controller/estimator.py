"""The contact force from the chamber pressures, with gravity removed (E-26), as in the paper:
inertia and friction are ignored, which is this estimate's known limit."""
from __future__ import annotations

import casadi as ca

from ..dynamics.cylinder import piston_force


def contact_force_estimate_function(ctl) -> ca.Function:
    """Gf = (J Jᵀ + λ² I)⁻¹ J (τ_act − τ_g(q)),  τ_act = J_x f_p per cylinder   (E-26)"""
    model = ctl.model
    q = ca.MX.sym("q", ctl.n)
    ncyl = len(ctl.layout.cylinders)
    pa, pb = ca.MX.sym("pa", max(ncyl, 1)), ca.MX.sym("pb", max(ncyl, 1))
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
    lam = model.spec.control.jacobian_damping
    f = ctl.task_solve(ca.mtimes(J, J.T) + lam ** 2 * ca.DM.eye(ctl.m), ca.mtimes(J, ca.vertcat(*tau_act) - tau_g))
    return ca.Function(f"{model.name}_contact_force_estimate", [q, pa, pb], [f], ["q", "pa", "pb"], ["f"])
