"""Summary numbers of one run (summary.json) and the time-series file (timeseries.npz).

Sign convention: the paper's force Gf is the force the MANIPULATOR exerts on the environment,
Gf = −F_env (so pressing down gives a negative Gf_y, e.g. the paper's −2.8 kN).

(P-40): the force the target impedance (P-30) predicts, with Gf_d = 0,
    f_y,pred = D_d,y (ẏ_d − ẏ) + K_d,y (y_d − y).
Its deviation from the true contact force Gf_y is evaluated over the CONTACT WINDOW: from
`force_window_delay` (default 0.5 s) after the first contact to the last sample in contact,
counting only samples in contact. (Before contact the prediction is not a contact force.)
"""
from __future__ import annotations

import numpy as np


def _contact_mask(rec):
    return rec["F_env"][:, 1] > 0.0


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
         "surface_y_m": scenario.surface, "controller_force": info["controller_force"],
         "noise": scenario.noise, "payload_mass_kg": info["payload_mass"],
         "Ts_s": Ts, "substep_s": info["substep"], "integrator": info["integrator"]}
    s["max_x_error_m"] = float(np.max(np.abs(e[:, 0])))
    s["max_y_error_free_m"] = float(np.max(np.abs(e[~contact, 1]))) if np.any(~contact) else None
    s["max_valve_command"] = float(np.max(np.abs(rec["u"])))
    s["valve_saturated_fraction"] = float(np.mean(np.any(np.abs(rec["u"]) >= 0.999, axis=1)))
    s["pressure_range_Pa"] = [float(min(rec["pa"].min(), rec["pb"].min())),
                              float(max(rec["pa"].max(), rec["pb"].max()))]
    if np.any(contact):
        i0 = int(np.argmax(contact))
        t_c = float(t[i0])
        s["first_contact_s"] = t_c
        s["collision_speed_mps"] = float(rec["v"][i0 - 1 if i0 > 0 else 0, 1])
        s["peak_contact_force_N"] = float(np.min(Gf[:, 1]))          # most negative = hardest push
        last = len(t) - 1 - int(np.argmax(contact[::-1]))
        win = (t >= t_c + scenario.force_window_delay) & (t <= t[last]) & contact
        s["force_window_s"] = [t_c + scenario.force_window_delay, float(t[last])]
        if np.any(win):
            dev = Gf[win, 1] - f_pred[win, 1]
            s["max_force_deviation_N"] = float(np.max(np.abs(dev)))
            s["rms_force_deviation_N"] = float(np.sqrt(np.mean(dev ** 2)))
            # estimate the controller used vs the true force (only meaningful when estimated)
            s["max_force_estimate_error_N"] = float(np.max(np.abs(rec["Gf_used"][win, 1] - Gf[win, 1])))
        else:
            s["max_force_deviation_N"] = None
        # steady contact force: the mean over the last 0.5 s of the first contiguous contact after
        # the path has settled (or of the run's last 0.5 s in contact)
        seg_end = i0 + int(np.argmax(~contact[i0:])) if np.any(~contact[i0:]) else len(t)
        tail = (t >= t[seg_end - 1] - 0.5) & (np.arange(len(t)) < seg_end) & contact
        s["steady_contact_force_N"] = float(np.mean(Gf[tail, 1]))
        s["contact_bounces"] = int(np.sum(np.diff(contact.astype(int)) == 1) - 1 + (1 if contact[0] else 0))
    else:
        s.update(first_contact_s=None, collision_speed_mps=None, peak_contact_force_N=0.0,
                 steady_contact_force_N=0.0, max_force_deviation_N=None)
    s["realtime_factor"] = float(t[-1] / info["wall_s"]) if info["wall_s"] > 0 else None
    s["wall_s"] = float(info["wall_s"])
    return s


def save_timeseries(rec: dict, path):
    np.savez_compressed(path, **rec)
