"""The filters of the step: the first-order low-pass (E-25) and the ramp-tracking filter (E-30)."""
from __future__ import annotations

import math

import numpy as np

from ..mathops import ops


def lowpass_factor(cutoff_hz, Ts: float):
    """α = exp(−2π f_c Ts), so that y⁺ = α y + (1 − α) x   (E-25); f_c a number or a CasADi
    expression (a runtime parameter)"""
    return ops(cutoff_hz).exp(-2.0 * math.pi * cutoff_hz * Ts)


def lowpass(y_prev, x, alpha: float):
    """y⁺ = α y + (1 − α) x   (E-25)"""
    return alpha * y_prev + (1.0 - alpha) * x


def ramp_filter_matrices(cutoff_hz: float, damping: float, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, c) of the filter H(s) = (ω² + 2ζω s)/(s² + 2ζω s + ω²), exact for an input held over Ts:
    [y; v]⁺ = Φ [y; v; x], output y + (2ζ/ω) v. Unit DC gain and zero steady-state error to a
    ramp, where a first-order low-pass lags by 1/ω   (E-30)"""
    w, z = 2.0 * math.pi * cutoff_hz, damping
    from scipy.linalg import expm          # here: scipy.linalg costs 0.3 s to import, the loop never needs it
    A = np.array([[0.0, 1.0, 0.0], [-w * w, -2.0 * z * w, w * w], [0.0, 0.0, 0.0]])
    return expm(A * Ts)[:2, :], np.array([1.0, 2.0 * z / w])
