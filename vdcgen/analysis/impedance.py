"""The impedance the linear loop renders at the contact (E-33) (docs/zwidth.md).

For the manipulator alone (the surface removed, its force held as the external force w at the
equilibrium), the transfer from w, a force of the outside on the tool point, to χ is

    Y(z) = C (z I − A)⁻¹ B,     z = exp(s Ts)

The target impedance (P-30) renders w = K_d Δχ + D_d Δχ̇ (w = −Gf), so Y(s) ≈ (K + D s)⁻¹ at low
frequency, and

    K_r = Y(1)⁻¹,   D_r = −K_r (dY/ds)(0) K_r = K_r C (I − A)⁻² B Ts K_r

are the static stiffness and the damping the loop renders, to be compared with K_d and D_d. A
first-order force filter at ω_f gives Gf_f = Gf / (1 + s/ω_f), so it renders D_d + K_d/ω_f.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RenderedImpedance:
    stiffness: np.ndarray      # K_r [N/m], task axes × task axes
    damping: np.ndarray        # D_r [N s/m]


def rendered_impedance(A, B, C, Ts: float) -> RenderedImpedance:
    """K_r and D_r of the module docstring from the loop's A, B (from w) and C (to χ)."""
    A, B, C = (np.asarray(M, float) for M in (A, B, C))
    I_A = np.eye(A.shape[0]) - A
    x1 = np.linalg.solve(I_A, B)
    K = np.linalg.inv(C @ x1)
    D = K @ (C @ np.linalg.solve(I_A, x1)) * Ts @ K
    return RenderedImpedance(K, D)
