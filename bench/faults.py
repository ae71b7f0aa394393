"""Issue 20's fault cases in the closed loop: every shipped fault scenario (specs/scenarios/faults/)
against its fault-free twin (the same scenario without `sensor_faults` and `retune`), on the rig.

Per case (the scenario's first injected event; vdcgen.sim.response for the summary's fields):

- `du`: the largest |Δu| (change of the computed valve command between consecutive samples, either
  valve) over the fault's samples and the sample after it (a retune: its first sample); target ≤ 0.1;
- `cartesian_diff_m`: the largest ‖χ − χ_twin‖ on the task axes from the event to the end of the
  run (the same path and noise, so the distance between the two tools); target ≤ 5 mm for the
  dropouts;
- `peak_force_N` against `twin_peak_force_N` (the most negative normal contact force of each run),
  `peak_force_change`: their relative difference; target within 10 % for the dropouts;
- `response`: what the controller did: `fault bit` (the bits it reported within the event and 1 s
  after it), `refused` (PARAMS_INVALID on a retune), `held` (its command within 0.01 of the twin's
  over the fault's samples and the one after it: the reading made no difference), else `none`;
- `unexplained_fault_samples`: faulted samples nothing injected explains (`vdcgen simulate` exits 1).

Writes bench/faults.json and bench/faults.md (the table). Run: `python -m bench.faults` or
`python -m bench --only faults`; `--cases glitch-pa dropout-q-50` runs a few.
"""
from __future__ import annotations

import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np                                     # noqa: E402

from vdcgen.resources import FAULT_SCENARIOS_DIR, SPECS_DIR  # noqa: E402
from vdcgen.sim.api import _simulate                   # noqa: E402
from vdcgen.sim.scenario import load_scenario         # noqa: E402

HERE = Path(__file__).resolve().parent
RESULTS, TABLE = HERE / "faults.json", HERE / "faults.md"
SPEC = SPECS_DIR / "hydraulic_2dof.yaml"
SET = FAULT_SCENARIOS_DIR.name
DU_MAX, CARTESIAN_MAX, FORCE_CHANGE_MAX, HELD = 0.1, 5e-3, 0.10, 0.01


def cases() -> list[str]:
    return sorted(p.stem for p in FAULT_SCENARIOS_DIR.glob("*.yaml"))


def twin_of(sc):
    """The scenario without its injections (the fault-free run), and a key shared by equal twins."""
    twin = dataclasses.replace(sc, name=f"{sc.name}-twin", description="fault-free twin", sensor_faults=(),
                               retunes=(), file=None)
    return twin, repr(dataclasses.replace(twin, name="", lines={}))


def _run(sc, work: Path):
    rec, s, _ = _simulate(SPEC, sc, work / sc.name, lambda *a: None, plots=False, force=True)
    return rec, s


def compare(name: str, rec, s, trec, ts) -> dict:
    """One case's row (module docstring)."""
    ev = s["injections"][0]
    k0, k1 = ev["first_sample"], ev["first_sample"] + ev["samples"]
    lin = [k for k, a in enumerate(s["axes"]) if a in "xyz"]
    n = min(len(rec["t"]), len(trec["t"]))
    diff = np.linalg.norm(rec["e"][k0:n, lin] - trec["e"][k0:n, lin], axis=1)
    u_gap = float(np.max(np.abs(rec["u"][k0:k1 + 1] - trec["u"][k0:k1 + 1])))
    bits = ev["fault_bits"]
    if ev["kind"] == "retune" and "PARAMS_INVALID" in bits:
        response = "refused"
    elif bits:
        response = "fault bit: " + ", ".join(bits) + (f" (held {ev['held_samples']} samples first)"
                                                      if ev.get("held_samples") else "")
    elif ev["kind"] == "retune":
        response = "blended"
    elif ev.get("held_samples") or u_gap <= HELD:
        response = f"held ({ev.get('held_samples', 0)} samples)"
    else:
        response = "none"
    peak, tpeak = s["peak_contact_force_N"], ts["peak_contact_force_N"]
    change = abs(peak / tpeak - 1.0) if tpeak else None
    du = s["max_injection_du"]
    dropout = name.startswith("dropout")
    row = {"case": name, "event": ev["label"], "kind": ev["kind"], "t_s": ev["t_s"], "du": du,
           "du_each": np.max([ev[k]["each"] for k in ("du_during", "du_sample_after") if ev.get(k)], axis=0).tolist(),
           "u_gap_to_twin": u_gap, "cartesian_diff_m": float(diff.max()) if diff.size else None,
           "max_cartesian_error_m": ev["max_cartesian_error_m"], "peak_force_N": peak, "twin_peak_force_N": tpeak,
           "peak_force_change": change, "response": response, "faulted_samples": ev["faulted_samples"],
           "fault_bits": bits, "unexplained_fault_samples": s["unexplained_fault_samples"],
           "finite": s["finite"] and ts["finite"]}
    row["met"] = {"du": du is not None and du <= DU_MAX}
    if dropout:
        row["met"]["cartesian"] = row["cartesian_diff_m"] is not None and row["cartesian_diff_m"] <= CARTESIAN_MAX
        row["met"]["peak_force"] = change is None or change <= FORCE_CHANGE_MAX
    row["met"]["bit_held_or_refused"] = response != "none"
    return row


def run(names=None, progress=print) -> dict:
    names = names or cases()
    rows, twins, t0 = [], {}, time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vdcgen-bench-faults-") as tmp:
        work = Path(tmp)
        for name in names:
            sc = load_scenario(f"{SET}/{name}", SPEC)
            twin, key = twin_of(sc)
            if key not in twins:
                progress(f"  fault-free twin of {name} ...")
                twins[key] = _run(twin, work)
            progress(f"  {name} ...")
            rec, s = _run(sc, work)
            rows.append(compare(name, rec, s, *twins[key]))
    held = sum(all(r["met"].values()) for r in rows)
    return {"spec": SPEC.name, "cases": rows, "tried": len(rows), "all_targets_met": held,
            "targets": {"du_max": DU_MAX, "cartesian_diff_max_m": CARTESIAN_MAX,
                        "peak_force_change_max": FORCE_CHANGE_MAX, "held_u_gap": HELD},
            "twins": len(twins), "wall_s": time.perf_counter() - t0}


def _f(v, scale=1.0, nd=1):
    return "—" if v is None else f"{v * scale:.{nd}f}"


def table(res: dict) -> str:
    def mark(r, k):
        return "" if k not in r["met"] else (" ✓" if r["met"][k] else " ✗")
    lines = ["| case | injected | max \\|Δu\\| fault + next sample (lift, tilt) | Cart. diff to fault-free [mm] "
             "| peak Gf_y [N] (fault-free) | response | unexplained faulted samples |",
             "|---|---|---|---|---|---|---|"]
    for r in res["cases"]:
        each = ", ".join(f"{v:.3f}" for v in r["du_each"])
        change = "" if r["peak_force_change"] is None else f", {100 * r['peak_force_change']:.0f} %"
        lines.append(f"| {r['case']} | {r['event']} at {r['t_s']:g} s | {_f(r['du'], 1, 3)} ({each}){mark(r, 'du')} "
                     f"| {_f(r['cartesian_diff_m'], 1e3)}{mark(r, 'cartesian')} "
                     f"| {_f(r['peak_force_N'], 1, 0)} ({_f(r['twin_peak_force_N'], 1, 0)}{change}){mark(r, 'peak_force')} "
                     f"| {r['response']}{mark(r, 'bit_held_or_refused')} | {r['unexplained_fault_samples']} |")
    lines += ["", f"{res['all_targets_met']} of {res['tried']} cases meet every target that applies "
              f"(|Δu| ≤ {DU_MAX}; dropouts: within {CARTESIAN_MAX * 1e3:g} mm and {FORCE_CHANGE_MAX:.0%} of the "
              f"fault-free run; a fault bit, a held value or a refusal). {res['twins']} fault-free twins, "
              f"{res['wall_s']:.0f} s."]
    return "\n".join(lines)


def save(res: dict) -> None:
    RESULTS.write_text(json.dumps(res, indent=2, allow_nan=False) + "\n")
    TABLE.write_text("# bench/faults.py: issue 20's fault cases on the rig\n\n" + table(res) + "\n")


def main(argv=None) -> int:
    from bench import part
    return part.main(sys.modules[__name__], argv, choices=cases(), help="run only these cases")


if __name__ == "__main__":
    raise SystemExit(main())
