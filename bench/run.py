"""`make bench`: the per-spec benchmark, then the scaling study; writes bench/results.json.

The per-spec table (bench/specs.py): the reference specs' emitted C against Pinocchio on the same
machine and model. Then the scaling study (bench/scaling.py, docs/benchmarks.md): random
non-planar chains of N = 2 ... 32 DOF, VDC against pinocchio.rnea and a Lagrangian closed form,
stored under "scaling" in bench/results.json, plotted in bench/scaling.png.
Options: --no-scaling, --scaling-only (the other part's stored results are kept), --ns N ...,
--lagrangian-budget SECONDS. Run from the repository: `python -m bench` or `python bench/run.py`.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

if __package__ in (None, ""):                       # `python bench/run.py`: the repository on the path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench import scaling, specs                     # noqa: E402
from bench.plot import plot                          # noqa: E402
from bench.report import table                       # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results.json"
PLOT = RESULTS.with_name("scaling.png")


def _arguments(argv):
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    ap.add_argument("--no-scaling", action="store_true", help="only the per-spec table")
    ap.add_argument("--scaling-only", action="store_true", help="only the scaling benchmark")
    ap.add_argument("--ns", type=int, nargs="+", default=list(scaling.NS), help="chain sizes (default 2 4 8 16 32)")
    ap.add_argument("--lagrangian-budget", type=float, default=scaling.LAGRANGIAN_BUDGET_S,
                    help="seconds for the Lagrangian closed form over all N (default 600)")
    return ap.parse_args(argv)


def _stored() -> dict:
    try:
        return json.loads(RESULTS.read_text()) if RESULTS.is_file() else {}
    except (OSError, ValueError):
        return {}


def main(argv=None) -> int:
    args = _arguments(argv)
    result = _stored()
    if not args.scaling_only:
        rows = []
        for p in specs.SPECS:
            print(f"benchmarking {p} ...", flush=True)
            rows.append(specs.bench_spec(p))
        result.update(note=specs.__doc__.strip(), results=rows)
        print(specs.table(rows))
    if not args.no_scaling:
        print(f"scaling benchmark: random non-planar chains N = {', '.join(map(str, args.ns))} "
              f"(Lagrangian budget {args.lagrangian_budget:.0f} s) ...", flush=True)
        load0 = os.getloadavg()[0]
        sc = scaling.run(tuple(args.ns), lagrangian_budget_s=args.lagrangian_budget,
                         progress=lambda m: print(m, flush=True))
        sc["load_average_1min"] = {"start": load0, "end": os.getloadavg()[0]}
        result["scaling"] = sc
        plot(sc, PLOT)
        print(table(sc))
        print("wrote bench/scaling.png")
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    print("wrote bench/results.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
