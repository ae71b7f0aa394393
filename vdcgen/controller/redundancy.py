"""Required joint rates from the required Cartesian velocity: a weighted, damped inverse of the task
Jacobian with a null-space posture term (E-23). Beyond the paper, which inverts J of a 2-DOF arm."""
from __future__ import annotations

import casadi as ca
import numpy as np


def task_solve_function(name: str, m: int) -> ca.Function:
    """y = A⁻¹ v for the m×m task-space matrices, as straight-line SX (no generic QR in the step)."""
    A, v = ca.SX.sym("A", m, m), ca.SX.sym("v", m)
    return ca.Function(f"{name}_task_solve", [A, v], [ca.solve(A, v)], ["A", "v"], ["y"])


def damped_inverse(solve: ca.Function, J, v, weights, damping: float):
    """J_W⁺ v with J_W⁺ = W⁻¹ Jᵀ (J W⁻¹ Jᵀ + λ² I)⁻¹   (E-23)"""
    m = J.shape[0]
    JW = ca.mtimes(ca.DM(np.diag(1.0 / np.asarray(weights, float))), J.T)
    return ca.mtimes(JW, solve(ca.mtimes(J, JW) + damping ** 2 * ca.DM.eye(m), v))


def required_joint_velocity(solve, J, dchi_r, q, weights, damping: float, redundancy=None):
    """q̇_r = J_W⁺ χ̇_r + (I − J_W⁺ J) k_n W⁻¹ (q_0 − q): the posture term moves only what J
    does not see   (E-23)"""
    dq_r = damped_inverse(solve, J, dchi_r, weights, damping)
    if redundancy is None or redundancy.null_space_gain == 0.0:
        return dq_r
    z = redundancy.null_space_gain * ca.mtimes(ca.DM(np.diag(1.0 / np.asarray(weights, float))),
                                               ca.DM(redundancy.posture) - q)
    return dq_r + z - damped_inverse(solve, J, ca.mtimes(J, z), weights, damping)
