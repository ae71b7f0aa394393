"""The first-order low-pass of every filter in the step (E-25)."""
from __future__ import annotations

import math


def lowpass_factor(cutoff_hz: float, Ts: float) -> float:
    """α = exp(−2π f_c Ts), so that y⁺ = α y + (1 − α) x   (E-25)"""
    return math.exp(-2.0 * math.pi * cutoff_hz * Ts)


def lowpass(y_prev, x, alpha: float):
    """y⁺ = α y + (1 − α) x   (E-25)"""
    return alpha * y_prev + (1.0 - alpha) * x
