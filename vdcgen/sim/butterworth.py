"""The zero-phase Butterworth high-pass of vdcgen.sim.oscillation, in numpy.

What `scipy.signal.butter(order, f, "highpass", fs=fs, output="sos")` and
`scipy.signal.sosfiltfilt(sos, x, axis=0, padlen=m)` compute, written out so that a simulation
does not import scipy.signal (about 1 s). tests/sim/test_butterworth.py checks both against scipy.

Design: the analog prototype's poles p_k = −exp(iπ(2k − order + 1)/(2 order)), the band edge
prewarped to ω = 4 tan(π f/fs) (bilinear transform at fs = 2, as scipy), the high-pass poles ω/p_k
with `order` zeros at s = 0, then z = (4 + s)/(4 − s): the zeros go to z = 1. One second-order
section per conjugate pole pair, the pair nearest the unit circle last, the gain in the first.

Filter: each section in direct form II transposed (scipy's sosfilt); forward and backward over
the signal extended by `padlen` samples of its odd reflection, each pass started in the steady
state of its first sample v_0 (sosfilt_zi). That start is the pass over v − v_0 from rest plus
v_0 H(1) (superposition: from its steady state a constant stays at the DC gain H(1), 0 for a
high-pass), which is what is computed; its rounding follows the signal's excursion from v_0,
not its offset (tests/sim/test_butterworth.py: closer to a long-double run than sosfilt's).

Blocks. A section is the state-space system s' = A s + B v, y = C s + D v of its recurrence;
over a block of L = BLOCK samples its outputs are y = O s + T v (O_k = C A^k, T the lower-triangular
Toeplitz matrix of the impulse response) and the state after it A^L s + R v. The responses of
all blocks and all channels to their own inputs are then matrix products at once, and only the
2-vector s is carried in a loop, one step per block for all channels (docs/simulation.md,
Oscillation: 3–8 ms for the detector on a 3334-sample rig run, 23–33 ms sample by sample in Python).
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


BLOCK = 64   # samples per block (module docstring, Blocks)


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


def _section(blocks, v: np.ndarray) -> np.ndarray:
    """One section over v (samples × channels, whole blocks) from rest: every block's response
    to its own inputs at once, then the state carried from block to block."""
    O, T, R, AL = blocks
    V = v.reshape(-1, len(T), v.shape[1])
    forced, entering = T @ V, R @ V
    S = np.zeros((len(V), 2, v.shape[1]))                  # the state entering each block
    for j in range(1, len(V)):
        S[j] = AL @ S[j - 1] + entering[j - 1]
    return (forced + O @ S).reshape(v.shape)


def _cascade(sections, v: np.ndarray) -> np.ndarray:
    """The sections one after another over v (samples × channels), from rest."""
    n = len(v)
    v = np.concatenate([v, np.zeros((-n % BLOCK, v.shape[1]))])   # zeros after the end change nothing before it
    for blocks in sections:
        v = _section(blocks, v)
    return v[:n]


def zero_phase(sos: np.ndarray, x, padlen: int) -> np.ndarray:
    """x (samples along axis 0) filtered forward and backward, all channels at once (module docstring)."""
    x = np.asarray(x, float)
    v = x.reshape(len(x), -1)
    sos = np.asarray(sos, float)
    sections = [_section_blocks(r, BLOCK) for r in sos]
    dc = np.prod(np.sum(sos[:, :3], axis=1) / np.sum(sos[:, 3:], axis=1))    # H(1), 0 for a high-pass
    ext = np.concatenate([2 * v[0] - v[padlen:0:-1], v, 2 * v[-1] - v[-2:-(padlen + 2):-1]])
    fwd = _cascade(sections, ext - ext[0]) + dc * ext[0]
    back = _cascade(sections, fwd[::-1] - fwd[-1]) + dc * fwd[-1]
    return back[::-1][padlen:len(back) - padlen].reshape(x.shape)
