"""The float step's accuracy over recorded closed-loop trajectories, and the float loop against
double's targets (issue 25 item 2), on every shipped spec's main scenarios (CASES).

Per case:

1. **Record.** The scenario run with the double controller (vdcgen.sim.loop.run, the compiled
   loop): every sample's step inputs (vdcgen.sim.replay.recorded). The double step replayed on
   them carrying its own state reproduces the run's u and fault codes bit for bit (checked: a
   replay that does not is an error), and its states are the recorded state inputs.
2. **Replay.** The float build of the same controller spec on those inputs, both ways: `open`,
   each sample given the recorded (double) state input; `own`, carrying its own state (state_next
   fed back). |u_float − u_double| / full scale (a valve's 1, an ideal actuator's effort limit:
   vdcgen.sim.replay.full_scale) over every sample and command: max and rms; the samples whose
   fault codes differ. Issue 25's target: max ≤ 1e-4.
3. **Where it comes from.** Open loop: the double step on the recorded inputs with one input
   port, or one state block, rounded to float32, everything else exact: the largest |Δu| / full
   scale each causes alone (the params are left out: rounded, they fail the double step's 1e-9
   tolerance of (P-35), (P-36) and it faults). Own state: the float step given the recorded states
   but the blocks of one law (GROUPS), which it carries itself: how much their float history adds. For the
   specs whose q̈_r is a filtered difference of q̇_r over Ts ((E-24), `control.derivative:
   filtered`), the first scenario again with `derivative: analytic` (a scenario spec_override):
   the float error without that difference.
4. **The float loop.** The same scenario with `--real float` (the Python loop: closed_loop.c is
   double), analysed as simulate analyses it, and every target of vdcgen.sim.api.targets against
   the double run's verdict; the largest distance between the two runs' tool positions.

`python -m bench --only float` or `python -m bench.float_accuracy [--cases SPEC:SCENARIO ...]`;
writes bench/float_accuracy.json and bench/float_accuracy.md, `float` in bench/results.json.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np                                             # noqa: E402

from vdcgen.controller.layout import state_layout              # noqa: E402
from vdcgen.resources import SPECS_DIR                         # noqa: E402
from vdcgen.sim import replay                                  # noqa: E402
from vdcgen.sim.api import WALL_CLOCK, targets                 # noqa: E402
from vdcgen.sim.loop import build_controller, run as run_loop  # noqa: E402
from vdcgen.sim.scenario import list_scenarios, load_scenario  # noqa: E402
from vdcgen.sim.summary import analyse                         # noqa: E402

HERE = Path(__file__).resolve().parent
RESULTS, TABLE = HERE / "float_accuracy.json", HERE / "float_accuracy.md"
TARGET = 1e-4                      # issue 25: float commands within 1e-4 of full scale of double
SPECS = ("hydraulic_2dof", "crane_3dof", "timber_crane_4dof", "serial_6dof", "panda")
MAIN = {"hydraulic_2dof": ("impedance-2", "free-space"),          # the rig's reference scenarios
        "crane_3dof": ("free-space", "impedance-2")}              # the rest: their own folders
TOP = 3                            # contributors kept per case


def cases() -> list[tuple[str, str]]:
    return [(s, n) for s in SPECS for n in MAIN.get(s) or list_scenarios(SPECS_DIR / f"{s}.yaml")]


def simulated(spec_path: Path, sc, work: Path, real: str):
    """(rec, info, summary, model, step) of one run with the controller in `real`."""
    kept = replay.KeptBuilder(real)
    rec, info = run_loop(spec_path, sc, work / f"gen-{real}", lambda *a: None, builder=kept)
    s = analyse(rec, info, info.pop("scenario"))
    return rec, info, s, *kept.built


def rounded(x):
    return np.asarray(x, np.float32).astype(np.float64)


def attribution(step, inputs, ref, full, layout) -> list[tuple[str, float]]:
    """[(input port or state block, max |Δu| / full scale)] of the double step with that one
    rounded to float32, largest first (module docstring, 3)."""
    out = []
    for port, v in inputs.series.items():
        if port != "params":
            alone = replay.StepInputs({**inputs.series, port: rounded(v)}, inputs.state0)
            out.append((port, replay.command_difference(replay.replay(step, alone, ref.state).u, ref.u, full)["max"]))
    for b in layout.blocks:
        x = ref.state.copy()
        x[:, b.slice] = rounded(x[:, b.slice])
        out.append((f"state {b.name}", replay.command_difference(replay.replay(step, inputs, x).u, ref.u, full)["max"]))
    return sorted(out, key=lambda e: -e[1])


# the state blocks that make one law's memory, carried together (one of a filter's two states alone,
# the other recorded, is a state the filter never has): a block's name after its owner's "."
GROUPS = {"dq_r_prev": "q̈_r (E-24)", "ddq_r_filt": "q̈_r (E-24)",
          "f_pr_prev": "ḟ_pr (E-20)", "df_pr_filtered": "ḟ_pr (E-20)",
          "f_filt": "force filter (E-25, E-30)", "f_filt_rate": "force filter (E-25, E-30)",
          "theta_hat": "θ̂ (E-5)", "theta_f": "θ̂ (E-5)", "theta_d": "θ̂ (E-5)", "theta_v": "θ̂ (E-5)",
          "q_prev": "q̇ estimate (E-25)", "dq_filt": "q̇ estimate (E-25)",
          "dq_prev": "q̈ estimate (E-31)", "ddq_filt": "q̈ estimate (E-31)", "f_window": "dither (E-63)",
          "rate_window": "dither (E-63)", "dither_phase": "dither (E-63)"}


def carried(float_step, inputs, ref, full, layout) -> list[tuple[str, float]]:
    """[(the blocks of one law (GROUPS), max |Δu| / full scale)] of the float step given the
    recorded states but those blocks, which it carries itself, largest first (module docstring, 3)."""
    groups = {}
    for b in layout.blocks:
        groups.setdefault(GROUPS.get(b.name.split(".")[-1], "the rest (holds, u_prev, ...)"), []).extend(
            range(b.start, b.start + b.size))
    out = []
    for name, idx in groups.items():
        got = replay.replay(float_step, inputs, ref.state, carried=np.array(idx))
        out.append((name, replay.command_difference(got.u, ref.u, full)["max"]))
    return sorted(out, key=lambda e: -e[1])


def accuracy(rec, info, model, step, float_step) -> dict:
    """Steps 1 and 2 (module docstring) on one double run's record."""
    inputs = replay.recorded(rec, info)
    ref = replay.replay(step, inputs)
    ctrl = info["controlled"]
    if not (np.array_equal(ref.u, rec["u"][:, ctrl]) and np.array_equal(ref.fault, rec["fault"].astype(np.int64))):
        raise RuntimeError(f"{info['controller_spec']}: the double replay is not the run it recorded")
    full = replay.full_scale(model)
    out = {"samples": inputs.samples, "max_command": float(np.max(np.abs(ref.u) / full))}
    for mode, states in (("open", ref.state), ("own", None)):
        got = replay.replay(float_step, inputs, states)
        out[mode] = replay.command_difference(got.u, ref.u, full) | {"faults": replay.fault_agreement(got, ref)}
    return out, (inputs, ref, full)


def verdicts(name: str, s_double: dict, s_float: dict) -> list[dict]:
    """Every target of vdcgen.sim.api.targets: its value and verdict in each run."""
    double = {label: (v, lim) for label, v, lim in targets(name, s_double)}
    out = []
    def finite(v):
        return v if v is not None and np.isfinite(v) else None
    for label, v, lim in targets(name, s_float):
        vd, _ = double.get(label, (None, lim))
        out.append({"target": label, "limit": lim, "double": finite(vd), "float": finite(v),
                    "met_double": vd is not None and vd < lim, "met_float": v < lim, "wall_clock": label in WALL_CLOCK})
    return out


def one_case(spec: str, name: str, work: Path, progress, analytic: bool) -> dict:
    spec_path = SPECS_DIR / f"{spec}.yaml"
    sc = load_scenario(name, spec_path)
    progress(f"  {spec} {name}: the double run, its replay, the float loop ...")
    rec, info, s_d, model, step = simulated(spec_path, sc, work / spec / name, "double")
    rec_f, info_f, s_f, _, float_step = simulated(spec_path, sc, work / spec / name, "float")
    if info_f["controller_real"] != "float" or info["controller_real"] != "double":
        raise RuntimeError(f"{spec} {name}: the runs' controllers are {info['controller_real']}, {info_f['controller_real']}")
    acc, (inputs, ref, full) = accuracy(rec, info, model, step, float_step)
    n = min(len(rec["t"]), len(rec_f["t"]))
    row = {"spec": spec, "scenario": name, "Ts_s": info["Ts"], **acc,
           "contributors": attribution(step, inputs, ref, full, state_layout(model))[:TOP],
           "carried": carried(float_step, inputs, ref, full, state_layout(model))[:TOP],
           "derivative": model.spec.control.derivative,
           "targets": verdicts(name, s_d, s_f), "loops": [info["loop"], info_f["loop"]],
           "position_gap_m": float(np.max(np.linalg.norm(rec["p"][:n] - rec_f["p"][:n], axis=1))),
           "max_du_loops": float(np.max(np.abs(rec["u"][:n] - rec_f["u"][:n])[:, info["controlled"]] / full)),
           "finite": [s_d["finite"], s_f["finite"]], "faults": [s_d["controller_faults"], s_f["controller_faults"]]}
    if analytic and row["derivative"] == "filtered":
        progress(f"  {spec} {name}: again with control.derivative: analytic ...")
        variant = dataclasses.replace(sc, spec_overrides={**sc.spec_overrides, "control": {
            **sc.spec_overrides.get("control", {}), "derivative": "analytic"}})
        rec_a, info_a, _, model_a, step_a = simulated(spec_path, variant, work / spec / f"{name}-analytic", "double")
        _, float_a = build_controller(info_a["controller_spec"], work / spec / f"{name}-analytic" / "gen-float",
                                      lambda *a: None, real="float")
        row["analytic"] = accuracy(rec_a, info_a, model_a, step_a, float_a)[0]
    return row


def run(chosen=None, progress=print) -> dict:
    t0, rows, seen = time.perf_counter(), [], set()
    with tempfile.TemporaryDirectory(prefix="vdcgen-bench-float-") as tmp:
        for spec, name in chosen or cases():
            rows.append(one_case(spec, name, Path(tmp), progress, analytic=spec not in seen))
            seen.add(spec)
    def kept(wall_clock: bool) -> int:
        return sum(all(t["met_float"] for t in r["targets"] if t["met_double"] and t["wall_clock"] == wall_clock)
                   for r in rows)
    return {"target": TARGET, "cases": rows, "within_target": sum(r["own"]["max"] <= TARGET and r["open"]["max"] <= TARGET
                                                                   for r in rows),
            "targets_kept": kept(False), "wall_clock_kept": kept(True), "wall_s": time.perf_counter() - t0,
            "load_average_1min": os.getloadavg()[0]}


def _e(v) -> str:
    return f"{v:.1e}"


def _fmt(v) -> str:
    return "—" if v is None else (f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}")


def table(res: dict) -> str:
    lines = ["| spec | scenario | samples | max \\|u\\| / FS | open loop: max | rms | own state: max | rms "
             "| fault codes differ (open, own) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in res["cases"]:
        lines.append(f"| {r['spec']} | {r['scenario']} | {r['samples']} | {r['max_command']:.2f} | {_e(r['open']['max'])} "
                     f"| {_e(r['open']['rms'])} | {_e(r['own']['max'])} | {_e(r['own']['rms'])} "
                     f"| {r['open']['faults']['differ']}, {r['own']['faults']['differ']} |")
    lines += ["", "Where it comes from: max \\|Δu\\| / FS of the double step with one input or state block rounded "
              "to float (open loop), and of the float step carrying the state of one law itself (the rest recorded):", "",
              "| spec | scenario | rounded alone (double step) | carried alone (float step) |",
              "|---|---|---|---|"]
    for r in res["cases"]:
        lines.append(f"| {r['spec']} | {r['scenario']} | " + ", ".join(f"{k} {_e(v)}" for k, v in r["contributors"])
                     + " | " + ", ".join(f"{k} {_e(v)}" for k, v in r["carried"]) + " |")
    lines += ["", f"{res['within_target']} of {len(res['cases'])} cases within issue 25's {res['target']:g} of full "
              "scale in both replays.", "",
              "With `control.derivative: analytic` instead of the filtered difference of q̇_r over Ts (E-24), the "
              "first scenario of each spec that has it:", "",
              "| spec | scenario | open loop: max | rms | own state: max | rms |", "|---|---|---|---|---|---|"]
    for r in res["cases"]:
        if "analytic" in r:
            a = r["analytic"]
            lines.append(f"| {r['spec']} | {r['scenario']} | {_e(a['open']['max'])} | {_e(a['open']['rms'])} "
                         f"| {_e(a['own']['max'])} | {_e(a['own']['rms'])} |")
    lines += ["", "The float loop (`simulate --real float`, the Python loop) against the double loop (compiled):", "",
              "| spec | scenario | target | double | float | verdicts | max \\|u_f − u_d\\| / FS | max ‖p_f − p_d‖ [m] |",
              "|---|---|---|---|---|---|---|---|"]
    for r in res["cases"]:
        for i, t in enumerate(r["targets"] or [{"target": "—", "double": None, "float": None, "met_double": None,
                                                "met_float": None}]):
            same = "" if t["met_double"] is None else ("same" if t["met_double"] == t["met_float"] else
                                                       f"**double {'✓' if t['met_double'] else '✗'}, "
                                                       f"float {'✓' if t['met_float'] else '✗'}**")
            mark = "" if t["met_double"] is None else (" ✓" if t["met_double"] else " ✗")
            gaps = (f"{_e(r['max_du_loops'])} | {_e(r['position_gap_m'])}") if i == 0 else " | "
            label = t["target"] + (" (wall clock)" if t.get("wall_clock") else "")
            lines.append(f"| {r['spec'] if i == 0 else ''} | {r['scenario'] if i == 0 else ''} | {label} "
                         f"| {_fmt(t['double'])}{mark} | {_fmt(t['float'])}{'' if t['met_float'] is None else (' ✓' if t['met_float'] else ' ✗')} "
                         f"| {same} | {gaps} |")
    lines += ["", f"{res['targets_kept']} of {len(res['cases'])} cases: the float loop meets every target the double "
              f"loop meets, the wall-clock ones aside ({', '.join(WALL_CLOCK)}: the machine's load and the loop decide "
              f"them, the Python loop for float, the compiled one for double); {res['wall_clock_kept']} of "
              f"{len(res['cases'])} with them. A target's value is vdcgen.sim.api.targets' (met below its limit; "
              f"RT ≥ 10: 10 / the real-time factor). Load average {res.get('load_average_1min', float('nan')):.1f} "
              f"at the end; {res['wall_s']:.0f} s."]
    return "\n".join(lines)


def save(res: dict) -> None:
    RESULTS.write_text(json.dumps(res, indent=2, allow_nan=False) + "\n")
    TABLE.write_text("# bench/float_accuracy.py: the float step against the double step (issue 25)\n\n"
                     + table(res) + "\n")


def _case(text: str) -> tuple[str, str]:
    spec, _, name = text.partition(":")
    if spec not in SPECS or not name:
        raise argparse.ArgumentTypeError(f"{text!r}: expected SPEC:SCENARIO with SPEC one of {', '.join(SPECS)}")
    return spec, name


def main(argv=None) -> int:
    from bench import part
    return part.main(sys.modules[__name__], argv, type=_case, help="SPEC:SCENARIO ... (default: every case)")


if __name__ == "__main__":
    raise SystemExit(main())
