"""`make bench`: side by side with Pinocchio's C++, the end-to-end times, the per-spec table and the
scaling study; writes bench/results.json and prints each part's table.

1. Side by side (bench/side_by_side.py): Pinocchio's C++ rnea, crba, aba and bodyRegressor and
   the generated inverse dynamics, regressor and controller step in one process, same flags,
   interleaved rounds; the three specs and the chains N = 2 ... 32. `side_by_side` in results.json.
2. End to end (bench/endtoend.py): `vdcgen compile` + `cc -O2` for the rig and N = 32, and
   `vdcgen simulate ... --scenario impedance-2`, in fresh processes. `end_to_end`. The part
   `simulate` runs only the latter (with its import and plot times) into `end_to_end.simulate`.
3. Per spec (bench/specs.py): the reference specs' emitted C in the harness's C loop against
   pinocchio.rnea through Python. `results`.
4. Scaling (bench/scaling.py, docs/benchmarks.md): random non-planar chains of N = 2 ... 32 DOF,
   VDC against pinocchio.rnea and a Lagrangian closed form. `scaling`, plotted in bench/scaling.png.

5. Faults (bench/faults.py): issue 20's fault scenarios (specs/scenarios/faults/) against their
   fault-free twins; bench/faults.json and bench/faults.md. `faults` in results.json.
6. Loop (bench/loop.py): the compiled closed loop against the Python loop and against its physical
   limit (one step + one plant sample per period), and the plant integrator's accuracy over its
   substep against the finest. `loop`.
7. MuJoCo (bench/mujoco_baseline.py): the arms with ideal actuators (serial_6dof, panda) as MJCF,
   checked against pinocchio.rnea and crba, in MuJoCo's Python loop (a PD; vdcgen's controller
   step; Euler and RK4) next to vdcgen's compiled loop of the same scenario. `mujoco`; skipped with
   its reason when mujoco cannot be imported.
8. Embedded (bench/embedded.py): every shipped spec's float step for the Cortex-M4F: the stack of its
   call tree, its code bytes, and its instructions per step on QEMU's mps2-an386 (-icount), with
   the implied time at 168 MHz against Ts. `embedded`; skipped with its reason without the ARM tools.
9. Float (bench/float_accuracy.py): the float step's commands against the double step's over every
   shipped spec's main scenarios, recorded in closed loop and replayed (open loop per sample, and
   each carrying its own state), where the difference comes from, and `simulate --real float`'s
   targets against double's; bench/float_accuracy.json and bench/float_accuracy.md. `float`.
10. Agreement (bench/agreement.py, only with --only agreement: every case takes two fresh
   processes): `check --scenario`'s closed-loop verdict against `simulate`'s oscillation over the
   shipped specs' scenarios in five variants each; bench/agreement.json and bench/agreement.md.
   `agreement` in results.json.

Options: --only PART ... and --skip PART ... (parts: side-by-side, end-to-end, simulate, loop, mujoco, embedded, specs,
scaling, faults, float, agreement; the stored results of the parts not run are kept), --no-scaling, --scaling-only, --ns N ...,
--lagrangian-budget SECONDS, --rounds R. Run from the repository: `python -m bench` or
`python bench/run.py`.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

if __package__ in (None, ""):                       # `python bench/run.py`: the repository on the path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench import (agreement, embedded, endtoend, faults, float_accuracy, loop, mujoco_baseline, scaling,  # noqa: E402
                   side_by_side, specs)
from bench.cpp import MissingDependency             # noqa: E402
from bench.plot import plot                          # noqa: E402
from bench.report import table                       # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results.json"
PLOT = RESULTS.with_name("scaling.png")
PARTS = ("side-by-side", "end-to-end", "simulate", "loop", "mujoco", "embedded", "specs", "scaling", "faults",
         "float", "agreement")
ON_REQUEST = ("simulate", "agreement")               # run only when named (end-to-end holds simulate)


def _arguments(argv):
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=PARTS, help="run only these parts")
    ap.add_argument("--skip", nargs="+", choices=PARTS, default=[], help="leave these parts out")
    ap.add_argument("--no-scaling", action="store_true", help="leave the scaling study out")
    ap.add_argument("--scaling-only", action="store_true", help="only the scaling study")
    ap.add_argument("--ns", type=int, nargs="+", default=list(scaling.NS), help="chain sizes (default 2 4 8 16 32)")
    ap.add_argument("--lagrangian-budget", type=float, default=scaling.LAGRANGIAN_BUDGET_S,
                    help="seconds for the Lagrangian closed form over all N (default 600)")
    ap.add_argument("--rounds", type=int, default=21, help="interleaved rounds of the side-by-side part (default 21)")
    a = ap.parse_args(argv)
    parts = set(a.only or [p for p in PARTS if p not in ON_REQUEST]) - set(a.skip)
    if a.scaling_only:
        parts = {"scaling"}
    if a.no_scaling:
        parts.discard("scaling")
    a.parts = [p for p in PARTS if p in parts]
    return a


def _stored() -> dict:
    try:
        return json.loads(RESULTS.read_text()) if RESULTS.is_file() else {}
    except (OSError, ValueError):
        return {}


def _save(result: dict) -> None:
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")


def main(argv=None) -> int:
    args = _arguments(argv)
    result = _stored()
    say = lambda m: print(m, flush=True)
    tables = []
    if "side-by-side" in args.parts:
        say("side by side with Pinocchio's C++: " + ", ".join(side_by_side.MODELS) + " ...")
        try:
            sbs = side_by_side.run(side_by_side.MODELS, rounds=args.rounds, progress=say)
        except MissingDependency as exc:
            say(f"side by side: skipped: {exc}")
        else:
            result["side_by_side"] = sbs.pop("side_by_side")
            result["side_by_side_run"] = sbs
            tables.append(side_by_side.table(sbs))
            say(tables[-1])
            _save(result)
    if "end-to-end" in args.parts:
        e2e = endtoend.run(progress=say)
        result["end_to_end"] = e2e
        tables.append(endtoend.table(e2e))
        say(tables[-1])
        _save(result)
    if "simulate" in args.parts:
        sim = endtoend.run_simulate(progress=say)
        result.setdefault("end_to_end", {}).update(simulate=sim["simulate"], simulate_load_average_1min=sim["load_average_1min"])
        result["end_to_end"].setdefault("met", {}).update(sim["met"])
        tables.append(endtoend.simulate_table(sim))
        say(tables[-1])
        _save(result)
    if "loop" in args.parts:
        say("the closed loop, compiled and in Python, against its physical limit; the integrator's accuracy ...")
        lr = loop.run(progress=say)
        lr["load_average_1min"] = os.getloadavg()[0]
        result["loop"] = lr
        tables.append(loop.tables(lr))
        say(tables[-1])
        _save(result)
    if "embedded" in args.parts:
        why = embedded.missing()
        if why:
            say(f"the Cortex-M4F: skipped: {why}")
        else:
            say("the step on a Cortex-M4F (float, QEMU mps2-an386): stack, code, instructions per step ...")
            result["embedded"] = embedded.run(progress=say)
            tables.append(embedded.table(result["embedded"]))
            say(tables[-1])
            _save(result)
    if "mujoco" in args.parts:
        why = mujoco_baseline.missing()
        if why:
            say(f"MuJoCo baseline: skipped: {why}")
        else:
            say("MuJoCo baseline: " + ", ".join(f"{s} {c}" for s, c in mujoco_baseline.CASES) + " (not modelled: "
                + ", ".join(mujoco_baseline.NOT_MODELLED) + ": hydraulic, closed chains) ...")
            mr = mujoco_baseline.run(progress=say)
            result["mujoco"] = mr
            tables.append(mujoco_baseline.table(mr))
            say(tables[-1])
            _save(result)
    if "specs" in args.parts:
        rows = []
        for p in specs.SPECS:
            say(f"benchmarking {p} ...")
            rows.append(specs.bench_spec(p))
        result.update(note=specs.__doc__.strip(), results=rows)
        say(specs.table(rows))
        _save(result)
    if "scaling" in args.parts:
        say(f"scaling benchmark: random non-planar chains N = {', '.join(map(str, args.ns))} "
            f"(Lagrangian budget {args.lagrangian_budget:.0f} s) ...")
        load0 = os.getloadavg()[0]
        sc = scaling.run(tuple(args.ns), lagrangian_budget_s=args.lagrangian_budget, progress=say)
        sc["load_average_1min"] = {"start": load0, "end": os.getloadavg()[0]}
        result["scaling"] = sc
        plot(sc, PLOT)
        say(table(sc))
        say("wrote bench/scaling.png")
        _save(result)
    def with_own_files(key: str, module, res: dict) -> None:
        """A part that writes its own bench/<name>.json and .md: results.json keeps its summary."""
        module.save(res)
        result[key] = {k: v for k, v in res.items() if k != "cases"} | {"table": f"bench/{module.TABLE.name}"}
        tables.append(module.table(res))
        say(tables[-1])
        _save(result)
    if "faults" in args.parts:
        say("fault cases on the rig (specs/scenarios/faults/) against their fault-free twins ...")
        with_own_files("faults", faults, faults.run(progress=say))
    if "float" in args.parts:
        say("the float step against the double step over recorded closed-loop runs; the float loop's targets ...")
        with_own_files("float", float_accuracy, float_accuracy.run(progress=say))
    if "agreement" in args.parts:
        todo = agreement.cases()
        say(f"check --scenario against simulate: {len(todo)} cases on 2 processes ...")
        ar = agreement.run(todo, jobs=2, progress=say)
        ar["full_cases"] = agreement.full_count()
        with_own_files("agreement", agreement, ar)
    if len(args.parts) > 1 and tables:
        say("\n" + "\n\n".join(tables))             # the side-by-side table again, at the end
    _save(result)
    print("wrote bench/results.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
