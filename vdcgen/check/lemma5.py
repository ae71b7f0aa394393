"""Lemma 5 (Appendix B): p_G from Definition 5 equals (P-34), term by term."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from vdcgen.controller import impedance as imp

from .gains import RTOL, SpecGains, norm
from .passivity import split
from .report import CheckItem, fmt_matrix

BLOCKS = ("ė-ė: D_dΛ_fD_d − D_d", "e-e: K_dΛ_fK_d − Λ_χK_d", "e-ė: 2D_dΛ_fK_d − Λ_χD_d − K_d")


@lru_cache(maxsize=None)
def lemma_5_proof(axes: tuple[str, ...]) -> dict:
    """Exact sympy proof for n×n diagonal symbolic D_d, K_d, Λ_f, Λ_χ and the spec's N_c."""
    n = len(axes)
    x = imp.task_symbols(n)
    N_c = imp.selection_matrix(axes)
    gains = (imp.diagonal_symbols("d", n), imp.diagonal_symbols("k", n),
             imp.diagonal_symbols("lambda_f", n), imp.diagonal_symbols("lambda_chi", n))
    p_G = imp.p_G_from_definition_5(N_c, *gains, x)
    only_errors = p_G.free_symbols.isdisjoint(set(x.chi) | set(x.chi_dot) | set(x.f) | set(x.f_d))
    Q_ee, B, Q_vv = imp.quadratic_form_blocks(p_G, x)
    vv, ee, ev = imp.lemma_5_blocks(*gains)
    block_diff = {BLOCKS[0]: (Q_vv - vv).applyfunc(sp.expand),
                  BLOCKS[1]: (Q_ee - ee).applyfunc(sp.expand),
                  BLOCKS[2]: (B - ev).applyfunc(sp.expand)}
    total_diff = sp.expand(p_G - imp.p_G_lemma_5(*gains, x))
    return {"N_c": str(N_c.T.tolist()) + "ᵀ", "NcT_Nc_is_identity": N_c.T * N_c == sp.eye(n),
            "p_G_definition_5": str(p_G), "only_errors": bool(only_errors),
            "block_differences": {k: str(v.tolist()) for k, v in block_diff.items()},
            "blocks_equal": all(v == sp.zeros(n, n) for v in block_diff.values()),
            "p_G_minus_P34": str(total_diff), "equal": total_diff == 0}


def lemma_5_item(g: SpecGains) -> CheckItem:
    proof = lemma_5_proof(g.axes)
    holds = (proof["NcT_Nc_is_identity"] and proof["only_errors"] and proof["blocks_equal"]
             and proof["equal"])
    derived = (f"N_c = {proof['N_c']}, N_cᵀN_c = I: {proof['NcT_Nc_is_identity']}\n"
               f"p_G = (GV_r − GV)ᵀ(GF_r − GF) with (P-14), (P-16), (P-19), (P-21), (P-31), then (P-30):\n"
               f"  p_G = {proof['p_G_definition_5']}\n"
               + "".join(f"  derived − (P-34), block {k}: {v}\n" for k, v in proof["block_differences"].items())
               + f"  p_G − (P-34) = {proof['p_G_minus_P34']}")
    Q_ee, B, Q_vv = split(g.Q, g.n)
    vv, ee, ev = imp.lemma_5_blocks(g.D_d, g.K_d, g.Lambda_f, g.Lambda_chi)
    scale = max(norm(g.Q, vv, ee, ev), 1.0)
    p34_at_spec = bool(np.allclose(Q_vv, 0.5 * (vv + vv.T), atol=RTOL * scale, rtol=0)
                       and np.allclose(Q_ee, 0.5 * (ee + ee.T), atol=RTOL * scale, rtol=0)
                       and np.allclose(B, ev, atol=RTOL * scale, rtol=0))
    value = (f"ė-ė block {fmt_matrix(Q_vv)}, e-e block {fmt_matrix(Q_ee)}, e-ė block {fmt_matrix(B)}"
             + ("" if p34_at_spec else
                " (derived from Definition 5; the spec's gains are not diagonal, so (P-34) does not apply)"))
    return CheckItem(
        "lemma_5",
        "Lemma 5: Definition 5 with (P-14), (P-16), (P-19), (P-21), (P-30), (P-31) gives (P-34): "
        "p_G = ėᵀ(D_dΛ_fD_d − D_d)ė + eᵀ(K_dΛ_fK_d − Λ_χK_d)e + eᵀ(2D_dΛ_fK_d − Λ_χD_d − K_d)ė "
        "for diagonal gains",
        derived, value, bool(holds),
        {**proof, "Q_at_spec": g.Q, "P34_matches_at_spec": p34_at_spec})
