"""Summary numbers of one run (summary.json) and the time-series file (timeseries.npz).

Sign convention: the paper's force Gf is the force the MANIPULATOR exerts on the environment,
Gf = −F_env (so pressing down gives a negative Gf_y, e.g. the paper's −2.8 kN).

(P-40): the force the target impedance (P-30) predicts, with Gf_d = 0,
    f_y,pred = D_d,y (ẏ_d − ẏ) + K_d,y (y_d − y).
Its deviation from the true contact force Gf_y is evaluated over the CONTACT WINDOW. A contact
EPISODE is a run of samples in contact; episodes separated by less than `EPISODE_GAP` (50 ms, a
bounce) are one episode, and the samples of the gap count as out of contact. The window is every
in-contact sample at least `force_window_delay` (default 0.5 s) after the start of its episode:
the impact transient of each touch-down is excluded, everything after it (pressing, sliding,
unloading up to lift-off) is included. Before contact the prediction is not a contact force.

Collision targets (issue #5): with the desired path's penetration δ_d = surface − final Y_d,
the target force is the (P-30) equilibrium against the environment's spring k (the impedance and
the surface in series), K_d,y k/(K_d,y + k)·δ_d, which tends to K_d,y·δ_d for a rigid surface.
`settle_error_frac` = |steady| / target − 1 (the steady force is
the mean Gf_y over the last 0.5 s of the first episode), `overshoot_frac` = |peak| / target − 1.

Oscillation (issue 11, vdcgen.sim.oscillation): `oscillating` when the valve command u or the
contact force Gf keeps a high-frequency rms (band 2 Hz to the Nyquist rate, 167 Hz at Ts = 3 ms)
above its threshold (0.05 of full command; 50 N) for 1 s where the reference is steady-ish (not
in or just after a path segment shorter than 1 s) and, for the force, in contact away from
touch-down and lift-off. `valve_hf_rms` (worst valve; `valve_hf_rms_each`) and `force_hf_rms_N`
are those sustained levels; `oscillation_hz` the dominant frequency of the one that flagged.
"""
from __future__ import annotations

import io
import json
import math

import numpy as np

from ..output_paths import atomic_write
from . import oscillation

EPISODE_GAP = 0.05   # s: shorter losses of contact (bounces) do not start a new episode

# the numbers and flags of summary.json, one value each: what a study (vdcgen sweep) may plot
METRICS = ("simulated_s", "finite", "controller_faults", "surface_y_m", "force_filter_hz", "noise",
           "payload_mass_kg", "contact_stiffness_N_per_m", "Ts_s", "substep_s", "delay_samples",
           "max_x_error_m", "max_cartesian_error_m", "max_y_error_free_m", "max_valve_command",
           "valve_saturated_fraction", "oscillating", "oscillation_hz", "valve_hf_rms", "force_hf_rms_N",
           "contact_episodes", "contact_bounces", "first_contact_s", "collision_speed_mps",
           "peak_contact_force_N", "max_force_deviation_N", "rms_force_deviation_N", "max_force_deviation_t_s",
           "max_force_estimate_error_N", "steady_contact_force_N", "target_contact_force_N",
           "settle_error_frac", "overshoot_frac", "realtime_factor", "wall_s")


def _contact_mask(rec):
    return rec["F_env"][:, 1] > 0.0


def contact_episodes(t, contact, gap: float = EPISODE_GAP) -> list[tuple[int, int]]:
    """[(first, last)] sample indices of the contact episodes (inclusive), bounces merged."""
    idx = np.flatnonzero(contact)
    if idx.size == 0:
        return []
    eps = [[idx[0], idx[0]]]
    for i in idx[1:]:
        if t[i] - t[eps[-1][1]] <= gap:
            eps[-1][1] = i
        else:
            eps.append([i, i])
    return [(int(a), int(b)) for a, b in eps]


def force_window(t, contact, delay: float) -> np.ndarray:
    """Boolean mask of the (P-40) window (module docstring)."""
    win = np.zeros(len(t), bool)
    for a, b in contact_episodes(t, contact):
        win[a:b + 1] = t[a:b + 1] >= t[a] + delay
    return win & contact


def oscillation_keys(rec: dict, scenario, Ts: float, episodes) -> dict:
    """`oscillating` and the high-frequency rms of u and Gf (vdcgen.sim.oscillation): the valves
    where the reference is steady-ish, the force there too and in settled contact."""
    steady = oscillation.steady_reference(rec["t"], scenario.segments)
    in_contact = steady & oscillation.settled_contact(rec["t"], episodes)
    return oscillation.detect(Ts, rec["u"], rec["Gf"][:, 1], steady, in_contact)


def analyse(rec: dict, info: dict, scenario) -> dict:
    t = rec["t"]
    Ts = info["Ts"]
    D = np.array(info["D_d"], float)
    K = np.array(info["K_d"], float)
    e = rec["chi_d"] - rec["p"]
    de = rec["dchi_d"] - rec["v"]
    f_pred = de @ D.T + e @ K.T                      # (P-40), both axes
    Gf = -rec["F_env"]
    rec["f_pred"] = f_pred
    rec["Gf"] = Gf
    contact = _contact_mask(rec)
    s = {"scenario": scenario.name, "description": scenario.description,
         "simulated_s": float(t[-1]), "finite": bool(info["finite"] and all(
             np.all(np.isfinite(v)) for v in rec.values())),
         "controller_faults": int(np.count_nonzero(rec["fault"])),
         "surface_y_m": scenario.surface, "controller_force": info["controller_force"],
         "force_filter_hz": info.get("force_filter_hz"), "force_filter_type": info.get("force_filter_type"),
         "noise": scenario.noise, "payload_mass_kg": info["payload_mass"],
         "contact_stiffness_N_per_m": scenario.contact.get("k", 3.0e5) if scenario.surface is not None else None,
         "Ts_s": Ts, "substep_s": info["substep"], "integrator": info["integrator"],
         "backend": info.get("backend"), "delay_samples": info.get("delay_samples")}
    s["max_x_error_m"] = float(np.max(np.abs(e[:, 0])))
    s["max_cartesian_error_m"] = float(np.max(np.linalg.norm(e, axis=1)))
    s["max_y_error_free_m"] = float(np.max(np.abs(e[~contact, 1]))) if np.any(~contact) else None
    s["max_valve_command"] = float(np.max(np.abs(rec["u"])))
    s["valve_saturated_fraction"] = float(np.mean(np.any(np.abs(rec["u"]) >= 0.999, axis=1)))
    s["pressure_range_Pa"] = [float(min(rec["pa"].min(), rec["pb"].min())),
                              float(max(rec["pa"].max(), rec["pb"].max()))]
    eps = contact_episodes(t, contact)
    s.update(oscillation_keys(rec, scenario, Ts, eps))
    s["contact_episodes"] = len(eps)
    s["contact_bounces"] = int(np.sum(np.diff(contact.astype(int)) == 1) + (1 if contact[0] else 0)) - len(eps)
    if eps:
        i0 = eps[0][0]
        s["first_contact_s"] = float(t[i0])
        s["collision_speed_mps"] = float(rec["v"][i0 - 1 if i0 > 0 else 0, 1])
        s["peak_contact_force_N"] = float(np.min(Gf[:, 1]))          # most negative = hardest push
        win = force_window(t, contact, scenario.force_window_delay)
        s["force_window_s"] = [[float(t[a] + scenario.force_window_delay), float(t[b])] for a, b in eps
                               if t[b] >= t[a] + scenario.force_window_delay]
        if np.any(win):
            dev = Gf[win, 1] - f_pred[win, 1]
            s["max_force_deviation_N"] = float(np.max(np.abs(dev)))
            s["rms_force_deviation_N"] = float(np.sqrt(np.mean(dev ** 2)))
            s["max_force_deviation_t_s"] = float(t[win][int(np.argmax(np.abs(dev)))])
            # the estimate the controller used vs the true force (only meaningful when estimated)
            s["max_force_estimate_error_N"] = float(np.max(np.abs(rec["Gf_used"][win, 1] - Gf[win, 1])))
        else:
            s["max_force_deviation_N"] = None
        a, b = eps[0]
        tail = (t >= t[b] - 0.5) & (np.arange(len(t)) <= b) & contact
        s["steady_contact_force_N"] = float(np.mean(Gf[tail, 1]))
        y_end = scenario.desired(float(t[-1]))[0][1]
        pen = scenario.surface - y_end if scenario.surface is not None else 0.0
        if pen > 0:
            k_env = float(scenario.contact.get("k", 3.0e5))
            target = float(K[1, 1] * k_env / (K[1, 1] + k_env) * pen)   # (P-30) against the environment's spring
            s["target_contact_force_N"] = -target
            s["settle_error_frac"] = float(abs(s["steady_contact_force_N"]) / target - 1.0)
            s["overshoot_frac"] = float(abs(s["peak_contact_force_N"]) / target - 1.0)
    else:
        s.update(first_contact_s=None, collision_speed_mps=None, peak_contact_force_N=0.0,
                 steady_contact_force_N=0.0, max_force_deviation_N=None)
    s["realtime_factor"] = float(t[-1] / info["wall_s"]) if info["wall_s"] > 0 else None
    s["wall_s"] = float(info["wall_s"])
    return s


def strict(v):
    """A summary as strict-JSON data: NaN and ±inf become None (null), numpy scalars and arrays
    become Python numbers and lists. A run that went non-finite says so in "finite": false."""
    if isinstance(v, dict):
        return {str(k): strict(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [strict(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


def json_text(summary: dict) -> str:
    """summary.json: strict JSON (RFC 8259 has no NaN), whatever the run produced."""
    return json.dumps(strict(summary), indent=2, allow_nan=False)


def save_timeseries(rec: dict, path):
    buf = io.BytesIO()
    np.savez_compressed(buf, **rec)
    atomic_write(path, buf.getvalue())
