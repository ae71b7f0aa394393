"""CasADi-generated C, compiled and called through the harness, equals the CasADi Function."""
from __future__ import annotations

import zlib

import casadi as ca
import numpy as np
import pytest

from vdcgen.errors import VdcgenError
from vdcgen.harness import CallError, CFunction, Harness, HarnessError, Sparsity

from .conftest import generate_c

N_SAMPLES = 1000
RTOL = 1e-12


def _vec() -> ca.Function:
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    y = ca.sin(x) * p[0] + ca.exp(-x**2) * p[1] + ca.atan2(x[0], 1 + x[1]**2)
    s = ca.sumsqr(x) * ca.cos(p[1]) + ca.log(1 + p[0]**2)
    return ca.Function("vec", [x, p], [y, s], ["x", "p"], ["y", "s"])


def _mat() -> ca.Function:
    A, v = ca.SX.sym("A", 3, 3), ca.SX.sym("v", 3)
    return ca.Function("mat", [A, v],
                       [ca.mtimes(A, v), ca.mtimes(A.T, A) + ca.sin(A), ca.mtimes(v.T, A),
                        ca.det(A)],
                       ["A", "v"], ["Av", "AtA", "vtA", "detA"])


def _sparse() -> ca.Function:
    x = ca.SX.sym("x", 4)
    M = ca.SX.sym("M", ca.Sparsity.lower(3))              # sparse matrix input
    r = ca.vertcat(x[0]**2, x[1] * x[0], ca.sin(x[2]), x[3] * x[1])
    J = ca.jacobian(r, x)                                  # 4x4 with structural zeros
    L = ca.tril(ca.mtimes(x, x.T))                         # lower-triangular pattern
    E = ca.SX(5, 2)                                        # column 1 structurally empty
    E[1, 0], E[4, 0] = x[0] * x[3], ca.cos(x[1])
    Mx = ca.mtimes(M, x[:3])
    return ca.Function("sparse", [x, M], [J, L, E, Mx, M * 2], ["x", "M"],
                       ["J", "L", "E", "Mx", "M2"])


def _mxmap() -> ca.Function:
    """MX calling a mapped SX function: uses sz_arg > n_in and the w workspace."""
    z = ca.SX.sym("z", 3)
    g = ca.Function("g_inner", [z], [ca.sin(z) * z[0] + ca.mtimes(z.T, z)])
    X, a = ca.MX.sym("X", 3, 4), ca.MX.sym("a")
    Y = g.map(4)(X * a)
    return ca.Function("mxmap", [X, a], [Y, ca.sum1(ca.sum2(Y))], ["X", "a"], ["Y", "total"])


def _defaults() -> ca.Function:
    x, k = ca.SX.sym("x", 2), ca.SX.sym("k")
    return ca.Function("defaults", [x, k], [x * k], ["x", "k"], ["y"], {"default_in": [0, 3.0]})


FUNCTIONS = {f.name(): f for f in (_vec(), _mat(), _sparse(), _mxmap(), _defaults())}


@pytest.fixture(scope="module")
def harness(tmp_path_factory, cache_dir):
    src = generate_c(list(FUNCTIONS.values()), tmp_path_factory.mktemp("gen"), "harness_fns")
    return Harness.from_sources([src], cache_dir=cache_dir)


def _random_input(sp: ca.Sparsity, rng) -> np.ndarray:
    """Dense random array of the input's shape (all entries set, also structural zeros)."""
    a = rng.normal(scale=1.5, size=(sp.size1(), sp.size2()))
    return a[:, 0] if sp.size2() == 1 else a


def _reference(f: ca.Function, inputs) -> list[np.ndarray]:
    args = [ca.project(ca.DM(np.atleast_2d(x.T).T if x.ndim == 1 else x), f.sparsity_in(i))
            for i, x in enumerate(inputs)]
    outs = f.call(args)
    dense = [np.array(o.full()) for o in outs]
    return [d[:, 0] if d.shape[1] == 1 else d for d in dense]


def _rel_err(c: np.ndarray, r: np.ndarray) -> float:
    scale = np.max(np.abs(r), initial=0.0)
    diff = np.max(np.abs(c - r), initial=0.0)
    return diff / scale if scale > 0 else (0.0 if diff == 0 else np.inf)


@pytest.mark.parametrize("name", ["vec", "mat", "sparse", "mxmap"])
def test_matches_casadi_at_random_inputs(harness, name):
    f, cf = FUNCTIONS[name], harness[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    outs_into = [np.empty(s) for s in cf.output_shapes]
    worst = 0.0
    for _ in range(N_SAMPLES):
        inputs = [_random_input(f.sparsity_in(i), rng) for i in range(f.n_in())]
        ref = _reference(f, inputs)
        got = cf(*inputs)
        cf.call_into(inputs, outs_into)
        assert len(got) == len(ref)
        for g, gi, r in zip(got, outs_into, ref):
            assert g.shape == r.shape and gi.shape == r.shape
            worst = max(worst, _rel_err(g, r), _rel_err(gi, r))
    assert worst <= RTOL, f"{name}: worst relative error {worst:.3e}"


def test_metadata(harness):
    assert harness.names() == sorted(FUNCTIONS)
    for name, f in FUNCTIONS.items():
        cf = harness[name]
        assert cf.n_in == f.n_in() and cf.n_out == f.n_out()
        assert cf.input_names == tuple(f.name_in()) and cf.output_names == tuple(f.name_out())
        for i in range(f.n_in()):
            sp = f.sparsity_in(i)
            assert cf.input_sparsity[i].nnz == sp.nnz()
            assert cf.input_sparsity[i].row == tuple(sp.row())
            assert cf.input_sparsity[i].colind == tuple(sp.colind())
        for i in range(f.n_out()):
            sp = f.sparsity_out(i)
            assert cf.output_sparsity[i].colind == tuple(sp.colind())
            assert cf.output_sparsity[i].row == tuple(sp.row())
            assert cf.output_sparsity[i].shape == sp.shape
    m = harness["mat"]
    assert m.input_shapes == ((3, 3), (3,))
    assert m.output_shapes == ((3,), (3, 3), (1, 3), (1,))
    assert harness["mxmap"].work_sizes["sz_arg"] > 2    # scratch slots beyond n_in
    assert harness["vec"] is harness["vec"]             # built once, cached
    assert "nope" not in harness
    with pytest.raises(KeyError):
        harness["nope"]


def test_sparse_layout(harness):
    """Structural zeros are dropped on input and zero-filled on output."""
    cf = harness["sparse"]
    x = np.array([1.0, 2.0, 3.0, 4.0])
    M = np.arange(1.0, 10.0).reshape(3, 3)        # upper entries are outside the pattern
    J, L, E, Mx, M2 = cf(x, M)
    np.testing.assert_array_equal(M2, 2 * np.tril(M))
    np.testing.assert_array_equal(Mx, np.tril(M) @ x[:3])
    np.testing.assert_array_equal(L, np.tril(np.outer(x, x)))
    assert E.shape == (5, 2) and np.all(E[:, 1] == 0) and E[1, 0] == 4.0
    assert J[0, 1] == 0 and J[0, 0] == 2.0
    assert cf.nz_in[1].size == 6                  # lower(3) nonzeros only
    # Outputs are fresh arrays (not views of the internal buffers).
    J2 = cf(2 * x, M)[0]
    assert J[0, 0] == 2.0 and J2[0, 0] == 4.0


def test_input_forms_and_errors(harness):
    m = harness["mat"]
    A, v = np.eye(3), np.array([1.0, 2.0, 3.0])
    ref = m(A, v)
    for vv in (v.reshape(3, 1), v.tolist(), v.astype(np.int64)):
        for g, r in zip(m(A.tolist(), vv), ref):
            np.testing.assert_array_equal(g, r)
    with pytest.raises(CallError, match="'v'"):
        m(A, np.ones(4))
    with pytest.raises(CallError, match="expected 2 inputs"):
        m(A)
    with pytest.raises(CallError, match="shape"):
        m.call_into([A, v], [np.empty(3), np.empty((2, 2)), np.empty((1, 3)), np.empty(1)])
    assert issubclass(CallError, VdcgenError) and issubclass(CallError, ValueError)


def test_call_into_skips_none_outputs(harness):
    m = harness["mat"]
    A, v = np.arange(9.0).reshape(3, 3), np.array([1.0, -1.0, 2.0])
    Av = np.full(3, np.nan)
    m.call_into([A, v], [Av, None, None, None])
    np.testing.assert_array_equal(Av, A @ v)
    full = m(A, v)                                # the skipped res slots are restored
    assert np.allclose(full[1], A.T @ A + np.sin(A))


def test_defaults_and_none_inputs(harness):
    d = harness["defaults"]
    (y,) = d(np.array([1.0, 2.0]), None)          # k defaults to 3
    np.testing.assert_array_equal(y, [3.0, 6.0])
    (y,) = d(None, 5.0)                           # x defaults to 0
    np.testing.assert_array_equal(y, [0.0, 0.0])


def test_raw_buffers(harness):
    v = harness["vec"]
    v.nz_in[0][:] = [0.1, 0.2, 0.3]
    v.nz_in[1][:] = [1.0, 2.0]
    v.call_raw()
    y, s = _reference(FUNCTIONS["vec"], [np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0])])
    assert _rel_err(v.nz_out[0], y) <= RTOL and _rel_err(v.nz_out[1], s) <= RTOL


def test_independent_instances_and_close(harness):
    lib = harness.library
    a, b = CFunction(lib, "vec"), CFunction(lib, "vec")
    x, p = np.ones(3), np.array([1.0, 0.5])
    ya = a(x, p)[0]
    b(2 * x, p)
    np.testing.assert_array_equal(a.nz_out[0], ya)   # b has its own buffers
    with b:
        pass
    assert b.closed
    with pytest.raises(HarnessError, match="closed"):
        b(x, p)
    b.close()                                        # idempotent
    with pytest.raises(HarnessError, match="no CasADi function"):
        CFunction(lib, "does_not_exist")


def test_sparsity_compact_decoding():
    dense = Sparsity.from_compact([2, 3, 1])
    assert dense.colind == (0, 2, 4, 6) and dense.row == (0, 1) * 3 and dense.is_dense
    sp = ca.Sparsity.lower(3)
    dec = Sparsity.from_compact(sp.compress())
    assert dec.colind == tuple(sp.colind()) and dec.row == tuple(sp.row())
    empty = Sparsity.from_compact([4, 1, 0, 0])
    assert empty.nnz == 0 and empty.dense_shape == (4,)
