"""Sustained oscillation in a run: the high-frequency rms of the valve commands and the contact force.

Band: F_LO = 2 Hz to the Nyquist rate 1/(2 Ts) (167 Hz at Ts = 3 ms). A fourth-order Butterworth
high-pass at 2 Hz, run forward and backward (zero phase; amplitude gain 0.5 at 2 Hz, 0.81 at the
boom's 2.4 Hz oil-column mode, 0.998 at its 5 Hz one, 0.004 at 1 Hz), keeps the limit cycles seen
on the rig (12-30 Hz) and on the crane (39 Hz) and removes the motion the paths ask for: a quintic
segment of 1 s or more puts at most 0.006 of a full valve stroke into the band.

Where it is measured. The valve commands u of (E-21) (every valve, as computed) wherever the
reference is steady-ish: not in a path segment shorter than FAST_SEGMENT (1 s) nor in the SETTLE
(0.5 s) after one. The contact force there too, and only in contact, from SETTLE after a
touch-down to PRE (0.25 s) before the lift-off (the force steps there, and a zero-phase filter
rings on both sides of a step). vdcgen.sim.summary passes the normal force Gf_y: the friction
along the surface follows the sliding velocity's jitter through tanh(Ẋ / v_slip) of (E-27).

Sustained. The rms of the high-passed signal over RMS_WINDOW (0.25 s) windows; its SUSTAINED
LEVEL is the largest value that this rms stays above over SUSTAIN (1 s) of data, all of it
measured. A decaying transient sustains little of its peak (an impact's ring dies within
0.5 s); a steady sinusoid of amplitude A sustains 0.93-1.0 of A/√2 above 4 Hz (the window's
ripple), 0.75 of it at 2.4 Hz; noise its own rms in the band. `valve_hf_rms` is the largest
sustained level over the valves, `force_hf_rms_N` that of the force, and the run is
`oscillating` when either reaches its threshold: VALVE_THRESHOLD = 0.05 of full valve command,
FORCE_THRESHOLD_N = 50 N. Calibration (docs/simulation.md, Oscillation): the stable rig runs
sustain at most 0.015 and 18 N (35 N with the pressure-estimated force), the unstable ones (no
force filter at k = 1e5 or 3e5 N/m, a 5 Hz filter at 3e5, a 2 Hz one at 1e6, high gains) at
least 0.76 and 96 N.
"""
from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from .butterworth import highpass_sos, zero_phase

F_LO = 2.0                 # Hz, lower band edge (−6 dB); the upper one is Nyquist
ORDER = 4                  # Butterworth order of the high-pass, applied forward and backward
RMS_WINDOW = 0.25          # s
SUSTAIN = 1.0              # s of data over which the windowed rms must stay above a level
SETTLE = 0.5               # s excluded after a touch-down (force) and after a fast path segment
PRE = 0.25                 # s excluded before a lift-off (force)
FAST_SEGMENT = 1.0         # s: shorter path segments are motion in the band, not oscillation
VALVE_THRESHOLD = 0.05     # of full valve command (|u| <= 1)
FORCE_THRESHOLD_N = 50.0   # N
TONE_PERIODS = 48          # a known tone (the dither of force: estimated_friction) is fitted over this many periods (±0.87 Hz at 20.8 Hz)


def band_hz(Ts: float) -> tuple[float, float]:
    return F_LO, 0.5 / Ts


def high_pass(x, Ts: float) -> np.ndarray:
    """x (samples along axis 0) without its content below F_LO (zero phase)."""
    x = np.asarray(x, float)
    return zero_phase(highpass_sos(ORDER, F_LO, 1.0 / Ts), x, padlen=min(len(x) - 1, int(round(0.5 / (F_LO * Ts)))))


def without_tone(h, period: int, limit: float | None = None) -> np.ndarray:
    """h (samples along axis 0) without its component at the frequency f_0 = 1 / (period Ts): at
    each sample, the sinusoid of that frequency fitted with a Hann weight over the TONE_PERIODS
    periods centred on it (a full window moved inwards at the ends), subtracted. A steady tone at
    f_0 is removed exactly; another frequency f loses the Hann window's response at f − f_0, 0
    beyond its main lobe |f − f_0| < 2 / (TONE_PERIODS period Ts) (±0.87 Hz about the 20.8 Hz dither
    at Ts = 3 ms; its sidelobes below 3 %). `limit`: the largest amplitude removed (the dither's
    own, on a valve): a larger fitted tone keeps its excess, which is not the dither's (a limit
    cycle near f_0, locked onto it or beating with it, stays visible)."""
    h = np.asarray(h, float)
    n, W = len(h), min(TONE_PERIODS * period, len(h))
    shape = (-1,) + (1,) * (h.ndim - 1)
    k = np.arange(n)
    z = np.exp(-2j * np.pi * k / period).reshape(shape)
    e = np.exp(2j * np.pi * k / W).reshape(shape)

    def sums(y):
        c = np.concatenate([np.zeros((1,) + h.shape[1:], complex), np.cumsum(y, axis=0)])
        return c[lo + W] - c[lo]

    lo = np.clip(k - W // 2, 0, n - W)
    rot = np.exp(-2j * np.pi * lo / W).reshape(shape)
    hz = h * z
    weighted = 0.5 * sums(hz) - 0.25 * (sums(hz * e) * rot + sums(hz / e) / rot)    # Σ w_j h_j z_j, Hann w
    coef = 2.0 * weighted / (0.5 * W)                                                # the tone's complex amplitude
    if limit is not None:
        coef = coef * np.minimum(1.0, limit / np.maximum(np.abs(coef), 1e-300))
    return h - np.real(coef * np.conj(z))


def _window_sum(x, n: int) -> np.ndarray:
    """Sums of x over every n consecutive samples (len(x) − n + 1 of them)."""
    c = np.concatenate([[0.0], np.cumsum(x, dtype=float)])
    return c[n:] - c[:-n]


def sustained_level(h, valid, Ts: float) -> tuple[float | None, int | None]:
    """(level, first sample of its SUSTAIN span) of the high-passed signal h (module docstring);
    (None, None) when no SUSTAIN of data is valid."""
    W = int(round(RMS_WINDOW / Ts))
    S = int(round((SUSTAIN - RMS_WINDOW) / Ts)) + 1            # windows starting within one span
    h, valid = np.asarray(h, float), np.asarray(valid, bool)
    if len(h) < W + S - 1:
        return None, None
    rms = np.sqrt(np.maximum(_window_sum(h ** 2, W), 0.0) / W)
    rms = np.where(_window_sum(~valid, W) == 0, rms, -np.inf)
    floor = sliding_window_view(rms, S).min(axis=1)
    k = int(np.argmax(floor))
    return (float(floor[k]), k) if np.isfinite(floor[k]) else (None, None)


def dominant_hz(h, Ts: float) -> float:
    """The frequency of the largest spectral peak of h (Hann window, zero-padded)."""
    h = np.asarray(h, float)
    n = max(4096, 1 << int(np.ceil(np.log2(len(h)))))
    spec = np.abs(np.fft.rfft((h - h.mean()) * np.hanning(len(h)), n))
    return float(np.fft.rfftfreq(n, Ts)[int(np.argmax(spec))])


def steady_reference(t, segments) -> np.ndarray:
    """Samples where the reference is steady-ish: not in a path segment shorter than FAST_SEGMENT,
    nor within SETTLE after one."""
    ok = np.ones(len(t), bool)
    for s in segments:
        if s.duration < FAST_SEGMENT:
            ok &= ~((t >= s.t0) & (t < s.t0 + s.duration + SETTLE))
    return ok


def settled_contact(t, episodes) -> np.ndarray:
    """In-contact samples at least SETTLE after each touch-down and PRE before each lift-off.
    `episodes`: [(first, last)] sample indices (vdcgen.sim.summary.contact_episodes)."""
    ok = np.zeros(len(t), bool)
    for a, b in episodes:
        ok[a:b + 1] = (t[a:b + 1] >= t[a] + SETTLE) & (t[a:b + 1] <= t[b] - PRE)
    return ok


def _finite_prefix(*xs) -> int:
    """The number of leading samples at which every x is finite."""
    bad = np.zeros(len(xs[0]), bool)
    for x in xs:
        bad |= ~np.all(np.isfinite(np.reshape(x, (len(x), -1))), axis=1)
    return int(np.argmax(bad)) if bad.any() else len(bad)


def _levels(h, ok, Ts: float) -> list[tuple[float | None, int | None]]:
    return [sustained_level(h[:, i], ok, Ts) for i in range(h.shape[1])]


def _frequency(h, at: int, Ts: float) -> float:
    """The dominant frequency over the SUSTAIN span at `at` of the column of h strongest there."""
    span = h[at:at + int(round(SUSTAIN / Ts))]
    return dominant_hz(span[:, int(np.argmax(np.sum(span ** 2, axis=0)))], Ts)


def detect(Ts: float, u, force, valve_ok, force_ok, tone: int | None = None, tone_amplitude: float = 0.0) -> dict:
    """The summary keys of oscillation (module docstring) of the valve commands u (samples ×
    valves) and the contact force (samples × axes), measured where valve_ok / force_ok; `tone`:
    the period in samples of a dither the controller puts on the valves (E-63), of amplitude at
    most `tone_amplitude` there: removed (without_tone) before the levels are measured, from the
    valves up to that amplitude, from the force as fitted."""
    n = _finite_prefix(u, force)
    u, force = np.asarray(u, float)[:n].reshape(n, -1), np.asarray(force, float)[:n].reshape(n, -1)
    out = {"oscillating": False, "oscillation_hz": None, "valve_hf_rms": None,
           "valve_hf_rms_each": [None] * u.shape[1], "force_hf_rms_N": None,
           "oscillation_band_hz": list(band_hz(Ts))}
    if n < int(round(SUSTAIN / Ts)):
        return out                                     # too short to sustain anything
    hu, hf = high_pass(u, Ts), high_pass(force, Ts)
    if tone is not None:
        hu, hf = without_tone(hu, tone, tone_amplitude), without_tone(hf, tone)
    valves = _levels(hu, np.asarray(valve_ok, bool)[:n], Ts)
    f_level, f_at = sustained_level(np.linalg.norm(hf, axis=1), np.asarray(force_ok, bool)[:n], Ts)
    found = [(lv, k) for lv, k in valves if lv is not None]
    u_level, u_at = max(found) if found else (None, None)
    by_valve = u_level is not None and u_level >= VALVE_THRESHOLD
    by_force = f_level is not None and f_level >= FORCE_THRESHOLD_N
    out.update(valve_hf_rms=u_level, valve_hf_rms_each=[lv for lv, _ in valves], force_hf_rms_N=f_level,
               oscillating=bool(by_valve or by_force))
    if by_valve:
        out["oscillation_hz"] = _frequency(hu, u_at, Ts)
    elif by_force:
        out["oscillation_hz"] = _frequency(hf, f_at, Ts)
    return out
