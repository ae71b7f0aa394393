"""Growth exponents and crossovers: least squares of log y on log N."""
from __future__ import annotations

import math

import numpy as np


def fit_exponent(ns, ys) -> dict | None:
    """Least squares of log y = log c + p log N; returns {"exponent": p, "coefficient": c, "points": k}."""
    pts = [(float(n), float(y)) for n, y in zip(ns, ys) if y is not None and y > 0]
    if len(pts) < 2:
        return None
    x = np.log([p[0] for p in pts])
    y = np.log([p[1] for p in pts])
    p, logc = np.polyfit(x, y, 1)
    return {"exponent": float(p), "coefficient": float(math.exp(logc)), "points": len(pts)}


def crossover(ns, lag, vdc) -> dict:
    """First N where the Lagrangian form costs more than the VDC step (measured), and the N where
    the fitted power laws cross."""
    first = next((n for n, a, b in zip(ns, lag, vdc) if a is not None and b is not None and a > b), None)
    fa, fb = fit_exponent(ns, lag), fit_exponent(ns, vdc)
    fitted = None
    if fa and fb and fa["exponent"] != fb["exponent"]:
        fitted = (fb["coefficient"] / fa["coefficient"]) ** (1.0 / (fa["exponent"] - fb["exponent"]))
    return {"first_measured_n_lagrangian_slower": first, "fitted_crossover_n": fitted}


VDC_FITS = {   # fit key → measured key of a VDC row
    "vdc_controller_step_instructions": "controller_step_instructions",
    "vdc_controller_step_ns": "controller_step_ns",
    "vdc_inverse_dynamics_instructions": "inverse_dynamics_instructions",
    "vdc_inverse_dynamics_ns": "inverse_dynamics_ns",
    "vdc_codegen_s": "codegen_s",
    "vdc_c_compile_s": "c_compile_s",
    "pinocchio_rnea_python_ns": "pinocchio_rnea_python_ns",
}
LAGRANGIAN_FITS = {   # fit key → measured key of a finished Lagrangian row
    "lagrangian_instructions": "instructions",
    "lagrangian_ns": "ns",
    "lagrangian_codegen_s": "codegen_s",
    "lagrangian_c_compile_s": "c_compile_s",
}


def fits(vdc: list[dict], lagrangian: list[dict]) -> dict:
    """Every growth exponent of the scaling study."""
    nsv, nsl = [r["n"] for r in vdc], [r["n"] for r in lagrangian]
    out = {k: fit_exponent(nsv, [r[m] for r in vdc]) for k, m in VDC_FITS.items()}
    out.update({k: fit_exponent(nsl, [r[m] for r in lagrangian]) for k, m in LAGRANGIAN_FITS.items()})
    return out


def crossovers(vdc: list[dict], lagrangian: list[dict]) -> dict:
    """Where the Lagrangian form's time and instructions overtake the VDC step and inverse dynamics."""
    by_n = {r["n"]: r for r in vdc}
    nsl = [r["n"] for r in lagrangian]
    out = {}
    for kind, lag_key, vdc_suffix in (("time", "ns", "ns"), ("instructions", "instructions", "instructions")):
        for what in ("controller_step", "inverse_dynamics"):
            out[f"{kind}_vs_{what}"] = crossover(nsl, [r[lag_key] for r in lagrangian],
                                                 [by_n[n][f"{what}_{vdc_suffix}"] for n in nsl])
    return out


def linear_fit(ns, ys) -> dict | None:
    """y = a + b N by least squares: {"intercept_ns": a, "ns_per_dof": b} (the Pinocchio time
    carries a constant per-call cost, the Python binding, that this shows)."""
    if len(ns) < 2:
        return None
    b, a = np.polyfit(ns, ys, 1)
    return {"intercept_ns": float(a), "ns_per_dof": float(b)}
