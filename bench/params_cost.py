"""The cost of the runtime parameters: the step with its parameters as an input against the same
step with the spec's parameters folded in as constants, both expanded from one CasADi graph into
straight-line SX (so that CasADi folds the constants), in one C file, timed in interleaved rounds
at -O2 (`python -m bench.params_cost`; docs/benchmarks.md).

Writes bench/params_cost.json: per spec the median ns per step of both, their difference and ratio.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vdcgen.controller.step import Controller, initial_state          # noqa: E402
from vdcgen.model import Model                                         # noqa: E402
from vdcgen.spec import load_spec                                      # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).resolve().parent / "params_cost.json"
SPECS = ("hydraulic_2dof", "crane_3dof", "serial_6dof", "panda")
ROUNDS, CALLS = 21, 2000


def _inputs(ctl) -> list[np.ndarray]:
    """A valid operating point: mid-range joints at rest, the desired pose there, held pressures."""
    model = ctl.model
    q = np.array([(j.lower + j.upper) / 2 for j in model.joints])
    pos, R = ctl.fk(q)
    import pinocchio as pin
    full = np.concatenate([np.array(pos).ravel(), pin.log3(np.array(R))])
    ncyl = len(ctl.pressured)
    vals = {"state": initial_state(model), "chi_d": full[ctl.axes], "dchi_d": np.zeros(ctl.m),
            "ddchi_d": np.zeros(ctl.m), "f_d": np.zeros(ctl.m), "q": q, "dq": np.zeros(ctl.n),
            "pa": np.full(ncyl, 8e6), "pb": np.full(ncyl, 6e6), "f_contact": np.zeros(ctl.m),
            "params": ctl.default_params()}
    f = ctl.step_function()
    return [vals[f.name_in(i)] for i in range(f.n_in())]


def _driver(n_in: list[int], with_params: int) -> str:
    """Both functions timed in interleaved rounds; each call nudges the state (input 0), never the
    params (a params entry nudged off the spec's value leaves the retune box: the step would fault)."""
    decl = "\n".join(f"static double in{i}[{max(n, 1)}];" for i, n in enumerate(n_in))
    return f"""#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "both.h"
{decl}
static double out_[64][4096];
static double now(void) {{ struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec * 1e9 + t.tv_nsec; }}
static double run(int (*f)(const double**, double**, long long*, double*, int), int n_args, int calls,
                  double* w, long long* iw) {{
  const double* arg[64]; double* res[64]; int i, k; double t0;
  double* ins[] = {{{", ".join(f"in{i}" for i in range(len(n_in)))}}};
  for (i = 0; i < n_args; ++i) arg[i] = ins[i];
  for (i = 0; i < 64; ++i) res[i] = out_[i];
  t0 = now();
  for (k = 0; k < calls; ++k) {{ in0[0] += 1e-12; f(arg, res, iw, w, 0); }}
  return (now() - t0) / calls;
}}
int main(int argc, char** argv) {{
  int r, rounds = atoi(argv[1]), calls = atoi(argv[2]);
  static double w[1 << 20]; static long long iw[1 << 16];
  FILE* fin = fopen(argv[3], "rb");
  {" ".join(f"if (fread(in{i}, sizeof(double), {n}, fin) != {n}) return 2;" for i, n in enumerate(n_in) if n)}
  fclose(fin);
  for (r = 0; r < rounds; ++r) {{
    double a = run(step_runtime, {len(n_in)}, calls, w, iw);
    double b = run(step_folded, {len(n_in) - with_params}, calls, w, iw);
    printf("%.3f %.3f\\n", a, b);
  }}
  return 0;
}}
"""


def time_pair(first: ca.Function, second: ca.Function, vals, with_params: int) -> np.ndarray:
    """ns per call of `first` (named step_runtime) and `second` (step_folded, `with_params` inputs
    fewer), ROUNDS interleaved rounds of CALLS calls in one C file at -O2: one row per round."""
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        cg = ca.CodeGenerator("both", {"with_header": True, "casadi_int": "long long"})
        cg.add(first)
        cg.add(second)
        cg.generate(str(d) + "/")
        n_in = [v.size for v in vals]
        (d / "main.c").write_text(_driver(n_in, with_params))
        np.concatenate(vals).astype(float).tofile(d / "inputs.bin")
        subprocess.run(["cc", "-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-I", str(d), str(d / "both.c"),
                        str(d / "main.c"), "-lm", "-o", str(d / "bench")], check=True, capture_output=True)
        out = subprocess.run([str(d / "bench"), str(ROUNDS), str(CALLS), str(d / "inputs.bin")],
                             check=True, capture_output=True, text=True).stdout
    return np.array([[float(v) for v in line.split()] for line in out.splitlines()])


def measure(name: str, progress=print) -> dict:
    model = Model(load_spec(ROOT / "specs" / f"{name}.yaml"))
    ctl = Controller(model)
    f = ctl.step_function()
    # both expanded to one SX graph, so that the folded one really has the constants folded in
    fx = f.expand()
    runtime = ca.Function("step_runtime", fx.sx_in(), fx.call(fx.sx_in()), f.name_in(), f.name_out())
    sx = fx.sx_in()
    P = ca.DM(ctl.default_params())
    args = [P if f.name_in(i) == "params" else sx[i] for i in range(f.n_in())]
    keep = [sx[i] for i in range(f.n_in()) if f.name_in(i) != "params"]
    folded = ca.Function("step_folded", keep, fx.call(args), [n for n in f.name_in() if n != "params"], f.name_out())
    vals = _inputs(ctl)
    t = time_pair(runtime, folded, vals, 1)
    a, b = float(np.median(t[:, 0])), float(np.median(t[:, 1]))
    progress(f"{name}: runtime parameters {a:.0f} ns, folded {b:.0f} ns per step: +{a - b:.0f} ns ({a / b:.2f}x)")
    return {"spec": name, "params": int(vals[-1].size), "runtime_ns": a, "folded_ns": b, "extra_ns": a - b,
            "ratio": a / b}


def write_results(measure_one, out: Path) -> int:
    """`measure_one(spec)` for every spec, written to `out` as JSON."""
    rows = [measure_one(s) for s in SPECS]
    out.write_text(json.dumps({"rounds": ROUNDS, "calls": CALLS, "flags": "-O2 -std=c99", "results": rows},
                              indent=2) + "\n")
    print(f"wrote {out}")
    return 0


def main() -> int:
    return write_results(measure, OUT)


if __name__ == "__main__":
    sys.exit(main())
