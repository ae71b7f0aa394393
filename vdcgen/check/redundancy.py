"""Redundancy resolution and the stability argument (issue 6; beyond the paper).

q̇_r = J_W⁺ χ̇_r + (I − J_W⁺ J) z,  J_W⁺ = W⁻¹Jᵀ(J W⁻¹ Jᵀ)⁻¹,  z = k_n W⁻¹ (q_0 − q).
Since J (I − J_W⁺ J) ≡ 0, the null-space term leaves J q̇_r = χ̇_r, so (P-31) and every
statement about the contact port (Theorem 1, Lemmas 5–6, Theorem 2) are unchanged.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from ..controller.impedance import AXES
from .report import CheckItem


def null_space_proof() -> dict:
    """Exact, for every size m×n at once (sympy matrix symbols): J J_W⁺ = I and J (I − J_W⁺ J) = 0,
    with J_W⁺ = W⁻¹Jᵀ(J W⁻¹ Jᵀ)⁻¹ wherever J W⁻¹ Jᵀ is invertible."""
    m, n = sp.symbols("m n", integer=True, positive=True)
    J, W = sp.MatrixSymbol("J", m, n), sp.MatrixSymbol("W", n, n)
    Jp = W.I * J.T * (J * W.I * J.T).I
    range_ok = sp.simplify((J * Jp).doit()) == sp.Identity(m)
    null_ok = sp.simplify(sp.expand(J * (sp.Identity(n) - Jp * J)).doit()) == sp.ZeroMatrix(m, n)
    return {"J_Jpinv_is_I": bool(range_ok), "J_times_projector_is_0": bool(null_ok)}


def redundancy_item(spec, model) -> CheckItem:
    m, n = len(spec.contact.axes), model.n_dof
    proof = null_space_proof()
    r = spec.control.redundancy
    lam = spec.control.jacobian_damping
    q0 = np.array(r.posture) if r else np.array([(j.lower + j.upper) / 2 if j.lower is not None else 0.0
                                                 for j in model.joints])
    J = model.jacobian(spec.contact.frame, q0)[[AXES.index(a) for a in spec.contact.axes]]   # rows of [v; ω]
    w = np.array(r.weights) if r else np.ones(n)
    s = np.linalg.svd(J / np.sqrt(w), compute_uv=False)
    damping_error = float(lam ** 2 / (s.min() ** 2 + lam ** 2))
    holds = proof["J_Jpinv_is_I"] and proof["J_times_projector_is_0"]
    return CheckItem(
        name="redundancy",
        statement=(f"{n} joints drive a {m}-D task: q̇_r = J_W⁺χ̇_r + (I − J_W⁺J)k_nW⁻¹(q_0 − q). "
                   "J(I − J_W⁺J) ≡ 0, so J q̇_r = χ̇_r and (P-31), Theorems 1–2 and Lemmas 5–6 are unchanged; "
                   "every object stays virtually stable for any q̇_r (Definition 6 holds for V_r − V whatever V_r). "
                   "The paper's argument gives no convergence of the posture q → q_0 in the null space."),
        derived="J·J_W⁺ = I and J·(I − J_W⁺J) = 0 (sympy matrix symbols: any m×n J, any invertible J W⁻¹ Jᵀ)",
        value_at_spec=(f"at the posture q_0: σ_min(J W^-1/2) = {s.min():.4g}; the damping λ = {lam:g} makes "
                       f"J q̇_r differ from χ̇_r by at most a factor {damping_error:.2e} of χ̇_r"),
        holds=holds, details={**proof, "sigma_min": float(s.min()), "damping_relative_error": damping_error,
                              "null_space_gain": r.null_space_gain if r else 0.0},
        required=True)
