"""Rotational task axes (E-35): what the paper's proofs need of the orientation error, proved in sympy.

On a rotational axis the step's error is e_ω = log(R_d Rᵀ) and its rate ė_ω = ω_d − ω (base
axes). Theorem 1, Lemma 5 and Theorem 2 are identities in (e, ė): they hold as proved for the
spec's n axes, whatever e and ė stand for. Lemma 6 integrates p_G ≥ eᵀA1ė into (P-47) with
d/dt(½eᵀA1e) = eᵀA1ė, which needs ė to be the rate of e. For the logarithm it is not: with the
spatial velocity ω_e = ω_d − R_e ω of R_e = R_d Rᵀ,

    d/dt e_ω = J_l⁻¹(e_ω) (ω_d − R_e ω),   J_l⁻¹(e) = I − ½ e× + (1/θ² − (1 + cos θ)/(2θ sin θ)) e×²

but eᵀ J_l⁻¹(e) = eᵀ and R_eᵀ e = e (e is R_e's axis), so

    d/dt (½ ‖e_ω‖²) = e_ωᵀ (ω_d − ω)        exactly                                    (E-35)

and (P-47) holds unchanged on the rotational axes when A1's rotational block is a multiple of
the identity (Condition 1 makes it 0); for another diagonal block, to first order in e_ω.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from vdcgen.controller import impedance as imp

from .gains import SpecGains
from .report import CheckItem, fmt_matrix


def _hat(e):
    return sp.Matrix([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])


@lru_cache(maxsize=None)
def orientation_proof() -> dict:
    """eᵀ J_l⁻¹(e) = eᵀ and exp(−e×) e = e for every e with θ = ‖e‖ ∈ (0, π), in sympy."""
    e = sp.Matrix(sp.symbols("e_1:4", real=True))
    t = sp.Symbol("theta", positive=True)
    E = _hat(e)
    c = 1 / t ** 2 - (1 + sp.cos(t)) / (2 * t * sp.sin(t))
    J_inv = sp.eye(3) - E / 2 + c * E * E
    rule = {t: sp.sqrt(e.dot(e))}
    left = (e.T * J_inv - e.T).applyfunc(lambda x: sp.simplify(sp.expand(x)))
    R_inv = sp.eye(3) - sp.sin(t) / t * E + (1 - sp.cos(t)) / t ** 2 * E * E      # exp(−e×), Rodrigues
    axis = (R_inv * e - e).applyfunc(lambda x: sp.simplify(sp.expand(x)))
    return {"eT_Jl_inv_minus_eT": str(list(left.xreplace(rule))), "eT_Jl_inv_is_eT": left == sp.zeros(1, 3),
            "exp_minus_e_e_minus_e": str(list(axis)), "axis_fixed": axis == sp.zeros(3, 1)}


def _rotational_block(g: SpecGains):
    rot = [k for k, a in enumerate(g.axes) if a in imp.ROTATIONAL]
    A1 = imp.A1(g.D_d, g.K_d, g.Lambda_f, g.Lambda_chi)
    return rot, A1[np.ix_(rot, rot)]


def orientation_item(g: SpecGains) -> CheckItem:
    proof = orientation_proof()
    rot, block = _rotational_block(g)
    scale = max(float(np.abs(block).max()), 1.0)
    isotropic = bool(np.allclose(block, np.mean(np.diag(block)) * np.eye(len(rot)), atol=1e-9 * scale, rtol=0))
    # (P-47) needs d/dt(½ eᵀA1e) = eᵀA1ė, proved only for A1_ωω = a I: otherwise not proved, so not held
    holds = bool(proof["eT_Jl_inv_is_eT"] and proof["axis_fixed"]) and isotropic
    derived = ("e = log(R_d Rᵀ), R_e = exp(e×) = R_d Rᵀ, ω_e = ω_d − R_e ω, de/dt = J_l⁻¹(e) ω_e:\n"
               f"  eᵀJ_l⁻¹(e) − eᵀ = {proof['eT_Jl_inv_minus_eT']}  (= 0: {proof['eT_Jl_inv_is_eT']})\n"
               f"  exp(−e×) e − e = {proof['exp_minus_e_e_minus_e']}  (= 0: {proof['axis_fixed']})\n"
               "  ⇒ d/dt(½‖e‖²) = eᵀJ_l⁻¹(e)(ω_d − R_e ω) = eᵀω_d − (R_eᵀe)ᵀω = eᵀ(ω_d − ω)   (E-35)\n"
               "  Theorem 1, Lemma 5, Theorem 2: identities in (e, ė), proved above for these axes; "
               "(P-47) of Lemma 6 on the rotational axes: exact for A1_ωω = a I")
    value = (f"rotational axes {[g.axes[k] for k in rot]}: A1 on them = {fmt_matrix(block)}"
             + (" = a I: (P-47) holds exactly on them" if isotropic else
                ", not a multiple of I: (P-47) is proved on them only to first order in the orientation error; "
                "give the rotational axes equal D_d and K_d (or equal Λ_f, Λ_χ)"))
    return CheckItem(
        "orientation",
        "Rotational task axes (E-35): with the orientation error e_ω = log(R_d Rᵀ) and ė_ω = ω_d − ω, "
        "d/dt(½‖e_ω‖²) = e_ωᵀ(ω_d − ω), so Theorem 1, Lemmas 5–6 and Theorem 2 hold on them as proved "
        "(Lemma 6's (P-47) proved when A1's rotational block is a multiple of I; otherwise this item fails)",
        derived, value, holds, {**proof, "A1_rotational": block, "isotropic": isotropic},
        required=True)
