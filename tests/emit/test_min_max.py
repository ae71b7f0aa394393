"""The emitted C's fmax/fmin are comparisons, not libm calls (vdcgen.emit.c_backend), with C99's
results: a NaN argument gives the other argument. Checked against numpy's fmax/fmin (C99
semantics) and CasADi's own evaluation, on NaN, ±Inf, signed zeros and random values."""
import itertools

import casadi as ca
import numpy as np

from vdcgen.emit.c_backend import generate_c
from vdcgen.emit.function_set import EmittedFunction
from vdcgen.harness import Harness


def test_min_max_without_libm_calls_and_with_c99_results(tmp_path):
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("t_minmax", [x, y], [ca.fmax(x, y), ca.fmin(x, y)], ["x", "y"], ["hi", "lo"])
    sources, hsrc = generate_c("t", [EmittedFunction("minmax", f, "test", {"x": "1", "y": "1", "hi": "1", "lo": "1"})])
    assert list(sources) == ["t.c"]                # no controller step: one translation unit
    csrc = sources["t.c"]
    assert "return fmax(" not in csrc and "return fmin(" not in csrc
    (tmp_path / "t.c").write_text(csrc)
    (tmp_path / "t.h").write_text(hsrc)
    c = Harness.from_sources([tmp_path / "t.c"], cache_dir=tmp_path / "cache")["t_minmax"]
    special = [np.nan, np.inf, -np.inf, 0.0, -0.0, 1.0, -2.5, 1e300]
    rng = np.random.default_rng(0)
    pairs = list(itertools.product(special, special)) + [tuple(v) for v in rng.normal(size=(50, 2))]
    for a, b in pairs:
        hi, lo = (float(np.asarray(v).ravel()[0]) for v in c(a, b))
        want_hi, want_lo = np.fmax(a, b), np.fmin(a, b)
        ca_hi, ca_lo = (float(v) for v in f(a, b))
        for got, want, ref in ((hi, want_hi, ca_hi), (lo, want_lo, ca_lo)):
            if np.isnan(want):
                assert np.isnan(got) and np.isnan(ref), (a, b, got)
            else:              # ±0 compare equal: C99 leaves the sign of a zero result open
                assert got == want == ref, (a, b, got, want, ref)
