"""Summary numbers of one run (summary.json) and the time-series file (timeseries.npz).

Sign convention: the paper's force Gf is the force the MANIPULATOR exerts on the environment,
Gf = −F_env on the task axes. Along the contact plane's normal n (out of the surface), the normal
force is Gf_n = Gf·n: negative when pressing (the paper's −2.8 kN pressing down on the rig).

Task errors: e = χ_d − χ of the plant's own frame, per task axis; a rotational axis by the SO(3)
logarithm of R_d Rᵀ (vdcgen.sim.preflight.task_error), never a difference of angles.
`max_orientation_error_rad` is the largest angle of the orientation error on the task's
rotational axes (null without them).

(P-40): the force the target impedance (P-30) predicts, on every task axis,
    f_pred = D_d (χ̇_d − χ̇) + K_d (χ_d − χ) + Gf_d.
Its deviation from the true contact force is evaluated along the normal, Gf_n − f_pred,n (with
the normal's components on the task axes), over the CONTACT WINDOW. A contact EPISODE is a run of
samples in contact; episodes separated by less than `EPISODE_GAP` (50 ms, a bounce) are one
episode, and the samples of the gap count as out of contact. The window is every in-contact
sample at least `force_window_delay` (default 0.5 s) after the start of its episode: the impact
transient of each touch-down is excluded, everything after it (pressing, sliding, unloading up
to lift-off) is included. Before contact the prediction is not a contact force.

The pressing plateau `steady_contact_force_N`: the MEDIAN of Gf_n over the HOLD, the samples of
the first episode's window at which the desired path is at rest (χ̇_d = 0); a path that never
rests in contact takes the whole window of the first episode, and a contact shorter than the
window delay the whole episode. So the unloading of a lift-off does not pull it down.

Collision targets (issue #5): with the desired path's penetration δ_d = (p0 − χ_d,end)·n, the
target force is the (P-30) equilibrium against the environment's spring k (the impedance and
the surface in series), K_n k/(K_n + k)·δ_d with K_n = nᵀ K_d n, which tends to K_n·δ_d for a
rigid surface. `settle_error_frac` = |steady| / target − 1, `overshoot_frac` = |peak| / target − 1.

Limits: `limit_violations` names every joint that left its limits, with its largest excursion
beyond them, when and at which limit; `max_limit_excursion` is the largest (0: none). The plant's
end stops (E-37) push back there.

Oscillation (issue 11, vdcgen.sim.oscillation): `oscillating` when the actuator commands (the
valve command of a cylinder; the torque command over its effort limit for an ideal actuator) or
the normal force keep a high-frequency rms (band 2 Hz to the Nyquist rate) above its threshold
(0.05 of full command; 50 N) for 1 s where the reference is steady-ish (not in or just after a
path segment shorter than 1 s) and, for the force, in contact away from touch-down and lift-off.
`valve_hf_rms` (worst actuator; `valve_hf_rms_each`) and `force_hf_rms_N` are those sustained
levels; `oscillation_hz` the dominant frequency of the one that flagged.
"""
from __future__ import annotations

import io
import json
import math

import numpy as np

from ..output_paths import atomic_write
from . import oscillation, response
from .impedance_fit import rendered_impedance
from .loop import task_force_rows
from .path import rotational_axes
from .preflight import task_error

EPISODE_GAP = 0.05   # s: shorter losses of contact (bounces) do not start a new episode
REST = 1e-12         # |χ̇_d| below this: the path is at rest

# the numbers and flags of summary.json, one value each (null where they do not apply): what a
# study (vdcgen sweep) may plot. The lists and mappings (axes, plane, pressure_range_Pa,
# limit_violations, ...) are not among them.
METRICS = ("simulated_s", "finite", "controller_faults", "surface_y_m", "force_filter_hz", "dither_hz", "noise",
           "payload_mass_kg", "contact_stiffness_N_per_m", "Ts_s", "substep_s", "delay_samples",
           "max_x_error_m", "max_cartesian_error_m", "max_orientation_error_rad", "max_tangential_error_m",
           "max_normal_error_free_m", "max_valve_command", "valve_saturated_fraction", "max_effort_fraction",
           "effort_saturated_fraction", "max_limit_excursion", "oscillating", "oscillation_hz", "valve_hf_rms",
           "force_hf_rms_N", "contact_episodes", "contact_bounces", "first_contact_s", "collision_speed_mps",
           "peak_contact_force_N", "max_force_deviation_N", "rms_force_deviation_N", "max_force_deviation_t_s",
           "max_force_deviation_sensed_N", "rms_force_deviation_sensed_N",
           "max_force_estimate_error_N", "steady_contact_force_N", "plateau_prediction_N", "target_contact_force_N",
           "settle_error_frac", "overshoot_frac", "realtime_factor", "wall_s", "unexplained_fault_samples",
           "max_injection_du", "stiffest_rate_per_s", "stiff_h_lambda")
# the text of summary.json, and its lists and mappings (null where they do not apply)
TEXT = ("scenario", "description", "controller_real", "controller_force", "force_filter_type", "integrator", "backend",
        "loop", "stiffest_state")
NESTED = ("axes", "plane", "pressure_range_Pa", "limit_violations", "valve_hf_rms_each", "oscillation_band_hz",
          "force_window_s", "injections", "unexplained_faults", "rendered_impedance")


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


def task_signals(rec: dict, info: dict) -> dict:
    """e, ė, Gf, f_pred on the task axes, and the normal n on them (module docstring); stored in rec."""
    axes, N = info["axes"], len(rec["t"])
    if rotational_axes(axes):          # the SO(3) logarithm, sample by sample
        R = np.transpose(rec["R"].reshape(-1, 3, 3), (0, 2, 1))       # stored column-major
        e = np.array([task_error(axes, c, p, r) for c, p, r in zip(rec["chi_d"], rec["p"], R)]).reshape(N, -1)
    else:                              # task_error of every sample at once: the same subtractions
        e = rec["chi_d"] - rec["p"][:, ["xyz".index(a) for a in axes]]
    rows = ["x", "y", "z", "rx", "ry", "rz"]
    v = rec["v"][:, [rows.index(a) for a in axes]]
    de = rec["dchi_d"] - v
    D, K = (np.array(info[k], float) for k in ("D_d", "K_d"))
    Gf = np.zeros((N, len(axes)))      # task_force of every sample: −F_env on the linear axes
    for i, j in task_force_rows(axes):
        Gf[:, i] = -rec["F_env"][:, j]
    rec["e"], rec["Gf"] = e, Gf
    rec["f_pred"] = de @ D.T + e @ K.T + rec["f_d"]                                # (P-40), every axis
    normal = np.array(info["plane"]["normal"]) if info.get("plane") else None
    n_task = np.array([normal["xyz".index(a)] if a in "xyz" else 0.0 for a in axes]) if normal is not None else None
    return {"axes": axes, "normal": normal, "n_task": n_task, "K": K, "de": de}


def _normal_force(rec, sig) -> np.ndarray:
    """Gf_n = Gf·n on the task axes (0 without a plane)."""
    return rec["Gf"] @ sig["n_task"] if sig["n_task"] is not None else np.zeros(len(rec["t"]))


def error_keys(rec, sig, contact) -> dict:
    """The tracking errors (module docstring)."""
    axes, e = sig["axes"], rec["e"]
    lin = [k for k, a in enumerate(axes) if a in "xyz"]
    rot = [k for k, a in enumerate(axes) if a not in "xyz"]
    out = {"max_x_error_m": float(np.max(np.abs(e[:, axes.index("x")]))) if "x" in axes else None,
           "max_cartesian_error_m": float(np.max(np.linalg.norm(e[:, lin], axis=1))) if lin else None,
           "max_orientation_error_rad": float(np.max(np.linalg.norm(e[:, rot], axis=1))) if rot else None,
           "max_tangential_error_m": None, "max_normal_error_free_m": None}
    if sig["n_task"] is not None and lin:
        en = e @ sig["n_task"]
        tangential = e[:, lin] - np.outer(en, sig["n_task"][lin])
        out["max_tangential_error_m"] = float(np.max(np.linalg.norm(tangential, axis=1)))
        out["max_normal_error_free_m"] = float(np.max(np.abs(en[~contact]))) if np.any(~contact) else None
    return out


def actuator_keys(rec, info) -> dict:
    """Valve commands and pressures of the hydraulic actuators, commanded effort of the ideal actuators."""
    cyl = [k for k in range(len(info["actuators"])) if info["actuators"][k] in info["hydraulic"]]
    ideal = [k for k in range(len(info["actuators"])) if k not in cyl]
    u = rec["u"]
    out = {"max_valve_command": None, "valve_saturated_fraction": None, "pressure_range_Pa": None,
           "max_effort_fraction": None, "effort_saturated_fraction": None}
    if cyl:
        out["max_valve_command"] = float(np.max(np.abs(u[:, cyl])))
        out["valve_saturated_fraction"] = float(np.mean(np.any(np.abs(u[:, cyl]) >= 0.999, axis=1)))
        out["pressure_range_Pa"] = [float(min(rec["pa"].min(), rec["pb"].min())),
                                    float(max(rec["pa"].max(), rec["pb"].max()))]
    limited = [k for k in ideal if info["effort_limits"][k] is not None]
    if limited:
        frac = np.abs(u[:, limited]) / np.array([info["effort_limits"][k] for k in limited])
        out["max_effort_fraction"] = float(np.max(frac))
        out["effort_saturated_fraction"] = float(np.mean(np.any(frac >= 0.999, axis=1)))
    return out


def commands_as_fractions(rec, info) -> np.ndarray:
    """Every actuator command as a fraction of its full command (a valve's u; an ideal actuator's
    torque over its effort limit, or as it is without one): what oscillation measures."""
    lim = [1.0 if lim is None else lim for lim in info["effort_limits"]]
    return rec["u"] / np.array(lim)


def limit_keys(rec, info) -> dict:
    """`limit_violations` (joints that left their limits) and `max_limit_excursion` (module docstring)."""
    out, worst = {}, 0.0
    for k, (name, (lo, hi)) in enumerate(zip(info["joints"], info["joint_limits"])):
        if lo is None:
            continue
        q = rec["q"][:, k]
        over, under = q - hi, lo - q
        ex = np.maximum(over, under)
        i = int(np.argmax(ex))
        if ex[i] > 0:
            out[name] = {"excursion": float(ex[i]), "t_s": float(rec["t"][i]),
                         "limit": "upper" if over[i] > under[i] else "lower", "at": float(hi if over[i] > under[i] else lo)}
            worst = max(worst, float(ex[i]))
    return {"limit_violations": out, "max_limit_excursion": worst}


def plateau(t, Gf_n, rest, episode, window) -> float:
    """The median of Gf_n over the hold of the first episode (module docstring)."""
    a, b = episode
    idx = np.arange(len(t))
    inside = (idx >= a) & (idx <= b)
    for mask in (inside & window & rest, inside & window, inside):
        if np.any(mask):
            return float(np.median(Gf_n[mask]))
    return 0.0


def contact_keys(rec, sig, scenario, eps, contact) -> dict:
    """Touch-down, forces, the (P-40) deviation along the normal and the collision target."""
    t, f_n = rec["t"], _normal_force(rec, sig)
    if not eps:
        return dict(first_contact_s=None, collision_speed_mps=None, peak_contact_force_N=0.0,
                    steady_contact_force_N=0.0, max_force_deviation_N=None, max_force_deviation_sensed_N=None)
    i0 = eps[0][0]
    s = {"first_contact_s": float(t[i0]),
         "collision_speed_mps": float(rec["v"][max(i0 - 1, 0), :3] @ sig["normal"]),
         "peak_contact_force_N": float(np.min(f_n))}            # most negative = hardest push
    win = force_window(t, contact, scenario.force_window_delay)
    s["force_window_s"] = [[float(t[a] + scenario.force_window_delay), float(t[b])] for a, b in eps
                           if t[b] >= t[a] + scenario.force_window_delay]
    s["max_force_deviation_N"] = s["max_force_deviation_sensed_N"] = None
    if np.any(win):
        dev = f_n[win] - rec["f_pred"][win] @ sig["n_task"]
        s["max_force_deviation_N"] = float(np.max(np.abs(dev)))
        s["rms_force_deviation_N"] = float(np.sqrt(np.mean(dev ** 2)))
        s["max_force_deviation_t_s"] = float(t[win][int(np.argmax(np.abs(dev)))])
        # the paper's metric: the force the controller used (sensed or estimated) against (P-40)   (P-40)
        sensed = (rec["Gf_used"][win] - rec["f_pred"][win]) @ sig["n_task"]
        s["max_force_deviation_sensed_N"] = float(np.max(np.abs(sensed)))
        s["rms_force_deviation_sensed_N"] = float(np.sqrt(np.mean(sensed ** 2)))
        # the estimate the controller used vs the true force (only meaningful when estimated)
        s["max_force_estimate_error_N"] = float(np.max(np.abs((rec["Gf_used"][win] - rec["Gf"][win]) @ sig["n_task"])))
    rest = np.linalg.norm(rec["dchi_d"], axis=1) <= REST
    s["steady_contact_force_N"] = plateau(t, f_n, rest, eps[0], win)
    # the (P-30) force of the same hold: the (P-40) prediction's plateau
    s["plateau_prediction_N"] = plateau(t, rec["f_pred"] @ sig["n_task"], rest, eps[0], win)
    s.update(collision_target(scenario, sig, s))
    return s


def collision_target(scenario, sig, s) -> dict:
    """The (P-30) equilibrium against the surface's spring, for a path that ends inside it."""
    lin = [k for k, a in enumerate(sig["axes"]) if a in "xyz"]
    end = scenario.desired(float("inf"))[0]
    point = scenario.plane.point
    pen = float(sum(sig["n_task"][k] * (point["xyz".index(sig["axes"][k])] - end[k]) for k in lin))
    if pen <= 0:
        return {}
    k_env = float(scenario.contact.get("k", 3.0e5))
    K_n = float(sig["n_task"] @ sig["K"] @ sig["n_task"])
    target = K_n * k_env / (K_n + k_env) * pen                     # (P-30) against the environment's spring
    return {"target_contact_force_N": -target,
            "settle_error_frac": float(abs(s["steady_contact_force_N"]) / target - 1.0),
            "overshoot_frac": float(abs(s["peak_contact_force_N"]) / target - 1.0)}


def analyse(rec: dict, info: dict, scenario) -> dict:
    t, Ts = rec["t"], info["Ts"]
    sig = task_signals(rec, info)
    f_n = _normal_force(rec, sig)
    contact = (rec["F_env"] @ sig["normal"] > 0.0) if sig["normal"] is not None else np.zeros(len(t), bool)
    plane = info.get("plane")
    s = {"scenario": scenario.name, "description": scenario.description,
         "simulated_s": float(t[-1]), "finite": bool(info["finite"] and all(
             np.all(np.isfinite(v)) for k, v in rec.items() if not k.startswith("sensed_"))),
         "controller_faults": int(np.count_nonzero(rec["fault"])), "axes": info["axes"],
         "surface_y_m": scenario.surface, "plane": plane, "controller_real": info.get("controller_real", "double"),
         "controller_force": info["controller_force"],
         "force_filter_hz": info.get("force_filter_hz"), "force_filter_type": info.get("force_filter_type"),
         "dither_hz": 1.0 / (info["dither_period_samples"] * Ts) if info.get("dither_period_samples") else None,
         "noise": scenario.noise, "payload_mass_kg": info["payload_mass"],
         "contact_stiffness_N_per_m": scenario.contact.get("k", 3.0e5) if plane is not None else None,
         "Ts_s": Ts, "substep_s": info["substep"], "integrator": info["integrator"],
         "backend": info.get("backend"), "loop": info.get("loop"), "delay_samples": info.get("delay_samples"),
         **{k: info.get(k) for k in ("stiffest_rate_per_s", "stiffest_state", "stiff_h_lambda")}}
    s.update(error_keys(rec, sig, contact))
    s.update(actuator_keys(rec, info))
    s.update(limit_keys(rec, info))
    eps = contact_episodes(t, contact)
    steady = oscillation.steady_reference(t, scenario.segments)
    in_contact = steady & oscillation.settled_contact(t, eps)
    s.update(oscillation.detect(Ts, commands_as_fractions(rec, info), f_n, steady, in_contact,
                                info.get("dither_period_samples"), info.get("dither_amplitude") or 0.0))
    s["contact_episodes"] = len(eps)
    s["contact_bounces"] = int(np.sum(np.diff(contact.astype(int)) == 1) + (1 if contact[0] else 0)) - len(eps)
    s.update(contact_keys(rec, sig, scenario, eps, contact))
    s["rendered_impedance"] = rendered_impedance(rec, sig, info, force_window(t, contact, scenario.force_window_delay))
    lin = [k for k, a in enumerate(sig["axes"]) if a in "xyz"]
    cartesian = np.linalg.norm(rec["e"][:, lin], axis=1) if lin else None
    s.update(response.injection_keys(rec, info, commands_as_fractions(rec, info), cartesian))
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
