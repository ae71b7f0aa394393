"""Passivity of the contact port beyond the paper (E-22).

With z = [e; ė] and p_G = zᵀQz (Q derived from Definition 5 for any gains), ∫p_G ≥ −γ holds if

    S ⪰ 0  and  M(S) = Q − ½[[0, S], [S, 0]] ⪰ 0,

because then p_G ≥ eᵀSė = d/dt(½eᵀSe) and ∫₀ᵗ p_G ≥ −½e(0)ᵀSe(0). The paper's diagonal case is
S = A1. The search for S first tries the e-ė block of p_G (S = A1 in the paper's case), then maximises
the concave min(λ_min(M(S)), λ_min(S)) over symmetric S with restarted Nelder–Mead (scipy).

When no S is found, a periodic error e(t) = Re(w e^{iωt}) with ∫ over one period of p_G < 0 is a
certificate that no γ exists at all: over N periods ∫p_G = N·(negative) → −∞.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from .gains import RTOL, SpecGains, is_psd, min_eig, norm
from .report import CheckItem, fmt_matrix, fmt_num


def split(Q: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Q_ee, B, Q_vv) of p = eᵀQ_ee e + eᵀB ė + ėᵀQ_vv ė, from the symmetric 2n×2n Q."""
    return Q[:n, :n], Q[:n, n:] + Q[n:, :n].T, Q[n:, n:]


def storage_lmi(Q: np.ndarray, S: np.ndarray) -> np.ndarray:
    """M(S) = Q − ½[[0, S], [S, 0]]."""
    n = S.shape[0]
    Z = np.zeros((n, n))
    return Q - 0.5 * np.block([[Z, S], [S, Z]])


def _psd_part(M: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    return (V * np.clip(w, 0.0, None)) @ V.T


def _equilibration(Q: np.ndarray) -> np.ndarray:
    """T = diag(1/√|Q_ii|): a congruence, so TMT ⪰ 0 ⇔ M ⪰ 0, with entries of order one."""
    d = np.abs(np.diag(Q))
    floor = max(norm(Q), np.finfo(float).tiny) * 1e-12
    return np.diag(1.0 / np.sqrt(np.where(d > floor, d, max(d.max(), floor))))


def find_storage(Q: np.ndarray, n: int, scale: float | None = None) -> dict:
    """Search S ⪰ 0 with M(S) ⪰ 0. Returns S (or None), how it was found, and the margins.
    `scale`: the size of what Q was made of (its rounding is relative to that, and Q itself may be
    the rounding of an exact 0, as under Condition 1); default the size of Q."""
    Q_ee, B, Q_vv = split(Q, n)
    scale = max(norm(Q), scale or 0.0, np.finfo(float).tiny)
    result = {"S": None, "found": False, "method": None, "min_eig_M": None, "min_eig_S": None,
              "none_exists": False, "reason": None, "witness": None}
    for block, name in ((Q_vv, "ė-ė"), (Q_ee, "e-e")):
        if not is_psd(block, scale):
            u = np.linalg.eigh(block)[1][:, 0]
            result.update(none_exists=True, witness=direction_witness(Q, n, u / u[np.argmax(np.abs(u))]),
                          reason=f"the {name} block of Q is not ⪰ 0, and no S changes it")
            return result

    def accept(S, method):
        M = storage_lmi(Q, S)
        if is_psd(M, scale) and is_psd(S, scale):
            result.update(S=S, found=True, method=method, min_eig_M=min_eig(M), min_eig_S=min_eig(S))
            return True
        return False

    S0 = _psd_part(B)                       # = A1 for the paper's diagonal gains
    if accept(S0, "S = psd part of sym(B), the e-ė block of p_G (= A1 for diagonal gains)"):
        return result
    # S ↦ min(λ_min(M(S)), λ_min(S)) is concave, so restarts of Nelder–Mead over the symmetric
    # S = W S̃ W (equilibrated by T and W) find its maximum; S is feasible where it is ≥ 0.
    T = _equilibration(Q)
    # |S_ij| ≤ 2√(Q_ee,ii Q_vv,jj) wherever M(S) ⪰ 0, so W_i = √(2√(Q_ee,ii Q_vv,ii)) sets S̃ ~ 1
    W = np.diag(np.sqrt(np.maximum(2 * np.sqrt(np.abs(np.diag(Q_ee) * np.diag(Q_vv))), RTOL * scale)))
    W_inv = np.linalg.inv(W)
    iu = np.triu_indices(n)

    def S_of(v):
        S_tilde = np.zeros((n, n))
        S_tilde[iu] = v
        S_tilde = S_tilde + np.triu(S_tilde, 1).T
        return W @ S_tilde @ W, S_tilde

    def margin(v):
        S, S_tilde = S_of(v)
        return -min(min_eig(T @ storage_lmi(Q, S) @ T), min_eig(S_tilde))

    best = None
    for start in (W_inv @ S0 @ W_inv, np.eye(n), np.zeros((n, n))):
        v = start[iu]
        for _ in range(4):                                 # restarts from the last point
            r = minimize(margin, v, method="Nelder-Mead",
                         options={"maxiter": 2000 * n, "xatol": 1e-12, "fatol": 1e-15})
            v = r.x
            best = r if best is None or r.fun < best.fun else best
            if accept(S_of(v)[0], "Nelder–Mead on min(λ_min(M(S)), λ_min(S)), concave in S"):
                return result
    witness = frequency_witness(Q, n)
    result.update(none_exists=witness is not None, witness=witness,
                  min_eig_M=min_eig(storage_lmi(Q, S_of(best.x)[0])),
                  reason=("a periodic error makes ∫p_G unbounded below" if witness else
                          "no S found and no periodic witness: inconclusive"))
    return result


def hermitian_form(Q: np.ndarray, n: int, omega: float) -> np.ndarray:
    """H(ω) = Q_ee + ω²Q_vv + iω(C − Cᵀ), C = Q[:n, n:]: for e(t) = Re(w e^{iωt}),
    ∫ over one period of p_G = (π/ω) wᴴH(ω)w."""
    C = Q[:n, n:]
    return Q[:n, :n] + omega ** 2 * Q[n:, n:] + 1j * omega * (C - C.T)


def frequency_witness(Q: np.ndarray, n: int) -> dict | None:
    """A periodic error e(t) = Re(w e^{iωt}) whose p_G integrates to < 0 over each period, or None."""
    Q_ee, _, Q_vv = split(Q, n)
    a, b = max(norm(Q_ee), 1e-300), max(norm(Q_vv), 1e-300)
    omega0 = np.sqrt(a / b)
    best = None
    for omega in omega0 * np.logspace(-6, 6, 241):
        H = hermitian_form(Q, n, omega)
        lam, V = np.linalg.eigh(H)
        rel = lam[0] / (a + omega ** 2 * b + omega * norm(Q))
        if best is None or rel < best[0]:
            best = (rel, omega, lam[0], V[:, 0])
    rel, omega, _, w = best
    if rel >= -RTOL:
        return None
    w = w / w[np.argmax(np.abs(w))]        # largest component 1, for a readable witness
    integral = float(np.pi / omega * np.real(w.conj() @ hermitian_form(Q, n, omega) @ w))
    return {"e(t)": "Re(w e^{iωt}) = w_re cos(ωt) − w_im sin(ωt)", "omega": float(omega),
            "w_re": w.real, "w_im": w.imag, "integral_per_period": integral,
            "explanation": f"over N periods of 2π/ω, ∫p_G = N·({fmt_num(integral)}) → −∞: "
                           "no finite γ satisfies ∫p_G ≥ −γ (P-37)"}


def direction_witness(Q: np.ndarray, n: int, u: np.ndarray) -> dict:
    """Periodic witness along a real direction u: e(t) = sin(ωt)u, ė(t) = ω cos(ωt)u. The e-ė term
    integrates to zero over a period, leaving ∫ = π(q_ee/ω + ω q_vv), q = uᵀQ_•u; ω makes it < 0."""
    Q_ee, _, Q_vv = split(Q, n)
    q_ee, q_vv = float(u @ Q_ee @ u), float(u @ Q_vv @ u)
    if q_vv < 0:
        omega = 2.0 * np.sqrt(q_ee / -q_vv) if q_ee > 0 else 1.0
    else:
        omega = 0.5 * np.sqrt(-q_ee / q_vv) if q_ee < 0 and q_vv > 0 else 1.0
    integral = float(np.pi * (q_ee / omega + omega * q_vv))
    return {"e(t)": "sin(ωt)·u", "e_dot(t)": "ω cos(ωt)·u", "u": u, "omega": float(omega),
            "integral_per_period": integral,
            "explanation": f"over N periods of 2π/ω, ∫p_G = N·({fmt_num(integral)}) → −∞: "
                           "no finite γ_G satisfies (P-37)"}


def passivity_item(g: SpecGains) -> CheckItem:
    # the terms of (P-34): D_dΛ_fD_d, D_d, K_dΛ_fK_d, Λ_χK_d, D_dΛ_fK_d, Λ_χD_d
    terms = (g.D_d @ g.Lambda_f @ g.D_d, g.D_d, g.K_d @ g.Lambda_f @ g.K_d, g.Lambda_chi @ g.K_d,
             g.D_d @ g.Lambda_f @ g.K_d, g.Lambda_chi @ g.D_d)
    r = find_storage(g.Q, g.n, norm(*terms))
    if r["found"]:
        value = f"S = {fmt_matrix(r['S'])} ⪰ 0 makes Q − ½[[0,S],[S,0]] ⪰ 0 (min eigenvalue {fmt_num(r['min_eig_M'])})"
    elif r["none_exists"]:
        value = f"no S exists: {r['reason']}; {r['witness']['explanation'] if r['witness'] else ''}"
    else:
        value = f"no S found ({r['reason']})"
    derived = (f"Q with p_G = zᵀQz, z = [e; ė], from Definition 5 with (P-14)–(P-31) at the spec's gains:\n"
               f"  Q = {fmt_matrix(g.Q)}\n"
               f"  S ⪰ 0 with Q − ½[[0,S],[S,0]] ⪰ 0 ⇒ p_G ≥ d/dt(½eᵀSe) ⇒ ∫₀ᵗp_G ≥ −½e(0)ᵀSe(0)")
    return CheckItem(
        "passivity",
        "Passivity test of the contact port (E-22), beyond the paper: ∫p_G ≥ −γ if some S ⪰ 0 "
        "makes Q − ½[[0,S],[S,0]] ⪰ 0, p_G = zᵀQz, z = [e; ė]; for any gains, diagonal or not",
        derived, value, bool(r["found"]), {"Q": g.Q, **r})
