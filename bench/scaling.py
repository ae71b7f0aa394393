"""The scaling study: VDC against Pinocchio's RNEA and a Lagrangian closed form, N = 2 ... 32.

Per N, on a random non-planar chain (bench/chains.py), measured in one process (`measure_vdc`):
  * codegen time: `write_directory` (symbolic model + CasADi codegen + files) in s;
  * C compile time of the emitted library (`cc -O2`, every function, uncached);
  * instructions per call of `<name>_inverse_dynamics` and `<name>_controller_step`, counted by
    `valgrind --tool=callgrind --toggle-collect=<function>` on vdcgen's C timing driver
    (bench/callgrind.py);
  * ns per call of both in a C loop (`vdcgen.harness.time_in_c`);
  * `pinocchio.rnea` on the same chain (`Model.to_pinocchio()`), timed through its Python
    binding with timeit: the time includes the binding's call overhead (~0.3-0.5 µs here).

The Lagrangian closed form (bench/lagrangian.py) is measured the same way (`measure_lagrangian`).
Each Lagrangian N runs in a child process with a deadline (bench/deadline.py); N grows while the
total stays within the budget (10 min) and stops after an N that took more than ~3 min, or one
that did not finish.

Growth exponents: least squares of log(y) on log(N) (bench/fits.py).
Results: `run()` → dict, stored by bench/run.py under "scaling" in bench/results.json, plot in
bench/scaling.png (bench/plot.py). `python -m bench.scaling [N ...]` runs this part alone.
"""
from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .callgrind import instruction_count, valgrind_available
from .chains import chain_model, random_state
from .deadline import run_with_deadline
from .fits import crossovers, fits, linear_fit
from .lagrangian import lagrangian_function, write_lagrangian_c
from .timing import compile_object, compile_objects, machine, pinocchio_rnea_ns, python_call_overhead_ns, rel_err, time_c

NS = (2, 4, 8, 16, 32)
LAGRANGIAN_BUDGET_S = 600.0
LAGRANGIAN_STOP_S = 180.0
ROOT = Path(__file__).resolve().parents[1]      # the repository: `bench` is importable from here


def measure_vdc(n: int, seed: int = 0, workdir: Path | None = None, progress=print,
                count_instructions: bool = True, target_s: float = 0.15) -> dict:
    """One VDC chain: codegen, compile, instructions and C-loop time of inverse dynamics and
    controller step, pinocchio.rnea's time; the timed C outputs are checked against rnea."""
    import pinocchio as pin
    from vdcgen.controller.step import initial_state
    from vdcgen.emit.function_set import function_set
    from vdcgen.emit.manifest import c_sources
    from vdcgen.emit.writer import write_directory
    model = chain_model(n, seed)
    q, dq, ddq = random_state(model, seed)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(workdir) if workdir is not None else Path(tmp)
        cache = root / "cache"
        progress(f"  VDC N={n}: codegen ...")
        t0 = time.perf_counter()
        # inline policy "never": per-subsystem calls at every N, so the growth fit measures one kind of code
        timings = write_directory(model, root / model.name, lambda *a: None, "never")
        codegen_s = time.perf_counter() - t0
        progress(f"  VDC N={n}: codegen {codegen_s:.2f} s, {timings['c_lines']} C lines; compiling ...")
        objs, compile_s = compile_objects(c_sources(root / model.name))
        f = {e.short: e.function for e in function_set(model, "never")}["controller_step"]
        step_in = [initial_state(model)] + [np.full(f.size_in(i), 0.1) for i in range(1, f.n_in())]
        id_fn, step_fn = f"{model.name}_inverse_dynamics", f"{model.name}_controller_step"
        progress(f"  VDC N={n}: compile {compile_s:.2f} s; counting and timing ...")
        id_ir = instruction_count(objs, id_fn, [q, dq, ddq], cache_dir=cache) if count_instructions else None
        step_ir = instruction_count(objs, step_fn, step_in, cache_dir=cache) if count_instructions else None
        id_run = time_c(objs, id_fn, [q, dq, ddq], cache, id_ir, target_s)
        step_run = time_c(objs, step_fn, step_in, cache, step_ir, target_s)
    pm = model.to_pinocchio()
    rnea_ns = pinocchio_rnea_ns(pm, q, dq, ddq, target_s)
    id_err = rel_err(id_run.outputs[0], pin.rnea(pm, pm.createData(), q, dq, ddq))
    if not id_err <= 1e-9:
        raise RuntimeError(f"chain{n}: emitted inverse dynamics differ from pinocchio.rnea ({id_err:.3g})")
    if not all(np.all(np.isfinite(o)) for o in step_run.outputs):
        raise RuntimeError(f"chain{n}: the controller step returned non-finite outputs")
    return {"n": n, "seed": seed, "codegen_s": codegen_s, "symbolic_s": timings["symbolic_s"],
            "c_lines": timings["c_lines"], "c_compile_s": compile_s,
            "inverse_dynamics_instructions": id_ir, "controller_step_instructions": step_ir,
            "inverse_dynamics_ns": id_run.ns_per_call, "controller_step_ns": step_run.ns_per_call,
            "pinocchio_rnea_python_ns": rnea_ns, "inverse_dynamics_rel_err_vs_rnea": id_err}


def measure_lagrangian(n: int, seed: int = 0, workdir: Path | None = None, progress=print,
                       compile_timeout: float | None = None, count_instructions: bool = True,
                       target_s: float = 0.15) -> dict:
    """One Lagrangian closed form: SX build + codegen, compile, instructions and C-loop time;
    the timed C τ = M q̈ + C q̇ + g is checked against pinocchio.rnea."""
    import pinocchio as pin
    model = chain_model(n, seed)
    q, dq, ddq = random_state(model, seed)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(workdir) if workdir is not None else Path(tmp)
        progress(f"  Lagrangian N={n}: building SX ...")
        t0 = time.perf_counter()
        f = lagrangian_function(model.spec, f"{model.name}_lagrangian")
        symbolic_s = time.perf_counter() - t0
        c_file = write_lagrangian_c(f, root / "lagrangian")
        codegen_s = time.perf_counter() - t0
        c_lines = c_file.read_text().count("\n")
        progress(f"  Lagrangian N={n}: codegen {codegen_s:.2f} s ({f.n_nodes()} SX nodes, {c_lines} C lines); "
                 "compiling ...")
        cache = root / "cache"
        obj, compile_s = compile_object(c_file, compile_timeout)
        progress(f"  Lagrangian N={n}: compile {compile_s:.2f} s; counting and timing ...")
        ir = instruction_count([obj], f.name(), [q, dq, ddq], n_calls=4, cache_dir=cache) \
            if count_instructions else None
        run_ = time_c([obj], f.name(), [q, dq, ddq], cache, ir, target_s)
    pm = model.to_pinocchio()
    err = rel_err(run_.outputs[0], pin.rnea(pm, pm.createData(), q, dq, ddq))
    if not err <= 1e-9:
        raise RuntimeError(f"chain{n}: the Lagrangian M q̈ + C q̇ + g differs from pinocchio.rnea ({err:.3g})")
    return {"n": n, "seed": seed, "codegen_s": codegen_s, "symbolic_s": symbolic_s, "sx_nodes": f.n_nodes(),
            "c_lines": c_lines, "c_compile_s": compile_s, "instructions": ir, "ns": run_.ns_per_call,
            "tau_rel_err_vs_rnea": err}


def measure_lagrangian_bounded(n: int, seed: int, deadline_s: float, progress=print,
                               target_s: float = 0.15) -> dict:
    """measure_lagrangian in a child process (`python -m bench.scaling --lagrangian-child`),
    killed with its compiler after deadline_s."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "res.json"
        cmd = [sys.executable, "-m", "bench.scaling", "--lagrangian-child", str(n), str(seed), str(out),
               str(target_s)]
        path = [str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
        child = run_with_deadline(cmd, deadline_s, progress, f"Lagrangian N={n}", env=env)
        if not child.finished:
            stage = child.lines[-1].strip() if child.lines else "start"
            return {"n": n, "seed": seed, "finished": False, "wall_s": child.wall_s,
                    "stopped": f"did not finish within {deadline_s:.0f} s (last stage: {stage})"}
        if child.returncode != 0 or not out.is_file():
            return {"n": n, "seed": seed, "finished": False, "wall_s": child.wall_s,
                    "stopped": f"child failed (exit {child.returncode}): " + " | ".join(child.lines[-3:])}
        res = json.loads(out.read_text())
        res.update(finished=True, wall_s=child.wall_s)
        return res


def _lagrangian_runs(ns, seed, budget_s, stop_s, progress, target_s) -> tuple[list, float, str | None]:
    """The Lagrangian N in turn, within the budget: (rows, seconds used, why it stopped early)."""
    lag, used, stop = [], 0.0, None
    for n in ns:
        remaining = budget_s - used
        if remaining <= 1:
            stop = f"budget of {budget_s:.0f} s used up before N={n}"
            break
        progress(f"scaling: Lagrangian chain N={n} (budget left {remaining:.0f} s)")
        r = measure_lagrangian_bounded(n, seed, remaining, progress, target_s)
        used += r["wall_s"]
        lag.append(r)
        if not r["finished"]:
            stop = f"N={n} {r['stopped']}"
            break
        if r["wall_s"] > stop_s:
            if n != ns[-1]:
                stop = f"N={n} took {r['wall_s']:.0f} s (> {stop_s:.0f} s): larger N not attempted"
            break
    return lag, used, stop


def run(ns=NS, seed: int = 0, lagrangian_budget_s: float = LAGRANGIAN_BUDGET_S,
        lagrangian_stop_s: float = LAGRANGIAN_STOP_S, progress=print, target_s: float = 0.15) -> dict:
    """The whole study; `target_s` is the length of one timed C loop (tests pass a tiny one)."""
    t_start = time.perf_counter()
    vdc = []
    for n in ns:
        progress(f"scaling: VDC chain N={n}")
        vdc.append(measure_vdc(n, seed, progress=progress, target_s=target_s))
    lag, used, stop = _lagrangian_runs(ns, seed, lagrangian_budget_s, lagrangian_stop_s, progress, target_s)
    done = [r for r in lag if r["finished"]]
    fit = fits(vdc, done)
    return {
        "note": __doc__.strip(),
        "machine": machine(),
        "ns": list(ns), "seed": seed, "valgrind": valgrind_available(),
        "python_noop_call_ns": python_call_overhead_ns(),
        "vdc": vdc, "lagrangian": lag,
        "lagrangian_largest_n": max(r["n"] for r in done) if done else None,
        "lagrangian_stopped": stop or "every N finished",
        "lagrangian_budget_s": lagrangian_budget_s, "lagrangian_wall_s": used,
        "fits": fit,
        "pinocchio_rnea_linear_fit": linear_fit([r["n"] for r in vdc], [r["pinocchio_rnea_python_ns"] for r in vdc]),
        "crossover": crossovers(vdc, done),
        "goal": {
            "controller_step_exponent_le_1_2": (fit["vdc_controller_step_instructions"] or {}).get("exponent", 99) <= 1.2,
            "controller_step_le_rnea_at_every_n": all(r["controller_step_ns"] <= r["pinocchio_rnea_python_ns"]
                                                      for r in vdc),
            "inverse_dynamics_le_rnea_at_every_n": all(r["inverse_dynamics_ns"] <= r["pinocchio_rnea_python_ns"]
                                                       for r in vdc),
        },
        "total_wall_s": time.perf_counter() - t_start,
    }


def _lagrangian_child(n: int, seed: int, out_json: str, target_s: float) -> int:
    res = measure_lagrangian(n, seed, progress=lambda m: print(m, flush=True), target_s=target_s)
    Path(out_json).write_text(json.dumps(res))
    return 0


def main(argv=None) -> int:
    from .report import table
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "--lagrangian-child":
        return _lagrangian_child(int(argv[1]), int(argv[2]), argv[3], float(argv[4]))
    ns = tuple(int(a) for a in argv) if argv else NS
    res = run(ns, progress=lambda m: print(m, flush=True))
    print(table(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
