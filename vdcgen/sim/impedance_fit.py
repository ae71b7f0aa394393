"""The impedance the closed loop rendered, fitted from a run (summary.json `rendered_impedance`).

Per task axis i, over the (P-40) window (every in-contact sample at least `force_window_delay`
after its episode's start), the target impedance (P-29) with e = χ_d − χ, ė = χ̇_d − χ̇ (the
plant's true motion; a rotational axis by the SO(3) logarithm (E-35)) and the true contact force:

    Gf_i − Gf_d,i = K e_i + D ė_i + M ë_i + r_i                                   (E-64)

is solved for (K, D, M) by linear least squares over the window's samples (numpy.linalg.lstsq on
the columns scaled to unit rms). ë is the Savitzky–Golay derivative of ė (`savgol_derivative`,
scipy.signal.savgol_filter's, written out so that a simulation does not import scipy.signal:
tests/sim/test_impedance_fit.py checks it against scipy). `fit_rms_N` is the rms of r.

Conditioning (a fit the run cannot determine is null, with its `reason`):
- fewer than MIN_SAMPLES samples in the window (or none: no contact);
- a NaN or inf among the window's samples (a diverged run);
- coupled gains: K_d or D_d with an off-diagonal term on the axis's row (the spec allows a full
  matrix; a per-axis fit has no scalar to compare it with);
- unexcited: the force rms(Gf − Gf_d), or the motion's designed force rms(K_d e + D_d ė), below
  EXCITATION_FLOOR (1 mN, or 1 mN m on a rotational axis): no force for the motion to answer (a
  frictionless surface's tangent: the motion there is tracking error), or no motion;
- ill-conditioned: the condition number κ of the scaled columns [e, ė, ë] above KAPPA_MAX (1e3):
  the three terms are nearly collinear, and a force of the residual's size could trade K for D
  or M at will. When only ë is the problem (κ of [e, ė] ≤ KAPPA_MAX), M is null and K, D are
  fitted without it.
Each fitted value also gets its `*_uncertainty`: the largest change of it that a force of the
residual's rms over the window could make (‖row of the pseudo-inverse‖ · rms(r) · √n, a worst
case, since r need not be white). A fit whose K or D misses its designed value by more than 20 %
gets a `note` with the two parts of the (P-40) deviation (`deviation_parts`).

What the loop is expected to render (`D_expected`, `M_expected`): (P-30)'s D_d and no mass, plus
what the controller's force filter adds at low frequency. The loop renders (P-30) for the
filtered force Gf_f: a first-order low-pass at ω (E-25), Gf = (1 + s/ω) Gf_f, adds K_d/ω to the
damping and D_d/ω of mass; the ramp-tracking filter (E-30), 1 − H(s) = s²/ω² + O(s³), adds a
mass K_d/ω² (70 kg on the rig's Y axis at 2 Hz) and no damping.
"""
from __future__ import annotations

import math

import numpy as np

MIN_SAMPLES = 50            # samples in the window below which no fit is made
EXCITATION_FLOOR = 1e-3     # N (N m): rms of the motion's designed force K_d e + D_d ė below this: unexcited
KAPPA_MAX = 1e3             # condition number of the scaled regressors above which they are collinear
MISS = 0.20                 # |K/K_d − 1| or |D/D_d − 1| above this: the entry gets a note
SAVGOL_SPAN = 0.03          # s: the Savitzky–Golay window (an odd number of samples, at least 5)
SAVGOL_ORDER = 3


def savgol_derivative(y, window: int, order: int, dt: float) -> np.ndarray:
    """dy/dt by a Savitzky–Golay filter along axis 0: scipy.signal.savgol_filter(y, window, order,
    deriv=1, delta=dt, mode="interp", axis=0). Interior samples: the derivative at the centre of
    the least-squares polynomial through the `window` samples around each; the first and last
    window//2 samples: that of the polynomial through the first (last) `window` samples. A record
    shorter than `window` has no such polynomial: its derivative is NaN (scipy raises)."""
    y = np.asarray(y, float)
    if len(y) < window:
        return np.full_like(y, math.nan)
    m = window // 2
    x = np.arange(-m, m + 1, dtype=float)
    P = np.linalg.pinv(np.vander(x, order + 1, increasing=True))      # polynomial coefficients = P y
    flat = y.reshape(len(y), -1)
    out = np.empty_like(flat)
    edges = ((slice(0, m), slice(0, window), x[:m]), (slice(len(y) - m, len(y)), slice(len(y) - window, len(y)), x[m + 1:]))
    for c in range(flat.shape[1]):
        out[m:len(y) - m, c] = np.correlate(flat[:, c], P[1], "valid")
        for into, rows, pos in edges:
            coef = P @ flat[rows, c]
            out[into, c] = sum(k * coef[k] * pos ** (k - 1) for k in range(1, order + 1))
    return (out / dt).reshape(y.shape)


def savgol_window(Ts: float) -> int:
    """The odd number of samples spanning about SAVGOL_SPAN, at least SAVGOL_ORDER + 2."""
    n = max(int(round(SAVGOL_SPAN / Ts)), SAVGOL_ORDER + 2)
    return n if n % 2 else n + 1


def expected_terms(K_d: float, D_d: float, filter_hz, filter_type) -> tuple[float, float]:
    """(D, M) the loop renders at low frequency with the controller's force filter (module docstring)."""
    if not filter_hz:
        return D_d, 0.0
    w = 2.0 * math.pi * filter_hz
    if filter_type == "ramp":                           # (E-30): 1 − H = s²/ω² + O(s³)
        return D_d, K_d / w ** 2
    return D_d + K_d / w, D_d / w                       # (E-25): Gf = (1 + s/ω) Gf_f


def _lstsq(A, b):
    """x, the scaled columns' condition number and the rows of the pseudo-inverse in the original units."""
    scale = np.sqrt(np.mean(A ** 2, axis=0))
    if np.any(scale == 0.0):
        return None, math.inf, None
    As = A / scale
    kappa = float(np.linalg.cond(As))
    if not math.isfinite(kappa) or kappa > KAPPA_MAX:
        return None, kappa, None
    x = np.linalg.lstsq(As, b, rcond=None)[0] / scale
    return x, kappa, np.linalg.pinv(As) / scale[:, None]


def fit_axis(f, e, de, dde, K_d: float, D_d: float, D_expected: float, M_expected: float) -> dict:
    """(E-64) on one axis over the window's samples: f = Gf − Gf_d, e, ė, ë (module docstring)."""
    out = {"K": None, "D": None, "M": None, "fit_rms_N": None, "samples": int(len(f)), "K_d": K_d, "D_d": D_d,
           "D_expected": D_expected, "M_expected": M_expected}
    if len(f) < MIN_SAMPLES:
        return {**out, "reason": f"{len(f)} samples in the (P-40) window, fewer than {MIN_SAMPLES}"
                                 if len(f) else "no contact window"}
    bad = int(np.sum(~np.isfinite(np.column_stack([f, e, de, dde])).all(axis=1)))
    if bad:
        return {**out, "reason": f"non-finite: {bad} of the window's samples of Gf − Gf_d, e, ė or ë are NaN or inf"}
    designed = float(np.sqrt(np.mean((K_d * e + D_d * de) ** 2)))
    force = float(np.sqrt(np.mean(f ** 2)))
    if force < EXCITATION_FLOOR:
        return {**out, "reason": f"unexcited: no force on this axis ({force:.2g} rms over the window, below "
                                 f"{EXCITATION_FLOOR:g}); its motion is tracking error, not a response to a force"}
    if designed < EXCITATION_FLOOR:
        return {**out, "reason": f"unexcited: the motion's designed force K_d e + D_d ė is {designed:.2g} rms "
                                 f"over the window, below {EXCITATION_FLOOR:g}"}
    names = ["K", "D", "M"]
    A = np.column_stack([e, de, dde])
    x, kappa, pinv = _lstsq(A, f)
    extra = {}
    if x is None:
        x, kappa2, pinv = _lstsq(A[:, :2], f)
        if x is None:
            return {**out, "condition": kappa2, "reason": f"ill-conditioned: e and ė are collinear over the window "
                                                          f"(κ = {kappa2:.3g} > {KAPPA_MAX:g})"}
        names, A = names[:2], A[:, :2]
        extra["reason_M"] = f"M not fitted: ë is collinear with e, ė (κ = {kappa:.3g} > {KAPPA_MAX:g})"
        kappa = kappa2
    r = f - A @ x
    rms = float(np.sqrt(np.mean(r ** 2)))
    out.update({n: float(v) for n, v in zip(names, x)}, fit_rms_N=rms, condition=kappa, **extra)
    for n, row in zip(names, pinv):                       # worst change by a force of the residual's rms
        out[f"{n}_uncertainty"] = float(np.linalg.norm(row) * rms * math.sqrt(len(f)))
    return out


def _note(entry: dict, axis: str, force: float, parts: dict) -> str | None:
    """Why K or D misses its designed value by more than MISS (None when neither does)."""
    miss = [f"{n} = {entry[n]:.3g} is {100 * (entry[n] / ref - 1):+.0f} % from {ref:.3g}"
            for n, ref in (("K", entry["K_d"]), ("D", entry["D_expected"]))
            if entry.get(n) is not None and abs(entry[n] / ref - 1) > MISS]
    if not miss:
        return None
    rate = "mrad/s" if axis.startswith("r") else "mm/s"
    loop, used = parts["velocity_loop_N"], parts["force_used_N"]
    return (f"{'; '.join(miss)}. (P-30) holds only as far as the velocity loops track χ̇_r (Theorem 1): their "
            f"error D_d (χ̇_r − χ̇) (Gf_used − f_pred under Condition 1) is {loop:.3g} rms over the window, a velocity "
            f"error of {1e3 * loop / entry['D_d']:.2g} {rate} rms times D_d = {entry['D_d']:.3g}, against {force:.3g} rms "
            f"of force on this axis: {'most of' if loop > force else 'part of'} the motion the fit regresses on is "
            f"tracking error, not a response to the force; the force filter or estimate (Gf − Gf_used) adds "
            f"{used:.3g} rms. The run determines K only to ±{entry.get('K_uncertainty', math.inf):.2g}, "
            f"D to ±{entry.get('D_uncertainty', math.inf):.2g}.")


def rendered_impedance(rec: dict, sig: dict, info: dict, window) -> dict:
    """summary.json's `rendered_impedance`: (E-64) fitted on every task axis over the (P-40)
    window, with its designed values and the parts of the (P-40) deviation (module docstring)."""
    K_full, D_full = (np.array(info[k], float) for k in ("K_d", "D_d"))
    K_d, D_d = np.diag(K_full), np.diag(D_full)
    f = rec["Gf"] - rec["f_d"]
    dde = savgol_derivative(sig["de"], savgol_window(info["Ts"]), SAVGOL_ORDER, info["Ts"])
    out = {}
    for i, axis in enumerate(sig["axes"]):
        D_exp, M_exp = expected_terms(K_d[i], D_d[i], info.get("force_filter_hz"), info.get("force_filter_type"))
        w = window
        entry = fit_axis(f[w, i], rec["e"][w, i], sig["de"][w, i], dde[w, i], float(K_d[i]), float(D_d[i]),
                         float(D_exp), float(M_exp))
        coupled = [k for k, G in (("K_d", K_full), ("D_d", D_full)) if np.any(np.delete(G[i], i) != 0.0)]
        if coupled and entry["K"] is not None:       # (E-64) is one axis alone: no scalar K, D to compare
            entry = {**entry, "K": None, "D": None, "M": None, "fit_rms_N": None,
                     "reason": f"coupled: {' and '.join(coupled)} have off-diagonal terms on this axis's row; "
                               f"(E-64) fits each axis alone"}
            entry = {k: v for k, v in entry.items() if not k.endswith("_uncertainty") and k != "reason_M"}
        if entry["K"] is not None:
            parts = {"velocity_loop_N": float(np.sqrt(np.mean((rec["Gf_used"][w, i] - rec["f_pred"][w, i]) ** 2))),
                     "force_used_N": float(np.sqrt(np.mean((rec["Gf"][w, i] - rec["Gf_used"][w, i]) ** 2)))}
            force = float(np.sqrt(np.mean(f[w, i] ** 2)))
            entry["deviation_parts"] = parts
            entry["force_rms"] = force
            note = _note(entry, axis, force, parts)
            if note:
                entry["note"] = note
        out[axis] = entry
    return out
