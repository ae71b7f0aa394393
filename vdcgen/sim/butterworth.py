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


BLOCK = 64   # samples per block of the block recurrence (module docstring)


def _section_blocks(section, L: int):
    """One section's direct form II transposed as a state-space system s' = A s + B v,
    y = C s + D v (C = [1, 0], D = b0), stacked over L samples: (O, T, R, A^L) with
    y_k = O_k s + Σ_{m≤k} T_km v_m for a block's outputs from its initial state s and inputs v,
    and the state after it A^L s + R v."""
    b0, b1, b2, _, a1, a2 = section
    A = np.array([[-a1, 1.0], [-a2, 0.0]])
    B = np.array([b1 - a1 * b0, b2 - a2 * b0])
    P = np.empty((L + 1, 2, 2))                            # A^k, k = 0 … L
    P[0] = np.eye(2)
    for k in range(L):
        P[k + 1] = A @ P[k]
    h = np.concatenate([[b0], P[:L - 1, 0, :] @ B])        # impulse response h_k = C A^(k−1) B
    lag = np.arange(L)[:, None] - np.arange(L)[None, :]
    T = np.where(lag >= 0, h[np.clip(lag, 0, None)], 0.0)  # lower-triangular Toeplitz of h
    R = (P[L - 1::-1] @ B).T                               # A^(L−1−m) B
    return P[:L, 0, :], T, R, P[L]


def _section(blocks, v: np.ndarray, s: np.ndarray) -> np.ndarray:
    """One section over v (samples × channels, a multiple of L samples) from states s (2 × channels):
    every block's forced response at once, the states from block to block in a loop over blocks."""
    O, T, R, AL = blocks
    V = v.reshape(-1, len(T), v.shape[1])
    forced, entering = T @ V, R @ V
    S = np.empty((len(V), 2, v.shape[1]))
    for j in range(len(V)):
        S[j] = s
        s = AL @ s + entering[j]
    return (forced + O @ S).reshape(v.shape)


def _cascade(sections, v: np.ndarray, zi: np.ndarray) -> np.ndarray:
    """The sections one after another over v (samples × channels) from states zi (sections × 2 × channels)."""
    n = len(v)
    v = np.concatenate([v, np.zeros((-n % sections[0][1].shape[0], v.shape[1]))])   # later zeros change nothing before them
    for blocks, s in zip(sections, zi):
        v = _section(blocks, v, s)
    return v[:n]


def zero_phase(sos: np.ndarray, x, padlen: int) -> np.ndarray:
    """x (samples along axis 0) filtered forward and backward, all channels at once (module docstring)."""
    x = np.asarray(x, float)
    v = x.reshape(len(x), -1)
    sections = [_section_blocks(r, BLOCK) for r in np.asarray(sos, float)]
    zi = _steady_state(sos)[:, :, None]
    ext = np.concatenate([2 * v[0] - v[padlen:0:-1], v, 2 * v[-1] - v[-2:-(padlen + 2):-1]])
    fwd = _cascade(sections, ext, zi * ext[0])
    back = _cascade(sections, fwd[::-1], zi * fwd[-1])
    return back[::-1][padlen:len(back) - padlen].reshape(x.shape)
