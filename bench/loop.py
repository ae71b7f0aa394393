"""The closed loop's speed and the plant integrator's accuracy (issue 24), in one process:

1. Speed: each case runs in the compiled loop (vdcgen.sim.compiled_loop) and in the Python loop,
   interleaved rounds, best of each (the record of both is the same to the last bit:
   tests/sim/test_compiled_loop.py). The physical limit is what the loop cannot beat: one
   controller step + one plant sample + one plant_outputs per control period, each timed alone
   (its ctypes call included, ≈ 0.3 µs); `of_limit` is the loop's time per sample over it.
2. Accuracy: the case with RK4 at plant substeps h from 1 ms down to 5e-5 s and with ROS2 at 1 ms
   … 0.25 ms (vdcgen.plant.integrator; projection after each), each against RK4 at 2e-5 s (the
   converged reference): max |q − q_ref|, max |F_env − F_ref| and the summary's headline numbers,
   with the real-time factor of each.

`python -m bench --only loop`; `loop` in bench/results.json.
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = [("hydraulic_2dof", "impedance-2"), ("hydraulic_2dof", "collision-1s"), ("crane_3dof", "impedance-2"),
         ("timber_crane_4dof", "log-press"), ("timber_crane_4dof", "slew-stop"), ("serial_6dof", "free-space-6d"),
         ("serial_6dof", "press-table"), ("serial_6dof", "slide-table"), ("panda", "free-space-6d"),
         ("panda", "press-table")]
SUBSTEPS = {"rk4": (1e-3, 5e-4, 2.5e-4, 1e-4, 5e-5), "ros2": (1e-3, 5e-4, 2.5e-4)}
REFERENCE = ("rk4", 2e-5)
HEADLINE = ("max_force_deviation_N", "rms_force_deviation_N", "peak_contact_force_N", "max_cartesian_error_m")


def _run(spec, scenario, gen, loop="c", keep=None):
    from vdcgen.sim import loop as sim_loop

    def builder(s, g, progress):
        built = sim_loop.build_controller(s, g, progress)
        if keep is not None:
            keep["model"], keep["step"] = built
        return built
    return sim_loop.run(spec, scenario, gen, lambda *_: None, builder=builder, loop=loop)


def _alone(f, n: int = 2000) -> float:
    """µs per call of a harness CFunction's raw call, best of 5."""
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def speed(spec_name: str, scen: str, gen: Path, rounds: int = 3) -> dict:
    from vdcgen.plant.compiled import CompiledPlant
    from vdcgen.sim.scenario import load_scenario
    spec = ROOT / "specs" / f"{spec_name}.yaml"
    sc = load_scenario(scen, spec)
    walls = {"c": [], "python": []}
    keep: dict = {}
    for _ in range(rounds):
        for mode in walls:
            rec, info = _run(spec, sc, gen, mode, keep)
            walls[mode].append(info["wall_s"])
    samples = len(rec["t"])
    setup_plant = CompiledPlant(_plant_of(spec, sc, gen), info["substep"], info["substeps"], integrator=sc.integrator)
    step_us = _alone(keep["step"].call_raw)
    sample_us = _alone(setup_plant.sample_function.call_raw)
    outputs_us = _alone(setup_plant.outputs_function.call_raw)
    per_sample = min(walls["c"]) / samples * 1e6
    limit = step_us + sample_us + outputs_us
    return {"spec": spec_name, "scenario": scen, "simulated_s": info["simulated_s"], "Ts_s": info["Ts"],
            "substep_s": info["substep"], "integrator": sc.integrator, "compiled_realtime": info["simulated_s"] / min(walls["c"]),
            "python_realtime": info["simulated_s"] / min(walls["python"]),
            "compiled_us_per_sample": per_sample, "step_us": step_us, "plant_sample_us": sample_us,
            "plant_outputs_us": outputs_us, "limit_us_per_sample": limit,
            "limit_realtime": info["Ts"] * 1e6 / limit, "of_limit": per_sample / limit}


def _plant_of(spec, sc, gen):
    from vdcgen.sim.preflight import prepare
    return prepare(spec, sc, Path(gen) / "specs").plant


def accuracy(spec_name: str, scen: str, gen: Path, substeps=SUBSTEPS) -> dict:
    from vdcgen.sim.scenario import load_scenario
    from vdcgen.sim.summary import analyse
    spec = ROOT / "specs" / f"{spec_name}.yaml"
    base = load_scenario(scen, spec)
    runs = []
    for integrator, h in [REFERENCE] + [(i, h) for i, hs in substeps.items() for h in hs]:
        rec, info = _run(spec, dataclasses.replace(base, substep=h, integrator=integrator), gen)
        s = analyse(rec, info, info["scenario"])
        runs.append((integrator, h, rec, info, s))
    ref = runs[0][2]
    rows = []
    for integrator, h, rec, info, s in runs[1:] + runs[:1]:
        n = min(len(rec["t"]), len(ref["t"]))
        rows.append({"integrator": integrator, "substep_s": h, "realtime": info["simulated_s"] / info["wall_s"],
                     "finite": info["finite"],
                     "max_q_error": float(np.max(np.abs(rec["q"][:n] - ref["q"][:n]))),
                     "max_F_error_N": float(np.max(np.abs(rec["F_env"][:n] - ref["F_env"][:n]))),
                     **{k: s.get(k) for k in HEADLINE}})
    return {"spec": spec_name, "scenario": scen, "shipped_substep_s": base.substep,
            "shipped_integrator": base.integrator, "rows": rows}


def run(progress=print, gen: Path | None = None) -> dict:
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        gen = Path(gen or tmp)
        out = {"speed": [], "accuracy": []}
        for spec, scen in CASES:
            progress(f"  loop speed: {spec} {scen}")
            out["speed"].append(speed(spec, scen, gen))
        for spec, scen in CASES:
            progress(f"  integrator accuracy: {spec} {scen}")
            out["accuracy"].append(accuracy(spec, scen, gen))
    return out


def tables(res: dict) -> str:
    lines = ["| spec | scenario | plant integrator | compiled loop | Python loop | µs/sample | step µs "
             "| plant sample µs | outputs µs | limit | loop / limit |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["speed"]:
        lines.append(f"| {r['spec']} | {r['scenario']} | {r['integrator'].upper()} {r['substep_s']:g} s "
                     f"| ×{r['compiled_realtime']:.0f} | ×{r['python_realtime']:.0f} "
                     f"| {r['compiled_us_per_sample']:.1f} | {r['step_us']:.2f} | {r['plant_sample_us']:.2f} "
                     f"| {r['plant_outputs_us']:.2f} | ×{r['limit_realtime']:.0f} | {r['of_limit']:.2f} |")
    lines += ["", "| spec | scenario | integrator, substep | real time | max abs q error | max abs F error N "
              "| max force dev N | peak contact N |", "|---|---|---|---|---|---|---|---|"]
    for a in res["accuracy"]:
        for r in a["rows"]:
            shipped = abs(r["substep_s"] - a["shipped_substep_s"]) < 1e-12 and r["integrator"] == a["shipped_integrator"]
            mark = " (shipped)" if shipped else " (reference)" if (r["integrator"], r["substep_s"]) == REFERENCE else ""
            fd, pk = r["max_force_deviation_N"], r["peak_contact_force_N"]
            lines.append(f"| {a['spec']} | {a['scenario']} | {r['integrator'].upper()} {r['substep_s']:g}{mark} "
                         f"| ×{r['realtime']:.0f} "
                         f"| {r['max_q_error']:.1e} | {r['max_F_error_N']:.3g} "
                         f"| {'—' if fd is None else f'{fd:.3g}'} | {'—' if pk is None else f'{pk:.4g}'} |")
    return "\n".join(lines)


if __name__ == "__main__":          # the tables only; `python -m bench --only loop` keeps them in results.json
    print(tables(run()))
