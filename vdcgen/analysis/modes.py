"""The modes of a linearised loop X⁺ = A X, and whether it is stable (E-32) (docs/zwidth.md).

Each eigenvalue z of A is a mode with s = ln(z) / Ts, its frequency |Im s| / 2π and its damping
ratio ζ = −Re s / |s| (z on the negative real axis: the Nyquist frequency 1/(2 Ts)).

Quasi-static modes, |s| < QUASI_STATIC_RATE (a time constant above 20 s), are reported apart and
do not decide stability: with the spool centred, the level of each cylinder's chamber pressures is
held only by the leakage and the spool's tiny opening, a mode within about 1e-5 of z = 1 that no
test of a few seconds can see. The loop is stable when every other mode lies strictly inside the
unit circle: spectral radius (over those modes) < 1. A mode at |z| = 1 (undamped) is not stable.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np

QUASI_STATIC_RATE = 0.05       # rad/s: |ln z| / Ts below this is a quasi-static mode


@dataclass(frozen=True)
class Mode:
    z: complex
    hz: float                  # frequency of s = ln(z)/Ts [Hz]
    damping: float             # ζ = −Re s / |s|; 1 for z = 1
    rate: float                # |s| [rad/s]
    state: str                 # the entry of X with the largest share of the eigenvector

    @property
    def magnitude(self) -> float:
        return abs(self.z)


def mode(z: complex, Ts: float, state: str = "") -> Mode:
    s = cmath.log(complex(z)) / Ts if z != 0 else complex(-math.inf, 0.0)
    if not math.isfinite(s.real):
        return Mode(complex(z), 0.0, 1.0, math.inf, state)
    r = abs(s)
    return Mode(complex(z), abs(s.imag) / (2 * math.pi), -s.real / r if r > 0 else 1.0, r, state)


@dataclass(frozen=True)
class Spectrum:
    modes: tuple[Mode, ...]            # every mode outside the quasi-static cluster, largest |z| first
    quasi_static: tuple[Mode, ...]

    @property
    def spectral_radius(self) -> float:
        return max((m.magnitude for m in self.modes), default=0.0)

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def worst(self) -> Mode | None:
        return self.modes[0] if self.modes else None


SUPERVISION_COPIES = ("held.", "age.", "u_prev", "recovery", "params_lag", "params_used")


def spectrum(A, Ts: float, names=None, scales=None) -> Spectrum:
    """The modes of A, split into the quasi-static cluster and the rest. `names` labels X's entries,
    and a mode is labelled by the entry with the largest |v_i| / scale_i of its eigenvector v."""
    z, V = np.linalg.eig(np.asarray(A, float))
    names = list(names) if names is not None else [str(i) for i in range(len(z))]
    share = np.abs(V) / (np.ones(len(z)) if scales is None else np.asarray(scales, float))[:, None]
    # the supervision's holds copy the samples they screen (E-44): a mode is named after what they copy
    copies = np.array([nm.startswith(SUPERVISION_COPIES) for nm in names], bool)
    if copies.any() and not copies.all():
        share = np.where(copies[:, None] & (share[~copies].max(axis=0) > 0)[None, :], 0.0, share)
    modes = [mode(zi, Ts, names[int(np.argmax(share[:, i]))]) for i, zi in enumerate(z)]
    modes.sort(key=lambda m: -m.magnitude)
    slow = tuple(m for m in modes if m.rate < QUASI_STATIC_RATE)
    return Spectrum(tuple(m for m in modes if m.rate >= QUASI_STATIC_RATE), slow)
