"""The cost of the step's supervision (issue 20: plausibility, glitch holding, recovery, slew
limit, gain blending; docs/equations.md (E-40)-(E-46)): `<name>_controller_step` of the committed
generated/ against the same spec's step at a base revision from before the supervision, both from
their own manifest's initial state and default parameters at one operating point, timed in C
(`vdcgen.harness.timing`, -O2) in interleaved rounds.

    python -m bench.supervision_cost [--base REV] [--rounds N]

Writes bench/supervision_cost.json: per spec the median ns per step of both, the difference and
the ratio. The base revision defaults to BASE, the last commit before the supervision.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vdcgen.harness.timing import time_in_c                           # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).resolve().parent / "supervision_cost.json"
SPECS = ("hydraulic_2dof", "panda")
BASE = "9b1199d"            # main before issue 20's supervision
CALLS = 5000


def _git_show(rev: str, path: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"], check=True, capture_output=True,
                          text=True).stdout


def _inputs(manifest: dict, sample: dict) -> list[np.ndarray]:
    """The step's inputs in its own order: the manifest's initial state and default parameters,
    the shared operating point for the rest."""
    fn = next(f for f in manifest["functions"] if f["name"].endswith("_controller_step"))
    vals = {"state": np.array(manifest["state_layout"]["initial"], float),
            "params": np.array(manifest["params_layout"]["default"], float), **sample}
    return [np.asarray(vals[p["name"]], float).ravel() for p in fn["inputs"]]


def _sample(spec: str) -> dict:
    """A valid operating point: mid-range joints at rest, the desired pose there, held pressures."""
    import vdcgen
    from vdcgen.controller.step import Controller
    model = vdcgen.load(ROOT / "specs" / f"{spec}.yaml")
    ctl = Controller(model)
    q = np.array([(j.lower + j.upper) / 2 for j in model.joints])
    import pinocchio as pin
    pos, R = ctl.fk(q)
    full = np.concatenate([np.array(pos).ravel(), pin.log3(np.array(R))])
    ncyl, m = len(ctl.layout.cylinders), ctl.m
    return {"chi_d": full[ctl.axes], "dchi_d": np.zeros(m), "ddchi_d": np.zeros(m), "f_d": np.zeros(m),
            "q": q, "dq": np.zeros(model.n_dof), "pa": np.full(ncyl, 8e6), "pb": np.full(ncyl, 4e6),
            "f_contact": np.zeros(m)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default=BASE, help="the revision of the step before the supervision")
    ap.add_argument("--rounds", type=int, default=15)
    a = ap.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory(prefix="vdcgen-supervision-cost-") as tmp:
        for spec in SPECS:
            sample = _sample(spec)
            versions = {}
            for label, rev in (("before", a.base), ("after", None)):
                d = Path(tmp) / label / spec
                d.mkdir(parents=True)
                rel = f"generated/{spec}"
                def copy(f):
                    (d / f).write_text(_git_show(rev, f"{rel}/{f}") if rev else (ROOT / rel / f).read_text())
                copy("manifest.json")
                man = json.loads((d / "manifest.json").read_text())
                units = man.get("c_sources", [f"{spec}.c"])     # one file before issue 24 split off the step
                for f in (*units, f"{spec}.h"):
                    copy(f)
                versions[label] = ([d / u for u in units], _inputs(man, sample))
            times = {k: [] for k in versions}
            for r in range(a.rounds):
                for label in (("before", "after") if r % 2 == 0 else ("after", "before")):
                    c, ins = versions[label]
                    times[label].append(time_in_c(c, f"{spec}_controller_step", ins, CALLS,
                                                  include_dirs=[c[0].parent]))
            med = {k: float(np.median(v)) for k, v in times.items()}
            results[spec] = {"ns_before": med["before"], "ns_after": med["after"],
                             "extra_ns": med["after"] - med["before"], "ratio": med["after"] / med["before"],
                             "rounds": a.rounds, "base": a.base}
            print(f"{spec}: before {med['before']:.0f} ns, after {med['after']:.0f} ns "
                  f"(+{med['after'] - med['before']:.0f} ns, x{med['after'] / med['before']:.2f})", flush=True)
    OUT.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
