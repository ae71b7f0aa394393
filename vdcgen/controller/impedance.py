"""The contact and impedance layer of Object 2 (paper Sections IV-B and V-A).

Notation, as in the paper, for a task of dimension n = len(spec.contact.axes):

    e = χ_d − χ,   ė = χ̇_d − χ̇,   Gf_d − Gf  the force error at the contact frame {G}.

The laws `required_velocity` (P-31) and `virtual_power_flow` (P-10) are written once with `@`, so
the same function builds the emitted controller step (CasADi) and the expressions `vdcgen check`
proves (sympy); `lemma_5_blocks` and `A1` accept numpy arrays as well. `condition_1` and `gains`
are numeric (numpy).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..mathops import sp

AXES = ("x", "y", "z", "rx", "ry", "rz")     # the components of [v; ω] and [f; m], in base axes
ROTATIONAL = ("rx", "ry", "rz")


# ---------------------------------------------------------------- selection N_c
def selection_matrix(axes: Sequence[str]) -> sp.Matrix:
    """N_c of (P-14), (P-16), (P-19), (P-21): 6×n; column j picks component axes[j] of [v; ω]
    (x, y, z linear; rx, ry, rz angular), so that a rotational axis carries a moment in GF."""
    N_c = sp.zeros(6, len(axes))
    for j, axis in enumerate(axes):
        N_c[AXES.index(axis), j] = 1
    return N_c


def task_dimension(spec) -> int:
    """n = number of contact task axes (2 for the reference rig, 6 for the 6-DOF spec)."""
    return len(spec.contact.axes)


# ---------------------------------------------------------------- symbols
@dataclass(frozen=True)
class TaskSymbols:
    """Cartesian task signals as n×1 sympy column vectors (real symbols)."""
    chi: sp.Matrix        # χ
    chi_d: sp.Matrix      # χ_d
    chi_dot: sp.Matrix    # χ̇
    chi_dot_d: sp.Matrix  # χ̇_d
    f: sp.Matrix          # Gf, contact force exerted by the manipulator
    f_d: sp.Matrix        # Gf_d
    e: sp.Matrix          # χ_d − χ
    e_dot: sp.Matrix      # χ̇_d − χ̇

    @property
    def n(self) -> int:
        return self.chi.rows

    @property
    def z(self) -> sp.Matrix:
        """z = [e; ė], the state of the passivity test."""
        return self.e.col_join(self.e_dot)


def _vector(name: str, n: int) -> sp.Matrix:
    return sp.Matrix(sp.symbols(f"{name}_1:{n + 1}", real=True))


def task_symbols(n: int) -> TaskSymbols:
    return TaskSymbols(chi=_vector("chi", n), chi_d=_vector("chi_d", n),
                       chi_dot=_vector("chidot", n), chi_dot_d=_vector("chidot_d", n),
                       f=_vector("f", n), f_d=_vector("f_d", n),
                       e=_vector("e", n), e_dot=_vector("edot", n))


def diagonal_symbols(name: str, n: int) -> sp.Matrix:
    """diag(name_1, ..., name_n) with positive symbols: a diagonal positive-definite gain."""
    return sp.diag(*sp.symbols(f"{name}_1:{n + 1}", positive=True))


def full_symbols(name: str, n: int) -> sp.Matrix:
    """A general n×n matrix of real symbols name_ij."""
    return sp.Matrix(n, n, lambda i, j: sp.Symbol(f"{name}_{i + 1}{j + 1}", real=True))


def in_errors(expr, x: TaskSymbols):
    """Rewrite with χ_d = χ + e and χ̇_d = χ̇ + ė."""
    rule = {**{cd: c + e for cd, c, e in zip(x.chi_d, x.chi, x.e)},
            **{cd: c + e for cd, c, e in zip(x.chi_dot_d, x.chi_dot, x.e_dot)}}
    return expr.xreplace(rule)


# ---------------------------------------------------------------- the laws
def target_impedance(D_d, K_d, x: TaskSymbols) -> sp.Matrix:
    """Gf_d − Gf = −D_d(χ̇_d − χ̇) − K_d(χ_d − χ)   (P-30)"""
    return -D_d * (x.chi_dot_d - x.chi_dot) - K_d * (x.chi_d - x.chi)


def contact_force_of_target(D_d, K_d, x: TaskSymbols) -> sp.Matrix:
    """Gf solved from (P-30): Gf = Gf_d + D_d(χ̇_d − χ̇) + K_d(χ_d − χ)."""
    return x.f_d - target_impedance(D_d, K_d, x)


def required_velocity(chi_dot_d, chi_d, chi, f_d, f, Lambda_chi, Lambda_f):
    """χ̇_r = χ̇_d + Λ_χ(χ_d − χ) + Λ_f(Gf_d − Gf)   (P-31)"""
    return chi_dot_d + Lambda_chi @ (chi_d - chi) + Lambda_f @ (f_d - f)


def required_velocity_of(Lambda_f, Lambda_chi, x: TaskSymbols) -> sp.Matrix:
    """(P-31) in the task symbols."""
    return required_velocity(x.chi_dot_d, x.chi_d, x.chi, x.f_d, x.f, Lambda_chi, Lambda_f)


def contact_power_flow(N_c, chi_dot_r, chi_dot, f_d, f):
    """p_G by Definition 5 at {G}: GV_r = N_c χ̇_r (P-19), GV = N_c χ̇ (P-14), GF_r = N_c Gf_d (P-21),
    GF = N_c Gf (P-16)."""
    return virtual_power_flow(N_c @ chi_dot_r, N_c @ chi_dot, N_c @ f_d, N_c @ f)


def condition_1_symbolic(D_d: sp.Matrix, K_d: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """Λ_f = D_d⁻¹ (P-32),  Λ_χ = K_d D_d⁻¹ (P-33)."""
    Lambda_f = D_d.inv()
    return Lambda_f, K_d * Lambda_f


def virtual_power_flow(V_r, V, F_r, F):
    """p_A = (AV_r − AV)ᵀ(AF_r − AF)   Definition 5 (P-10)"""
    p = (V_r - V).T @ (F_r - F)
    return p[0, 0] if getattr(p, "shape", ()) == (1, 1) else p


def _substitute_target(expr, D_d, K_d, x: TaskSymbols):
    """Replace Gf by (P-30), then write the result in e, ė."""
    f = contact_force_of_target(D_d, K_d, x)
    return in_errors(expr.xreplace(dict(zip(x.f, f))), x)


# ---------------------------------------------------------------- Theorem 1
def theorem_1_residual(D_d, K_d, Lambda_f, Lambda_chi, x: TaskSymbols) -> sp.Matrix:
    """χ̇_r − χ̇ with (P-30) substituted into (P-31); zero for all e, ė iff Theorem 1 holds."""
    residual = required_velocity_of(Lambda_f, Lambda_chi, x) - x.chi_dot
    return _substitute_target(residual, D_d, K_d, x).applyfunc(sp.expand)


def realised_impedance(Lambda_f, Lambda_chi) -> tuple[np.ndarray, np.ndarray]:
    """Remark 5: (P-31) with χ̇_r = χ̇ gives Gf_d − Gf = −Λ_f⁻¹ė − Λ_f⁻¹Λ_χ e, i.e.
    D = Λ_f⁻¹ and K = Λ_f⁻¹Λ_χ (numeric)."""
    Lf_inv = np.linalg.inv(np.asarray(Lambda_f, float))
    return Lf_inv, Lf_inv @ np.asarray(Lambda_chi, float)


# ---------------------------------------------------------------- Lemma 5, Lemma 6
def p_G_from_definition_5(N_c, D_d, K_d, Lambda_f, Lambda_chi, x: TaskSymbols):
    """p_G derived from Definition 5 with (P-14), (P-16), (P-19), (P-21), (P-30), (P-31), in e, ė."""
    chi_dot_r = required_velocity_of(Lambda_f, Lambda_chi, x)                  # (P-31)
    p_G = contact_power_flow(N_c, chi_dot_r, x.chi_dot, x.f_d, x.f)           # (P-10)
    return sp.expand(_substitute_target(p_G, D_d, K_d, x))                    # (P-30)


def lemma_5_blocks(D_d, K_d, Lambda_f, Lambda_chi):
    """The three blocks of (P-34): (ė-ė, e-e, e-ė)
    D_dΛ_fD_d − D_d,  K_dΛ_fK_d − Λ_χK_d,  2D_dΛ_fK_d − Λ_χD_d − K_d."""
    return (D_d @ Lambda_f @ D_d - D_d,
            K_d @ Lambda_f @ K_d - Lambda_chi @ K_d,
            A1(D_d, K_d, Lambda_f, Lambda_chi))


def p_G_lemma_5(D_d, K_d, Lambda_f, Lambda_chi, x: TaskSymbols):
    """p_G = ėᵀ(D_dΛ_fD_d − D_d)ė + eᵀ(K_dΛ_fK_d − Λ_χK_d)e + eᵀ(2D_dΛ_fK_d − Λ_χD_d − K_d)ė   (P-34)"""
    vv, ee, ev = lemma_5_blocks(D_d, K_d, Lambda_f, Lambda_chi)
    e, ed = x.e, x.e_dot
    return sp.expand((ed.T * vv * ed + e.T * ee * e + e.T * ev * ed)[0, 0])


def A1(D_d, K_d, Lambda_f, Lambda_chi):
    """A1 = 2D_dΛ_fK_d − Λ_χD_d − K_d   Lemma 6, (P-46)"""
    return 2 * D_d @ Lambda_f @ K_d - Lambda_chi @ D_d - K_d


def quadratic_form_blocks(p, x: TaskSymbols) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """Split a quadratic form p(e, ė) = eᵀQ_ee e + eᵀB ė + ėᵀQ_vv ė into (Q_ee, B, Q_vv),
    with Q_ee, Q_vv symmetric. Raises ValueError if p is not a homogeneous quadratic in z."""
    n, z = x.n, x.z
    H = sp.hessian(p, z)
    if sp.expand(p - (z.T * H * z)[0, 0] / 2) != 0:
        raise ValueError("p is not a homogeneous quadratic form in z = [e; ė]")
    return H[:n, :n] / 2, H[:n, n:], H[n:, n:] / 2


def quadratic_form_matrix(p, x: TaskSymbols) -> sp.Matrix:
    """Q (symmetric, 2n×2n) with p = zᵀQz, z = [e; ė]."""
    Q_ee, B, Q_vv = quadratic_form_blocks(p, x)
    return sp.BlockMatrix([[Q_ee, B / 2], [B.T / 2, Q_vv]]).as_explicit()


def p_G_matrix(axes: Sequence[str], D_d, K_d, Lambda_f, Lambda_chi) -> np.ndarray:
    """Numeric Q with p_G = zᵀQz, from the Definition 5 derivation, for any (non-diagonal) gains."""
    x = task_symbols(len(axes))
    num = [sp.Matrix(np.asarray(M, float)) for M in (D_d, K_d, Lambda_f, Lambda_chi)]
    p = p_G_from_definition_5(selection_matrix(axes), *num, x)
    return np.array(quadratic_form_matrix(p, x), dtype=float)


# ---------------------------------------------------------------- numeric gains
def condition_1_diagonal(d, k):
    """The diagonals of Λ_f = D_d⁻¹ (P-32) and Λ_χ = K_d D_d⁻¹ (P-33) from those of D_d, K_d:
    numpy or CasADi (the step's runtime parameters)."""
    return 1.0 / d, k / d


def condition_1(D_d, K_d) -> tuple[np.ndarray, np.ndarray]:
    """Λ_f = D_d⁻¹ (P-32), Λ_χ = K_d D_d⁻¹ (P-33), numeric."""
    D, K = np.asarray(D_d, float), np.asarray(K_d, float)
    if np.count_nonzero(D - np.diag(np.diag(D))) == 0 and np.count_nonzero(K - np.diag(np.diag(K))) == 0:
        return tuple(np.diag(v) for v in condition_1_diagonal(np.diag(D), np.diag(K)))
    Lambda_f = np.linalg.inv(D)
    return Lambda_f, K @ Lambda_f


def gains(impedance) -> tuple[np.ndarray, np.ndarray]:
    """(Λ_f, Λ_χ) of (P-31) for a spec's Impedance: Condition 1 or the explicit matrices."""
    if impedance.gains == "condition_1":
        return condition_1(impedance.D_d, impedance.K_d)
    return np.array(impedance.Lambda_f, float), np.array(impedance.Lambda_chi, float)
