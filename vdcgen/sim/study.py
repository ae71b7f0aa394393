"""The paper's result against the environment's stiffness: the (P-40) deviation and the X error of
the three target-impedance cases at several contact stiffnesses k, with the paper's controller
(no force filter) beside vdcgen's (the shipped scenarios' filter), and the largest stable k of the
linearised loop (vdcgen zwidth) for each. `make demo` writes it into the report."""
from __future__ import annotations

import dataclasses
import json

from .scenario import load_scenario

CASES = ("impedance-1", "impedance-2", "impedance-3")
STIFFNESSES = (1.0e4, 3.0e4, 1.0e5, 3.0e5, 1.0e6)
CONTROLLERS = {"paper": "no force filter: (P-31) fed the measured force",
               "vdcgen": "the shipped scenarios' force filter"}


def variant(name: str, k: float, controller: str):
    """Scenario `name` at contact stiffness k, with the paper's controller or the shipped one."""
    sc = load_scenario(name)
    ov = json.loads(json.dumps(sc.spec_overrides))
    if controller == "paper":
        ov.setdefault("contact", {})["force_filter"] = None
    return dataclasses.replace(sc, name=f"{name}-k{k:.0e}-{controller}", contact={**sc.contact, "k": k},
                               spec_overrides=ov)


def run_study(spec_path, gen_dir, progress=print) -> dict:
    """{case: {controller: {k: figures}}} and {case: k_max_stable} (the shipped controller)."""
    from ..analysis.case import load_case
    from ..analysis.zwidth import k_grid, zwidth_map
    from .loop import run
    from .summary import analyse
    rows = {}
    for case in CASES:
        for controller in CONTROLLERS:
            for k in STIFFNESSES:
                sc = variant(case, k, controller)
                rec, info = run(spec_path, sc, gen_dir, lambda *a: None)
                s = analyse(rec, info, sc)
                rows.setdefault(case, {}).setdefault(controller, {})[f"{k:.0e}"] = {
                    "max_force_deviation_N": s.get("max_force_deviation_N"),
                    "max_x_error_m": s.get("max_x_error_m"), "oscillating": s.get("oscillating"),
                    "finite": s.get("finite")}
                progress(f"  study: {sc.name}: (P-40) {s.get('max_force_deviation_N') or 0:.0f} N, "
                         f"X {s['max_x_error_m'] * 1e3:.2f} mm{', oscillating' if s.get('oscillating') else ''}")
    k_max = {}
    for case in CASES:
        m = zwidth_map(load_case(spec_path, case), k_grid(), None, 0, lambda *a: None)
        k_max[case] = m.boundary.k_max_stable
        progress(f"  study: {case}: the linearised loop is stable up to k = {_k(k_max[case])} N/m")
    return {"stiffnesses": list(STIFFNESSES), "controllers": CONTROLLERS, "cases": rows, "k_max_stable_N_per_m": k_max}


def _k(k) -> str:
    return "unstable at every k" if k is None else f"{k:.3g}"


def study_markdown(study: dict) -> list[str]:
    """The report's table: deviation / X error per case, k and controller."""
    ks = [f"{k:.0e}" for k in study["stiffnesses"]]
    lines = ["## The paper's result against the contact stiffness", "",
             "Max (P-40) deviation [N] / max X error [mm] in the (P-40) window; *osc.* marks a sustained "
             "oscillation. *paper*: " + study["controllers"]["paper"] + "; *vdcgen*: "
             + study["controllers"]["vdcgen"] + ". Targets: < 100 N at k = 1e5, < 170 N at 3e5 (the paper's "
             "136 / 170 / 146 N), X < 4 mm.", "",
             "| case | controller | " + " | ".join(f"k = {k}" for k in ks) + " | k_max stable (vdcgen) |",
             "|---|---|" + "---|" * len(ks) + "---|"]
    for case, by_ctl in study["cases"].items():
        for ctl, by_k in by_ctl.items():
            cells = []
            for k in ks:
                r = by_k[k]
                dev = r["max_force_deviation_N"]
                cell = "—" if dev is None else f"{dev:.0f} / {r['max_x_error_m'] * 1e3:.1f}"
                cells.append(cell + (" *osc.*" if r["oscillating"] else ""))
            kmax = study["k_max_stable_N_per_m"][case]
            lines.append(f"| {case} | {ctl} | " + " | ".join(cells) + f" | {_k(kmax) if ctl == 'vdcgen' else ''} |")
    return lines + [""]
