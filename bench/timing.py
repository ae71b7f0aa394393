"""How the benchmark compiles and times: one `cc -O2` per library, the C timing loop of
vdcgen.harness, `pinocchio.rnea` through its Python binding, and the machine it ran on."""
from __future__ import annotations

import os
import platform
import subprocess
import time
import timeit
from pathlib import Path

import numpy as np


def compile_object(c_file: Path, timeout: float | None = None) -> tuple[Path, float]:
    """`cc -O2 -std=c99 -fPIC [-fno-semantic-interposition] -c` (the harness's flags, without
    linking): (object file, seconds).

    The one real compilation per library: the shared library and the timing driver are then
    linked from this object (vdcgen.harness accepts it among its `c_files`), so a large
    generated file is not compiled twice.
    """
    from vdcgen.harness.build import BASE_FLAGS, CompileError, compiler_command, shared_flags
    obj = c_file.with_suffix(".o")
    cc = compiler_command()
    pic = [f for f in shared_flags(cc) if f != "-shared"]
    cmd = [*cc, *BASE_FLAGS, *pic, "-c", str(c_file), "-o", str(obj)]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise CompileError(f"C compilation timed out after {timeout} s", cmd=cmd) from exc
    if proc.returncode != 0:
        raise CompileError(f"C compilation of {c_file.name} failed: {proc.stderr[-2000:]}", cmd=cmd,
                           stderr=proc.stderr, returncode=proc.returncode)
    return obj, time.perf_counter() - t0


def compile_objects(c_files, timeout: float | None = None) -> tuple[list[Path], float]:
    """`compile_object` of every file at once, one compiler each (an emitted machine's controller
    step is a translation unit of its own): (objects, wall seconds)."""
    from concurrent.futures import ThreadPoolExecutor
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=max(1, min(len(c_files), os.cpu_count() or 1))) as pool:
        objs = [o for o, _ in pool.map(lambda f: compile_object(Path(f), timeout), c_files)]
    return objs, time.perf_counter() - t0


def calls_for(ns_estimate: float, target_s: float = 0.15) -> int:
    """Calls of a function of about `ns_estimate` ns that fill a timed loop of `target_s`."""
    return int(min(1_000_000, max(50, target_s * 1e9 / max(ns_estimate, 1.0))))


def time_c(c_files, function, inputs, cache_dir, instructions=None, target_s: float = 0.15):
    """vdcgen.harness's C loop (the time_in_c path), best of 3; returns the CLoopResult, whose
    `outputs` are the function's outputs after the last call (checked against Pinocchio)."""
    from vdcgen.harness import run_c_loop
    est = instructions / 6.0 if instructions else 5_000.0      # ~6 instructions per ns here
    return run_c_loop(c_files, function, inputs, calls_for(est, target_s), repeats=3, cache_dir=cache_dir)


def rel_err(a, b) -> float:
    """max |a − b| / max(1, max |b|)."""
    a, b = np.ravel(a), np.ravel(b)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def pinocchio_rnea_ns(pm, q, dq, ddq, target_s: float = 0.2, number: int | None = None) -> float:
    """pinocchio.rnea timed through its Python binding (timeit, best of 5 loops of `number` calls,
    by default as many as fill `target_s`): includes the binding's call overhead."""
    import pinocchio as pin
    data = pm.createData()
    if number is None:
        t1 = timeit.timeit(lambda: pin.rnea(pm, data, q, dq, ddq), number=200) / 200
        number = int(min(200_000, max(100, target_s / max(t1, 1e-9))))
    best = min(timeit.repeat(lambda: pin.rnea(pm, data, q, dq, ddq), number=number, repeat=5))
    return best / number * 1e9


def python_call_overhead_ns() -> float:
    """A no-op Python call through timeit, for scale (the binding adds its own on top)."""
    f = (lambda: None)
    return min(timeit.repeat(f, number=200_000, repeat=5)) / 200_000 * 1e9


def machine() -> dict:
    """CPU, cores, platform, compiler and Python of this run."""
    cpu = ""
    try:
        cpu = next((ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                    if ln.startswith("model name")), "")
    except OSError:
        pass
    from vdcgen.harness.build import compiler_command, compiler_version
    try:
        cc = compiler_version(compiler_command()).splitlines()[0]
    except Exception:   # noqa: BLE001 - informational only
        cc = "?"
    return {"cpu": cpu or platform.processor(), "cores": os.cpu_count(), "platform": platform.platform(),
            "cc": cc, "python": platform.python_version()}
