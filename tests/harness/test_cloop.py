"""time_in_c: a C driver times the generated function in a loop."""
from __future__ import annotations

import casadi as ca
import numpy as np

from vdcgen.harness import Harness, run_c_loop, time_in_c
from vdcgen.harness.timing import driver_source

from .conftest import generate_c


def test_time_in_c(tmp_path, cache_dir):
    A, v = ca.SX.sym("A", 3, 3), ca.SX.sym("v", 3)
    M = ca.SX.sym("M", ca.Sparsity.lower(3))
    f = ca.Function("timed", [A, v, M], [ca.mtimes(A, v) + ca.sin(v), ca.tril(ca.mtimes(M, A))],
                    ["A", "v", "M"], ["y", "L"])
    src = generate_c([f], tmp_path, "timed_fns")
    rng = np.random.default_rng(0)
    inputs = [rng.normal(size=(3, 3)), rng.normal(size=3), rng.normal(size=(3, 3))]

    ns = time_in_c([src], "timed", inputs, 2000, cache_dir=cache_dir)
    assert isinstance(ns, float) and ns > 0

    res = run_c_loop([src], "timed", inputs, 500, repeats=2, cache_dir=cache_dir)
    assert len(res.ns_per_call_all) == 2 and min(res.ns_per_call_all) == res.ns_per_call > 0
    cf = Harness.from_sources([src], cache_dir=cache_dir)["timed"]
    cf(*inputs)
    for got, want in zip(res.outputs, cf.nz_out):
        np.testing.assert_array_equal(got, want)       # the driver computed the same thing
    assert res.stdin == b"".join(nz.tobytes() for nz in cf.nz_in)   # what the driver read
    # The executable is cached: a second run with other inputs reuses it.
    res2 = run_c_loop([src], "timed", [2 * x for x in inputs], 100, cache_dir=cache_dir)
    assert res2.executable == res.executable


def test_driver_declares_prototypes_itself():
    src = driver_source("foo", ["incref", "checkout", "release", "decref"])
    assert "#include \"" not in src                     # no generated header
    assert "extern int foo(const vdc_real** arg" in src
    assert "CLOCK_MONOTONIC" in src and "foo_checkout()" in src and "foo_alloc_mem" not in src
