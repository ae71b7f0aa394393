"""The cost of the retune box in the step: the step's own per-sample check of every boxed gain
(lo <= p <= hi, fault PARAMS_INVALID) against the same step without the box, both with the params
as an input, expanded to straight-line SX in one C file and timed in interleaved rounds at -O2 as
bench/params_cost.py times them (`python -m bench.retune_cost`; docs/benchmarks.md).

Writes bench/retune_cost.json: per spec the median ns per step of both and their difference.
"""
from __future__ import annotations

import sys
from pathlib import Path

import casadi as ca
import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.params_cost import ROOT, _inputs, time_pair, write_results  # noqa: E402
from vdcgen.controller.step import Controller                              # noqa: E402
from vdcgen.model import Model                                             # noqa: E402
from vdcgen.spec import load_spec                                          # noqa: E402

OUT = Path(__file__).resolve().parent / "retune_cost.json"


def _expanded(ctl, name: str) -> ca.Function:
    f = ctl.step_function().expand()
    return ca.Function(name, f.sx_in(), f.call(f.sx_in()), f.name_in(), f.name_out())


def measure(name: str, progress=print) -> dict:
    model = Model(load_spec(ROOT / "specs" / f"{name}.yaml"))
    boxed = Controller(model)
    bare = Controller(model)
    bare.params_layout.box = None                    # the same step without the box's comparisons
    vals = _inputs(boxed)
    t = time_pair(_expanded(boxed, "step_runtime"), _expanded(bare, "step_folded"), vals, 0)
    a, b = float(np.median(t[:, 0])), float(np.median(t[:, 1]))
    fastest = float(t[:, 0].min()), float(t[:, 1].min())   # the least disturbed round of each, under load
    n_box = len(boxed.params_layout.box.index)
    ops = [_expanded(c, "f").n_instructions() for c in (boxed, bare)]
    progress(f"{name}: with the box ({n_box} entries, {ops[0] - ops[1]} more of {ops[1]} SX instructions) "
             f"{a:.0f} ns, without {b:.0f} ns per step (median); fastest rounds {fastest[0]:.0f} and "
             f"{fastest[1]:.0f} ns: +{fastest[0] - fastest[1]:.0f} ns")
    return {"spec": name, "boxed_entries": n_box, "extra_instructions": ops[0] - ops[1], "instructions": ops[1],
            "boxed_ns": a, "bare_ns": b, "boxed_fastest_ns": fastest[0], "bare_fastest_ns": fastest[1],
            "extra_fastest_ns": fastest[0] - fastest[1]}


def main() -> int:
    return write_results(measure, OUT)


if __name__ == "__main__":
    sys.exit(main())
