"""The zero-phase Butterworth high-pass of vdcgen.sim.oscillation, in numpy and plain Python.

What `scipy.signal.butter(order, f, "highpass", fs=fs, output="sos")` and
`scipy.signal.sosfiltfilt(sos, x, axis=0, padlen=m)` compute, written out so that a simulation
does not import scipy.signal (about 1 s). tests/sim/test_butterworth.py checks both against scipy.

Design: the analog prototype's poles p_k = −exp(iπ(2k − order + 1)/(2 order)), the band edge
prewarped to ω = 4 tan(π f/fs) (bilinear transform at fs = 2, as scipy), the high-pass poles ω/p_k
with `order` zeros at s = 0, then z = (4 + s)/(4 − s): the zeros go to z = 1. One second-order
section per conjugate pole pair, the pair nearest the unit circle last, the gain in the first.

Filter: each section in direct form II transposed (scipy's sosfilt); forward and backward over
the signal extended by `padlen` samples of its odd reflection, each pass started in the steady
state of its first sample (sosfilt_zi).
"""
from __future__ import annotations

import numpy as np


def highpass_sos(order: int, f: float, fs: float) -> np.ndarray:
    """(order/2, 6) second-order sections [b0, b1, b2, 1, a1, a2] of the digital high-pass."""
    if order % 2:
        raise ValueError("an even order: one section per conjugate pole pair")
    k = np.arange(-order + 1, order, 2)
    proto = -np.exp(1j * np.pi * k / (2 * order))
    w = 4.0 * np.tan(np.pi * (2.0 * f / fs) / 2.0)
    s_poles = w / proto
    gain = np.real(1.0 / np.prod(-proto))                         # s-domain high-pass gain
    z_poles = (4.0 + s_poles) / (4.0 - s_poles)
    gain *= np.real(np.prod(4.0 - np.zeros(order)) / np.prod(4.0 - s_poles))
    upper = z_poles[np.imag(z_poles) > 0]
    upper = upper[np.argsort(np.abs(1.0 - np.abs(upper)))[::-1]]  # farthest from |z| = 1 first
    sos = np.zeros((len(upper), 6))
    for i, p in enumerate(upper):
        sos[i] = [1.0, -2.0, 1.0, 1.0, -2.0 * p.real, p.real * p.real + p.imag * p.imag]   # poly([p, p̄])
    sos[0, :3] *= gain
    return sos


def _steady_state(sos: np.ndarray) -> np.ndarray:
    """The sections' initial states for a unit step held since −∞ (scipy's sosfilt_zi)."""
    zi, scale = np.zeros((len(sos), 2)), 1.0
    for i, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        # lfilter_zi: (I − Aᵀ) zi = b[1:] − a[1:] b0 with the companion matrix of a
        M = np.array([[1.0 + a1, -1.0], [a2, 1.0]])
        zi[i] = scale * np.linalg.solve(M, [b1 - a1 * b0, b2 - a2 * b0])
        scale *= (b0 + b1 + b2) / (1.0 + a1 + a2)
    return zi


def _cascade(sos, x: list, zi) -> list:
    """The sections in direct form II transposed over the samples x, from states zi."""
    z = [list(r) for r in zi]
    out = []
    for v in x:
        for (b0, b1, b2, _, a1, a2), s in zip(sos, z):
            y = b0 * v + s[0]
            s[0] = b1 * v - a1 * y + s[1]
            s[1] = b2 * v - a2 * y
            v = y
        out.append(v)
    return out


def zero_phase(sos: np.ndarray, x, padlen: int) -> np.ndarray:
    """x (samples along axis 0) filtered forward and backward (module docstring)."""
    x = np.asarray(x, float)
    cols = x.reshape(len(x), -1)
    rows = [tuple(map(float, r)) for r in sos]
    zi = _steady_state(sos)
    out = np.empty_like(cols)
    for c in range(cols.shape[1]):
        v = cols[:, c]
        ext = np.concatenate([2 * v[0] - v[padlen:0:-1], v, 2 * v[-1] - v[-2:-(padlen + 2):-1]]).tolist()
        fwd = _cascade(rows, ext, zi * ext[0])
        back = _cascade(rows, fwd[::-1], zi * fwd[-1])
        out[:, c] = back[::-1][padlen:len(back) - padlen]
    return out.reshape(x.shape)
