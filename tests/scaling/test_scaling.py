"""The scaling benchmark's paths at N = 2 and 4, for correctness only (no timing is asserted)."""
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from bench import chains, fits, lagrangian, plot, report, scaling, timing
from vdcgen.spec import parse_spec

NS = (2, 4)
SEEDS = (0, 1, 2)


def rel(a, b):
    a, b = np.ravel(a), np.ravel(b)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def states(model, k=30, seed=5):
    rng = np.random.default_rng(seed)
    for _ in range(k):
        yield rng.uniform(-2.5, 2.5, size=(3, model.n_dof))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n", NS)
def test_chain_is_random_non_planar_and_valid(n, seed):
    spec = parse_spec(chains.chain_spec_text(n, seed), "<chain>")
    assert len([j for j in spec.joints if j.type != "fixed"]) == n
    axes = np.array([j.axis for j in spec.joints])
    assert np.linalg.matrix_rank(axes) == min(3, n)                # not all parallel: non-planar
    assert all(max(abs(a) for a in j.axis) < 1 - 1e-6 for j in spec.joints)   # never axis-aligned
    assert any(abs(b.inertia.ixy) > 1e-6 for b in spec.bodies)     # full inertia tensors
    assert chains.chain_spec_text(n, seed) == chains.chain_spec_text(n, seed)  # seeded
    assert chains.chain_spec_text(n, seed) != chains.chain_spec_text(n, seed + 1)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n", NS)
def test_vdc_inverse_dynamics_matches_rnea(n, seed):
    model = chains.chain_model(n, seed)
    pm = model.to_pinocchio()
    data = pm.createData()
    for q, dq, ddq in states(model):
        assert rel(model.inverse_dynamics(q, dq, ddq), pin.rnea(pm, data, q, dq, ddq)) <= 1e-9


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n", NS)
def test_lagrangian_form_matches_rnea(n, seed):
    model = chains.chain_model(n, seed)
    pm = model.to_pinocchio()
    data = pm.createData()
    f = lagrangian.lagrangian_function(model.spec)
    for q, dq, ddq in states(model):
        tau, M, C, g = (np.array(v) for v in f(q, dq, ddq))
        tau_ref = pin.rnea(pm, data, q, dq, ddq)
        assert rel(M @ ddq + C @ dq + g.ravel(), tau_ref) <= 1e-9
        assert rel(tau, tau_ref) <= 1e-9
        Mp = pin.crba(pm, data, q)
        assert rel(M, np.triu(Mp) + np.triu(Mp, 1).T) <= 1e-9
        assert rel(g, pin.computeGeneralizedGravity(pm, data, q)) <= 1e-9
        Md = sum(dq[k] * np.array(scaling_dM(f, model, q, k)) for k in range(model.n_dof))
        S = Md - 2 * C                                              # Ṁ − 2C is skew-symmetric
        assert np.max(np.abs(S + S.T)) <= 1e-6 * max(1.0, np.max(np.abs(Md)))   # central differences


def scaling_dM(f, model, q, k, h=1e-6):
    e = np.zeros(model.n_dof)
    e[k] = h
    z = np.zeros(model.n_dof)
    return (np.array(f(q + e, z, z)[1]) - np.array(f(q - e, z, z)[1])) / (2 * h)


def test_lagrangian_without_cse_is_the_same_function():
    model = chains.chain_model(4, 0)
    a, b = lagrangian.lagrangian_function(model.spec), lagrangian.lagrangian_function(model.spec, cse=False)
    for q, dq, ddq in states(model, 5):
        for x, y in zip(a(q, dq, ddq), b(q, dq, ddq)):
            assert rel(np.array(x), np.array(y)) <= 1e-12


@pytest.mark.parametrize("n", NS)
def test_compiled_c_matches_rnea(n, tmp_path):
    """The emitted VDC library and the emitted Lagrangian, compiled as the benchmark compiles them."""
    from vdcgen.emit.writer import write_directory
    from vdcgen.harness import Harness
    model = chains.chain_model(n, 0)
    write_directory(model, tmp_path / model.name, progress=lambda *a: None)
    from vdcgen.emit.manifest import c_sources
    objs, _ = timing.compile_objects(c_sources(tmp_path / model.name, diagnostics=False))
    h = Harness.from_sources(objs, cache_dir=tmp_path / "cache")
    f_id = h[f"{model.name}_inverse_dynamics"]
    assert f"{model.name}_controller_step" in h.library.names() or h.library.has_symbol(
        f"{model.name}_controller_step")
    lag = lagrangian.lagrangian_function(model.spec, f"{model.name}_lagrangian")
    hl = Harness.from_sources([lagrangian.write_lagrangian_c(lag, tmp_path / "lag")], cache_dir=tmp_path / "cache")
    f_l = hl[f"{model.name}_lagrangian"]
    pm = model.to_pinocchio()
    data = pm.createData()
    for q, dq, ddq in states(model, 20):
        ref = pin.rnea(pm, data, q, dq, ddq)
        assert rel(f_id(q, dq, ddq)[0], ref) <= 1e-9
        assert rel(f_l(q, dq, ddq)[0], ref) <= 1e-9


def test_fit_exponent_and_crossover():
    ns = [2, 4, 8, 16]
    fit = fits.fit_exponent(ns, [3.0 * n ** 1.5 for n in ns])
    assert fit["exponent"] == pytest.approx(1.5) and fit["coefficient"] == pytest.approx(3.0)
    assert fits.fit_exponent([2], [1.0]) is None
    c = fits.crossover(ns, [n ** 3 for n in ns], [10.0 * n for n in ns])
    assert c["first_measured_n_lagrangian_slower"] == 4
    assert c["fitted_crossover_n"] == pytest.approx(10 ** 0.5)


def test_benchmarks_are_outside_the_runtime_package():
    """bench/ is a top-level folder: the wheel (packages vdcgen*) holds no benchmark code."""
    import bench
    root = Path(__file__).resolve().parents[2]
    assert Path(bench.__file__).resolve().parent == root / "bench"
    assert not any((root / "vdcgen" / f).exists() for f in ("bench.py", "scaling.py", "bench"))
    assert 'include = ["vdcgen*"]' in (root / "pyproject.toml").read_text()
    assert not [p for p in (root / "vdcgen").rglob("*.py") if "import bench" in p.read_text() or "from bench" in p.read_text()]


def test_benchmark_pipeline_small(tmp_path):
    """The whole `make bench` scaling path at N = 2 and 4 with tiny timing loops: every measured
    C function is checked against pinocchio.rnea inside; here only structure and correctness."""
    res = scaling.run(NS, lagrangian_budget_s=300, progress=lambda *a: None, target_s=0.002)
    assert [r["n"] for r in res["vdc"]] == list(NS)
    assert [r["n"] for r in res["lagrangian"] if r["finished"]] == list(NS)
    for r in res["vdc"]:
        assert r["inverse_dynamics_rel_err_vs_rnea"] <= 1e-9
        assert r["codegen_s"] > 0 and r["c_compile_s"] > 0 and r["inverse_dynamics_ns"] > 0
        if res["valgrind"]:
            assert r["inverse_dynamics_instructions"] > 0 and r["controller_step_instructions"] > 0
    for r in res["lagrangian"]:
        assert r["tau_rel_err_vs_rnea"] <= 1e-9
    assert res["fits"]["vdc_controller_step_ns"]["points"] == 2
    json.dumps(res)                                   # stored as JSON by bench/run.py
    text = report.table(res)
    assert "growth exponents" in text and "Lagrangian form: largest N 4" in text
    plot.plot(res, tmp_path / "scaling.png")
    assert (tmp_path / "scaling.png").stat().st_size > 10_000
