"""Theorem 2: under Condition 1, p_G ≡ 0, so Object 2 is virtually stable (Definition 6)."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from vdcgen.controller import impedance as imp

from .gains import SpecGains
from .report import CheckItem, fmt_num


@lru_cache(maxsize=None)
def theorem_2_proof(axes: tuple[str, ...]) -> dict:
    n = len(axes)
    x = imp.task_symbols(n)
    D, K = imp.diagonal_symbols("d", n), imp.diagonal_symbols("k", n)
    Lf, Lx = imp.condition_1_symbolic(D, K)                          # (P-32), (P-33)
    blocks = [b.applyfunc(sp.simplify) for b in imp.lemma_5_blocks(D, K, Lf, Lx)]
    p_34 = sp.simplify(imp.p_G_lemma_5(D, K, Lf, Lx, x))
    p_def5 = sp.simplify(imp.p_G_from_definition_5(imp.selection_matrix(axes), D, K, Lf, Lx, x))
    margins = [(Lf - D.inv()).applyfunc(sp.simplify), (K * Lf - Lx).applyfunc(sp.simplify)]
    zero = sp.zeros(n, n)
    return {"blocks_zero": all(b == zero for b in blocks), "p_G_P34": str(p_34),
            "p_G_definition_5": str(p_def5), "p_G_zero": p_34 == 0 and p_def5 == 0,
            "meets_P35_P36_with_equality": all(m == zero for m in margins)}


def theorem_2_item(g: SpecGains) -> CheckItem:
    proof = theorem_2_proof(g.axes)
    holds = proof["blocks_zero"] and proof["p_G_zero"] and proof["meets_P35_P36_with_equality"]
    derived = ("Condition 1 (P-32), (P-33) into (P-34): D_dΛ_fD_d − D_d = K_dΛ_fK_d − Λ_χK_d = A1 = 0: "
               f"{proof['blocks_zero']}\n"
               f"  p_G by (P-34) = {proof['p_G_P34']}, p_G by Definition 5 = {proof['p_G_definition_5']}\n"
               f"  Λ_f − D_d⁻¹ = 0 and K_dΛ_f − Λ_χ = 0, so (P-35), (P-36) hold with equality: "
               f"{proof['meets_P35_P36_with_equality']}\n"
               "  ⇒ ∫₀ᵗp_G = 0 ≥ −γ_G (P-37); with Lemma 4, Object 2 is virtually stable (Definition 6)")
    largest = float(np.abs(g.Q).max())
    if g.meets_condition_1:
        value = f"Condition 1 holds at the spec: p_G ≡ 0 (largest |Q| entry {fmt_num(largest)})"
    else:
        value = ("Condition 1 does not hold at the spec: Theorem 2 does not apply; Object 2's virtual "
                 "stability rests on Lemma 6 or the passivity test")
    return CheckItem(
        "theorem_2",
        "Theorem 2: with Condition 1, Lemma 5 gives p_G ≡ 0, which meets (P-37) of Lemma 6; with "
        "Lemma 4, Object 2 is virtually stable in the sense of Definition 6",
        derived, value, bool(holds),
        {**proof, "condition_1_at_spec": g.meets_condition_1, "max_abs_Q_at_spec": largest})
