"""The spec's impedance gains at one place, and the Table I item (paper Section VI-A)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from vdcgen.controller import impedance as imp

from .report import CheckItem, fmt_matrix

# Table I of the paper: specified D_d, K_d and the Λ_f, Λ_χ that Condition 1 gives (4 digits).
TABLE_I = {"D_d": (1.0e5, 2.2e3), "K_d": (1.0e6, 1.1e4),
           "Lambda_f": (1.0e-5, 4.545e-4), "Lambda_chi": (10.0, 5.0)}
TABLE_I_DIGITS_RTOL = 5e-4      # Table I prints four significant digits
RTOL = 1e-9                     # floating-point equality of derived matrices


def is_diagonal(M) -> bool:
    M = np.asarray(M, float)
    return np.count_nonzero(M - np.diag(np.diag(M))) == 0


def min_eig(M) -> float:
    """Smallest eigenvalue of the symmetric part: M ⪰ 0 in the quadratic-form sense."""
    M = np.asarray(M, float)
    return float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())


def is_psd(M, scale: float) -> bool:
    """M ⪰ 0 up to floating-point rounding relative to `scale` (the size of what M was made of)."""
    return min_eig(M) >= -RTOL * max(scale, np.finfo(float).tiny)


def norm(*Ms) -> float:
    return max(float(np.abs(np.asarray(M, float)).max()) for M in Ms)


@dataclass(frozen=True)
class SpecGains:
    """D_d, K_d, Gf_d of (P-30) and Λ_f, Λ_χ of (P-31) for one spec, numeric."""
    axes: tuple[str, ...]
    D_d: np.ndarray
    K_d: np.ndarray
    f_d: np.ndarray
    Lambda_f: np.ndarray
    Lambda_chi: np.ndarray
    source: str                    # condition_1 | explicit

    @property
    def n(self) -> int:
        return len(self.axes)

    @property
    def diagonal(self) -> bool:
        """The paper's hypothesis: D_d, K_d, Λ_f, Λ_χ all diagonal."""
        return all(is_diagonal(M) for M in (self.D_d, self.K_d, self.Lambda_f, self.Lambda_chi))

    @cached_property
    def Q(self) -> np.ndarray:
        """p_G = zᵀQz, z = [e; ė], derived from Definition 5 at these gains (any, non-diagonal too)."""
        return imp.p_G_matrix(self.axes, self.D_d, self.K_d, self.Lambda_f, self.Lambda_chi)

    @property
    def meets_condition_1(self) -> bool:
        Lf, Lx = imp.condition_1(self.D_d, self.K_d)
        return bool(np.allclose(self.Lambda_f, Lf, rtol=RTOL, atol=RTOL * norm(Lf))
                    and np.allclose(self.Lambda_chi, Lx, rtol=RTOL, atol=RTOL * norm(Lx)))

    @property
    def is_table_I(self) -> bool:
        return (self.n == 2 and self.diagonal
                and np.allclose(np.diag(self.D_d), TABLE_I["D_d"], rtol=RTOL)
                and np.allclose(np.diag(self.K_d), TABLE_I["K_d"], rtol=RTOL))


def spec_gains(spec) -> SpecGains:
    z = spec.impedance
    Lambda_f, Lambda_chi = imp.gains(z)
    return SpecGains(tuple(spec.contact.axes), np.array(z.D_d, float), np.array(z.K_d, float),
                     np.array(z.f_d, float), Lambda_f, Lambda_chi, z.gains)


def gains_item(g: SpecGains) -> CheckItem:
    value = f"Λ_f = {fmt_matrix(g.Lambda_f)}, Λ_χ = {fmt_matrix(g.Lambda_chi)}"
    details = {"source": g.source, "axes": list(g.axes), "D_d": g.D_d, "K_d": g.K_d, "f_d": g.f_d,
               "Lambda_f": g.Lambda_f, "Lambda_chi": g.Lambda_chi,
               "Lambda_f_diag": np.diag(g.Lambda_f), "Lambda_chi_diag": np.diag(g.Lambda_chi),
               "diagonal": g.diagonal, "table_I": None}
    finite = all(np.all(np.isfinite(M)) for M in (g.Lambda_f, g.Lambda_chi))
    statement = (f"Gains of (P-31) from the spec ({g.source}"
                 + (": Λ_f = D_d⁻¹ (P-32), Λ_χ = K_d D_d⁻¹ (P-33))" if g.source == "condition_1" else ")"))
    derived = f"D_d = {fmt_matrix(g.D_d)}, K_d = {fmt_matrix(g.K_d)}\n→ {value}"
    holds = finite
    if g.is_table_I and g.source == "condition_1":
        matches = bool(np.allclose(np.diag(g.Lambda_f), TABLE_I["Lambda_f"], rtol=TABLE_I_DIGITS_RTOL)
                       and np.allclose(np.diag(g.Lambda_chi), TABLE_I["Lambda_chi"], rtol=TABLE_I_DIGITS_RTOL))
        statement += ("; Table I: D_d = diag(1.0e5, 2.2e3), K_d = diag(1.0e6, 1.1e4) "
                      "→ Λ_f = diag(1.0e-5, 4.545e-4), Λ_χ = diag(10, 5)")
        details["table_I"] = {**{k: list(v) for k, v in TABLE_I.items()}, "matches": matches,
                              "rtol": TABLE_I_DIGITS_RTOL}
        holds = holds and matches
    return CheckItem("gains", statement, derived, value, holds, details)
