"""Lemma 6 (Appendix C): (P-35) and (P-36) give A1 ⪰ 0, p_G ≥ eᵀA1ė (P-46) and ∫p_G ≥ −γ_G (P-37)."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from vdcgen.controller import impedance as imp

from .gains import SpecGains, is_psd, min_eig, norm
from .passivity import direction_witness, split
from .report import CheckItem, fmt_matrix, fmt_num


@lru_cache(maxsize=None)
def lemma_6_proof(n: int) -> dict:
    """Write (P-35), (P-36) as Λ_f = D_d⁻¹ + diag(α), Λ_χ = K_dΛ_f − diag(β) with α, β ⪰ 0; then
    every entry of A1 and p_G − eᵀA1ė is a sum of non-negative terms (sympy decides the signs)."""
    x = imp.task_symbols(n)
    D, K = imp.diagonal_symbols("d", n), imp.diagonal_symbols("k", n)
    alpha = sp.diag(*sp.symbols(f"alpha_1:{n + 1}", nonnegative=True))
    beta = sp.diag(*sp.symbols(f"beta_1:{n + 1}", nonnegative=True))
    Lf = D.inv() + alpha                                  # (P-35)
    Lx = K * Lf - beta                                    # (P-36)
    A1 = imp.A1(D, K, Lf, Lx).applyfunc(sp.expand)
    A1_nonneg = all(A1[i, i].is_nonnegative for i in range(n)) and A1.is_diagonal()
    bound = sp.expand(imp.p_G_lemma_5(D, K, Lf, Lx, x) - (x.e.T * A1 * x.e_dot)[0, 0])   # (P-46)
    t = sp.Symbol("t", real=True)
    e_t = sp.Matrix([sp.Function(f"e_{i + 1}", real=True)(t) for i in range(n)])
    storage = (e_t.T * A1 * e_t)[0, 0] / 2                # ½eᵀA1e, integrated in (P-47)
    integral = sp.simplify(sp.diff(storage, t) - (e_t.T * A1 * e_t.diff(t))[0, 0]) == 0
    return {"A1": str([A1[i, i] for i in range(n)]), "A1_nonnegative": bool(A1_nonneg),
            "p_G_minus_eT_A1_edot": str(bound), "bound_nonnegative": bool(bound.is_nonnegative),
            "d/dt(½eᵀA1e) = eᵀA1ė": bool(integral)}


def _hypotheses(g: SpecGains) -> dict:
    pd = {k: bool(np.all(np.diag(M) > 0)) for k, M in
          (("D_d", g.D_d), ("K_d", g.K_d), ("Lambda_f", g.Lambda_f), ("Lambda_chi", g.Lambda_chi))}
    return {"diagonal": g.diagonal, "positive_definite": pd}


def lemma_6_item(g: SpecGains) -> CheckItem:
    proof = lemma_6_proof(g.n)
    D_inv = np.linalg.inv(g.D_d)
    margin_35 = g.Lambda_f - D_inv                                    # (P-35): ⪰ 0
    margin_36 = g.K_d @ g.Lambda_f - g.Lambda_chi                     # (P-36): ⪰ 0
    A1 = imp.A1(g.D_d, g.K_d, g.Lambda_f, g.Lambda_chi)
    conditions = {
        "(P-35)": {"statement": "(P-35) Λ_f ⪰ D_d⁻¹", "margin": margin_35, "min_eig": min_eig(margin_35),
                   "holds": is_psd(margin_35, norm(g.Lambda_f, D_inv))},
        "(P-36)": {"statement": "(P-36) Λ_χ ⪯ K_dΛ_f", "margin": margin_36, "min_eig": min_eig(margin_36),
                   "holds": is_psd(margin_36, norm(g.K_d @ g.Lambda_f, g.Lambda_chi))},
        "A1": {"statement": "A1 = 2D_dΛ_fK_d − Λ_χD_d − K_d ⪰ 0", "margin": A1, "min_eig": min_eig(A1),
                   "holds": is_psd(A1, norm(g.D_d @ g.Lambda_f @ g.K_d, g.Lambda_chi @ g.D_d, g.K_d))},
    }
    hyp = _hypotheses(g)
    pd_ok = all(hyp["positive_definite"].values())
    violated = [k for k, c in conditions.items() if not c["holds"]]
    if not pd_ok:
        violated.insert(0, "diagonal positive-definite Λ_f, Λ_χ, D_d, K_d")
    witnesses = _witnesses(g, A1, [k for k in ("(P-35)", "(P-36)") if k in violated])
    proof_ok = proof["A1_nonnegative"] and proof["bound_nonnegative"] and proof["d/dt(½eᵀA1e) = eᵀA1ė"]
    holds = bool(proof_ok and not violated and g.diagonal)     # not diagonal: does not apply
    derived = (f"Λ_f = D_d⁻¹ + diag(α), Λ_χ = K_dΛ_f − diag(β), α, β ⪰ 0 (that is (P-35), (P-36)):\n"
               f"  A1 = diag{proof['A1']} ⪰ 0: {proof['A1_nonnegative']}\n"
               f"  p_G − eᵀA1ė = {proof['p_G_minus_eT_A1_edot']} ≥ 0: {proof['bound_nonnegative']}\n"
               f"  d/dt(½eᵀA1e) = eᵀA1ė: {proof['d/dt(½eᵀA1e) = eᵀA1ė']}, so ∫₀ᵗp_G ≥ "
               f"−½e(0)ᵀA1e(0) = −γ_G (P-47)")
    parts = [f"{c['statement']}: {'holds' if c['holds'] else 'VIOLATED'} "
             f"(margin {fmt_matrix(c['margin'])})" for c in conditions.values()]
    value = "; ".join(parts)
    if violated:
        value = "violates " + ", ".join(violated) + ". " + value
        for w in witnesses.values():
            value += f". {w['summary']}"
    if not g.diagonal:
        value += ". The gains are not diagonal: Lemma 6 does not apply; the passivity test decides"
    return CheckItem(
        "lemma_6",
        "Lemma 6: for diagonal positive-definite gains, (P-35) Λ_f ⪰ D_d⁻¹ and (P-36) Λ_χ ⪯ K_dΛ_f give "
        "A1 = 2D_dΛ_fK_d − Λ_χD_d − K_d ⪰ 0, p_G ≥ eᵀA1ė (P-46) and ∫₀ᵗp_G ≥ −γ_G (P-37)",
        derived, value, holds,
        {"proof": proof, "hypotheses": hyp, "conditions": conditions, "violated": violated,
         "witnesses": witnesses},
        required=g.diagonal)


def _witnesses(g: SpecGains, A1: np.ndarray, violated: list[str]) -> dict:
    """For each violated condition, a state z = [e; ė] where p_G(z) < 0 = eᵀA1ė, so (P-46) fails,
    and a periodic error along the same direction for which ∫p_G → −∞, so (P-37) fails."""
    Q_ee, _, Q_vv = split(g.Q, g.n)
    out = {}
    for name in violated:
        block, is_rate = (Q_vv, True) if name == "(P-35)" else (Q_ee, False)
        lam, V = np.linalg.eigh(block)
        if lam[0] >= 0:
            continue
        u = V[:, 0] / V[np.argmax(np.abs(V[:, 0])), 0]
        e, e_dot = (np.zeros(g.n), u) if is_rate else (u, np.zeros(g.n))
        z = np.concatenate([e, e_dot])
        p_G, bound = float(z @ g.Q @ z), float(e @ A1 @ e_dot)
        trajectory = direction_witness(g.Q, g.n, u)
        out[name] = {"e": e, "e_dot": e_dot, "p_G": p_G, "eT_A1_edot": bound, "trajectory": trajectory,
                     "summary": f"{name}: at e = {_vec(e)}, ė = {_vec(e_dot)}, p_G = {fmt_num(p_G)} < "
                                f"eᵀA1ė = {fmt_num(bound)} (P-46 fails); with e(t) = sin(ωt)·{_vec(u)}, "
                                f"ω = {fmt_num(trajectory['omega'])}, {trajectory['explanation']}"}
    return out


def _vec(v) -> str:
    return "[" + ", ".join(fmt_num(a) for a in v) + "]"
