"""`make bench`: generated C against Pinocchio on the same machine and model, in one process.

C times come from a C loop (vdcgen.harness.time_in_c), so Python overhead does not hide them.
Pinocchio's RNEA is timed through its Python binding; that time includes the binding's call
overhead, so the ratio is an upper bound on how fast the C is relative to Pinocchio's C++.
Writes bench/results.json and prints a table.

After the per-spec table comes the scaling benchmark (vdcgen/scaling.py, docs/benchmarks.md):
random non-planar chains of N = 2 ... 32 DOF, VDC against pinocchio.rnea and a Lagrangian closed
form, stored under "scaling" in bench/results.json, plotted in bench/scaling.png.
Options: --no-scaling, --scaling-only (the other part's stored results are kept), --ns N ...,
--lagrangian-budget SECONDS.
"""
from __future__ import annotations

import json
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

SPECS = ["specs/hydraulic_2dof.yaml", "specs/crane_3dof.yaml", "specs/serial_6dof.yaml"]


def _pin_time_ns(pm, q, dq, ddq, n=20000) -> float:
    import pinocchio as pin
    data = pm.createData()
    best = min(timeit.repeat(lambda: pin.rnea(pm, data, q, dq, ddq), number=n, repeat=5))
    return best / n * 1e9


def bench_spec(path: str) -> dict:
    import vdcgen
    from .emit.writer import write_directory
    from .harness import compile_library, time_in_c
    model = vdcgen.load(path)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / model.name
        t0 = time.perf_counter()
        timings = write_directory(model, out, progress=lambda *a: None)
        codegen_s = time.perf_counter() - t0
        c_file = out / f"{model.name}.c"
        t0 = time.perf_counter()
        compile_library([c_file], cache_dir=Path(tmp) / "cache")
        compile_s = time.perf_counter() - t0
        rng = np.random.default_rng(0)
        q = rng.uniform([j.lower for j in model.joints], [j.upper for j in model.joints])
        dq, ddq = rng.normal(size=(2, model.n_dof))
        cache = Path(tmp) / "cache"
        id_ns = time_in_c([c_file], f"{model.name}_inverse_dynamics", [q, dq, ddq], 200_000, cache_dir=cache)
        w, V, dV, g = rng.normal(size=3), rng.normal(size=6), rng.normal(size=6), rng.normal(size=3)
        reg_ns = time_in_c([c_file], f"{model.name}_regressor", [w, V, dV, g], 200_000, cache_dir=cache)
        step_ns = None
        from .emit.function_set import function_set
        fs = {e.short: e.function for e in function_set(model)}
        if "controller_step" in fs:
            from .controller.step import initial_state
            f = fs["controller_step"]
            args = [initial_state(model)] + [np.full(f.size_in(i), 1e6 if f.name_in(i) in ("pa", "pb") else 0.1)
                                             for i in range(1, f.n_in())]
            step_ns = time_in_c([c_file], f"{model.name}_controller_step", args, 100_000, cache_dir=cache)
    pin_ns = _pin_time_ns(model.to_pinocchio(), q, dq, ddq)
    return {"spec": model.name, "n_dof": model.n_dof, "codegen_s": codegen_s, "symbolic_s": timings["symbolic_s"],
            "c_compile_s": compile_s, "c_lines": timings["c_lines"],
            "inverse_dynamics_ns": id_ns, "regressor_ns": reg_ns, "controller_step_ns": step_ns,
            "pinocchio_rnea_python_ns": pin_ns, "ratio_inverse_dynamics_to_rnea": id_ns / pin_ns,
            "ratio_regressor_to_rnea": reg_ns / pin_ns}


def _per_spec_table(rows) -> None:
    hdr = f"{'spec':<16}{'codegen s':>10}{'cc s':>8}{'ID ns':>9}{'Y ns':>8}{'step ns':>9}{'rnea ns':>9}{'ID/rnea':>9}{'Y/rnea':>8}"
    print(hdr)
    for r in rows:
        step = f"{r['controller_step_ns']:.0f}" if r["controller_step_ns"] else "-"
        print(f"{r['spec']:<16}{r['codegen_s']:>10.2f}{r['c_compile_s']:>8.2f}{r['inverse_dynamics_ns']:>9.0f}"
              f"{r['regressor_ns']:>8.0f}{step:>9}{r['pinocchio_rnea_python_ns']:>9.0f}"
              f"{r['ratio_inverse_dynamics_to_rnea']:>9.2f}{r['ratio_regressor_to_rnea']:>8.2f}")
    print("rnea is timed through Python (binding overhead included); C through a C loop. See bench/results.json.")


def main(argv=None) -> int:
    import argparse
    import os
    from . import scaling
    ap = argparse.ArgumentParser(prog="python -m vdcgen.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--no-scaling", action="store_true", help="only the per-spec table")
    ap.add_argument("--scaling-only", action="store_true", help="only the scaling benchmark")
    ap.add_argument("--ns", type=int, nargs="+", default=list(scaling.NS), help="chain sizes (default 2 4 8 16 32)")
    ap.add_argument("--lagrangian-budget", type=float, default=scaling.LAGRANGIAN_BUDGET_S,
                    help="seconds for the Lagrangian closed form over all N (default 600)")
    args = ap.parse_args(argv)
    out = Path("bench/results.json")
    stored = {}
    if out.is_file():
        try:
            stored = json.loads(out.read_text())
        except (OSError, ValueError):
            stored = {}
    result = dict(stored)
    if not args.scaling_only:
        rows = []
        for p in SPECS:
            print(f"benchmarking {p} ...", flush=True)
            rows.append(bench_spec(p))
        result.update(note=__doc__.strip(), results=rows)
        _per_spec_table(rows)
    if not args.no_scaling:
        print(f"scaling benchmark: random non-planar chains N = {', '.join(map(str, args.ns))} "
              f"(Lagrangian budget {args.lagrangian_budget:.0f} s) ...", flush=True)
        load0 = os.getloadavg()[0]
        sc = scaling.run(tuple(args.ns), lagrangian_budget_s=args.lagrangian_budget,
                         progress=lambda m: print(m, flush=True))
        sc["load_average_1min"] = {"start": load0, "end": os.getloadavg()[0]}
        result["scaling"] = sc
        scaling.plot(sc, Path("bench/scaling.png"))
        print(scaling.table(sc))
        print("wrote bench/scaling.png")
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
