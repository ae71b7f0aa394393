"""Theorem 1 (Appendix A) and Remark 5: which target impedance (P-31) realises."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from vdcgen.controller import impedance as imp

from .gains import RTOL, SpecGains, norm
from .report import CheckItem, fmt_matrix


def _diagonal_gains(n: int):
    return (imp.diagonal_symbols("d", n), imp.diagonal_symbols("k", n),
            imp.diagonal_symbols("lambda_f", n), imp.diagonal_symbols("lambda_chi", n))


@lru_cache(maxsize=None)
def theorem_1_proof(n: int) -> dict:
    """Substitute (P-30) into (P-31) for general n×n diagonal gains; the residual χ̇_r − χ̇ is
    R_v ė + R_e e, zero under Condition 1, and zero for all e, ė only under Condition 1."""
    x = imp.task_symbols(n)
    D, K, Lf, Lx = _diagonal_gains(n)
    residual = imp.theorem_1_residual(D, K, Lf, Lx, x)
    R_v, R_e = residual.jacobian(x.e_dot), residual.jacobian(x.e)
    linear = (residual - R_v * x.e_dot - R_e * x.e).applyfunc(sp.expand) == sp.zeros(n, 1)
    Lf1, Lx1 = imp.condition_1_symbolic(D, K)
    residual_1 = imp.theorem_1_residual(D, K, Lf1, Lx1, x).applyfunc(sp.simplify)
    unknowns = [Lf[i, i] for i in range(n)] + [Lx[i, i] for i in range(n)]
    solutions = sp.solve(list(R_v) + list(R_e), unknowns, dict=True)
    expected = {**{Lf[i, i]: Lf1[i, i] for i in range(n)}, **{Lx[i, i]: Lx1[i, i] for i in range(n)}}
    only_if = len(solutions) == 1 and all(sp.simplify(solutions[0][s] - v) == 0 for s, v in expected.items())
    return {"residual": str(list(residual)), "R_v": str(R_v), "R_e": str(R_e),
            "residual_condition_1": str(list(residual_1)),
            "zero_under_condition_1": residual_1 == sp.zeros(n, 1),
            "solutions": [{str(k): str(v) for k, v in s.items()} for s in solutions],
            "linear_in_errors": bool(linear), "only_if": bool(only_if)}


def _residual_at_spec(g: SpecGains) -> tuple[np.ndarray, np.ndarray]:
    """(R_v, R_e) at the spec's gains, from the same derivation."""
    x = imp.task_symbols(g.n)
    num = [sp.Matrix(M) for M in (g.D_d, g.K_d, g.Lambda_f, g.Lambda_chi)]
    r = imp.theorem_1_residual(*num, x)
    return (np.array(r.jacobian(x.e_dot), dtype=float), np.array(r.jacobian(x.e), dtype=float))


def theorem_1_item(g: SpecGains) -> CheckItem:
    proof = theorem_1_proof(g.n)
    holds = proof["zero_under_condition_1"] and proof["only_if"] and proof["linear_in_errors"]
    derived = (f"(P-30) into (P-31), diagonal D_d, K_d, Λ_f, Λ_χ (n = {g.n}):\n"
               f"  χ̇_r − χ̇ = (I − Λ_f D_d) ė + (Λ_χ − Λ_f K_d) e = {proof['residual']}\n"
               f"  with Condition 1, (P-32) and (P-33): χ̇_r − χ̇ = {proof['residual_condition_1']}\n"
               f"  χ̇_r − χ̇ ≡ 0 for all e, ė  ⇔  R_v = R_e = 0  ⇔  "
               + "; ".join(", ".join(f"{k} = {v}" for k, v in sorted(s.items())) for s in proof["solutions"])
               + f"  (unique, equal to Condition 1: {proof['only_if']})")
    R_v, R_e = _residual_at_spec(g)
    zero = bool(np.abs(R_v).max() <= RTOL and np.abs(R_e).max() <= RTOL * norm(g.Lambda_chi))
    value = ("χ̇_r − χ̇ = 0 for all e, ė: the gains meet Condition 1" if zero else
             f"χ̇_r − χ̇ = R_v ė + R_e e ≠ 0 with R_v = I − Λ_f D_d = {fmt_matrix(R_v)}, "
             f"R_e = Λ_χ − Λ_f K_d = {fmt_matrix(R_e)}: (P-31) is not (P-30) with the spec's D_d, K_d")
    return CheckItem(
        "theorem_1",
        "Theorem 1: the control law (P-31) equals the target impedance (P-30) if and only if "
        "Λ_f = D_d⁻¹ (P-32) and Λ_χ = K_d D_d⁻¹ (P-33) (Condition 1)",
        derived, value, bool(holds),
        {**proof, "R_v_at_spec": R_v, "R_e_at_spec": R_e, "residual_zero_at_spec": zero})


@lru_cache(maxsize=None)
def remark_5_proof(n: int) -> dict:
    """Solve χ̇_r = χ̇ in (P-31) for Gf_d − Gf (second half of (44))."""
    x = imp.task_symbols(n)
    _, _, Lf, Lx = _diagonal_gains(n)
    solution = sp.solve(list(imp.required_velocity_of(Lf, Lx, x) - x.chi_dot), list(x.f), dict=True)
    force_error = imp.in_errors(x.f_d - x.f.xreplace(solution[0]), x).applyfunc(sp.expand)
    claimed = (-Lf.inv() * x.e_dot - Lf.inv() * Lx * x.e).applyfunc(sp.expand)
    return {"force_error": str(list(force_error)),
            "equals_remark_5": len(solution) == 1 and (force_error - claimed).applyfunc(sp.simplify) == sp.zeros(n, 1)}


def target_impedance_item(g: SpecGains) -> CheckItem:
    proof = remark_5_proof(g.n)
    D, K = imp.realised_impedance(g.Lambda_f, g.Lambda_chi)
    same = bool(np.allclose(D, g.D_d, rtol=RTOL, atol=RTOL * norm(g.D_d))
                and np.allclose(K, g.K_d, rtol=RTOL, atol=RTOL * norm(g.K_d)))
    value = (f"realised D = Λ_f⁻¹ = {fmt_matrix(D)}, K = Λ_f⁻¹Λ_χ = {fmt_matrix(K)}"
             + (": the spec's target impedance" if same else
                f"; the spec asks for D_d = {fmt_matrix(g.D_d)}, K_d = {fmt_matrix(g.K_d)}"))
    return CheckItem(
        "target_impedance",
        "Remark 5: with χ̇_r = χ̇, (P-31) realises Gf_d − Gf = −Λ_f⁻¹ė − Λ_f⁻¹Λ_χ e, i.e. D = Λ_f⁻¹, "
        "K = Λ_f⁻¹Λ_χ; this is the spec's (P-30) exactly when Condition 1 holds",
        f"χ̇_r = χ̇ in (P-31) ⇒ Gf_d − Gf = {proof['force_error']} (= −Λ_f⁻¹ė − Λ_f⁻¹Λ_χe: "
        f"{proof['equals_remark_5']})",
        value, bool(proof["equals_remark_5"] and same),
        {"D_realised": D, "K_realised": K, "D_d": g.D_d, "K_d": g.K_d, "matches_spec": same, **proof},
        required=False)
