"""The per-spec benchmark: the reference specs' emitted C against Pinocchio, same machine and model.

For each spec: codegen and C compile time, and the time per call of the emitted inverse dynamics,
regressor and controller step in a C loop (vdcgen.harness.time_in_c), so Python overhead does not
hide them. Pinocchio's RNEA is timed through its Python binding; that time includes the
binding's call overhead, so the ratio is an upper bound on how fast the C is relative to
Pinocchio's C++.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from .timing import pinocchio_rnea_ns

SPECS = ["specs/hydraulic_2dof.yaml", "specs/crane_3dof.yaml", "specs/serial_6dof.yaml"]


def _step_inputs(model, f):
    """The controller step's inputs: its initial state, chamber pressures of 1 MPa, the spec's runtime
    parameters, 0.1 elsewhere."""
    from vdcgen.controller.params import default_params
    from vdcgen.controller.step import initial_state
    return [initial_state(model)] + [default_params(model).reshape(f.size_in(i)) if f.name_in(i) == "params" else
                                     np.full(f.size_in(i), 1e6 if f.name_in(i) in ("pa", "pb") else 0.1)
                                     for i in range(1, f.n_in())]


def bench_spec(path: str) -> dict:
    import vdcgen
    from vdcgen.emit.function_set import function_set
    from vdcgen.emit.manifest import c_sources
    from vdcgen.emit.writer import write_directory
    from vdcgen.harness import compile_library, time_in_c
    model = vdcgen.load(path)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / model.name
        t0 = time.perf_counter()
        timings = write_directory(model, out, progress=lambda *a: None)
        codegen_s = time.perf_counter() - t0
        c_files = c_sources(out)
        cache = Path(tmp) / "cache"
        t0 = time.perf_counter()
        compile_library(c_files, cache_dir=cache)
        compile_s = time.perf_counter() - t0
        rng = np.random.default_rng(0)
        q = rng.uniform([j.lower for j in model.joints], [j.upper for j in model.joints])
        dq, ddq = rng.normal(size=(2, model.n_dof))
        id_ns = time_in_c(c_files, f"{model.name}_inverse_dynamics", [q, dq, ddq], 200_000, cache_dir=cache)
        w, V, dV, g = rng.normal(size=3), rng.normal(size=6), rng.normal(size=6), rng.normal(size=3)
        reg_ns = time_in_c(c_files, f"{model.name}_regressor", [w, V, dV, g], 200_000, cache_dir=cache)
        fs = {e.short: e.function for e in function_set(model)}
        step_ns = None
        if "controller_step" in fs:
            step_ns = time_in_c(c_files, f"{model.name}_controller_step", _step_inputs(model, fs["controller_step"]),
                                100_000, cache_dir=cache)
    pin_ns = pinocchio_rnea_ns(model.to_pinocchio(), q, dq, ddq, number=20_000)
    return {"spec": model.name, "n_dof": model.n_dof, "codegen_s": codegen_s, "symbolic_s": timings["symbolic_s"],
            "c_compile_s": compile_s, "c_lines": timings["c_lines"],
            "inverse_dynamics_ns": id_ns, "regressor_ns": reg_ns, "controller_step_ns": step_ns,
            "pinocchio_rnea_python_ns": pin_ns, "ratio_inverse_dynamics_to_rnea": id_ns / pin_ns,
            "ratio_regressor_to_rnea": reg_ns / pin_ns}


def table(rows) -> str:
    hdr = f"{'spec':<16}{'codegen s':>10}{'cc s':>8}{'ID ns':>9}{'Y ns':>8}{'step ns':>9}{'rnea ns':>9}{'ID/rnea':>9}{'Y/rnea':>8}"
    lines = [hdr]
    for r in rows:
        step = f"{r['controller_step_ns']:.0f}" if r["controller_step_ns"] else "-"
        lines.append(f"{r['spec']:<16}{r['codegen_s']:>10.2f}{r['c_compile_s']:>8.2f}{r['inverse_dynamics_ns']:>9.0f}"
                     f"{r['regressor_ns']:>8.0f}{step:>9}{r['pinocchio_rnea_python_ns']:>9.0f}"
                     f"{r['ratio_inverse_dynamics_to_rnea']:>9.2f}{r['ratio_regressor_to_rnea']:>8.2f}")
    lines.append("rnea is timed through Python (binding overhead included); C through a C loop. "
                 "See bench/results.json.")
    return "\n".join(lines)
