"""The rendered impedance (E-64) of summary.json: its derivative against scipy.signal, its fit
against a mass-spring-damper integrated by scipy.integrate.solve_ivp (known K, D, M), the
conditioning's nulls, the force filter's low-frequency terms against sympy's series, and the rig's
impedance-2 end to end (the compliant Y axis within 10 % of K_d and D_d)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import savgol_filter

from vdcgen.sim import impedance_fit as fit
from vdcgen.sim.tables import rendered_impedance_table as rendered_impedance_lines

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "hydraulic_2dof.yaml"
TS = 0.003
K, D, M = 1.1e4, 2.2e3, 70.0          # the rig's Y axis, with the ramp filter's mass


@pytest.mark.parametrize("window, order", [(11, 3), (5, 2), (31, 3), (9, 4)])
def test_the_derivative_is_scipys_savgol(window, order):
    y = np.random.default_rng(window).normal(size=(300, 3)).cumsum(axis=0)
    ours = fit.savgol_derivative(y, window, order, TS)
    theirs = savgol_filter(y, window, order, deriv=1, delta=TS, mode="interp", axis=0)
    assert np.max(np.abs(ours - theirs)) <= 1e-9 * np.max(np.abs(theirs))
    assert np.allclose(fit.savgol_derivative(y[:, 0], window, order, TS), theirs[:, 0], rtol=0, atol=1e-9 * np.abs(theirs).max())


def _mass_spring_damper(force, duration=8.0, k=K, d=D, m=M):
    """e(t), ė(t) of m ë + d ė + k e = f(t) from rest, sampled every TS (scipy's integrator, tight)."""
    t = np.arange(0.0, duration, TS)
    sol = solve_ivp(lambda s, x: [x[1], (force(s) - d * x[1] - k * x[0]) / m], (0.0, t[-1]), [0.0, 0.0],
                    t_eval=t, method="DOP853", rtol=1e-10, atol=1e-12, max_step=TS)
    return t, sol.y[0], sol.y[1]


def _multisine(s):
    return sum(a * math.sin(2 * math.pi * f * s + p) for a, f, p in ((800.0, 0.3, 0.0), (400.0, 1.7, 1.0), (200.0, 4.1, 2.0)))


def test_the_fit_recovers_a_known_mass_spring_damper_from_noisy_samples():
    t, e, de = _mass_spring_damper(_multisine)
    rng = np.random.default_rng(1)
    f = np.array([_multisine(s) for s in t]) + rng.normal(0.0, 5.0, len(t))      # a 5 N rms force noise
    e_n = e + rng.normal(0.0, 1e-6, len(t))                                        # 1 µm, 0.1 mm/s of motion noise
    de_n = de + rng.normal(0.0, 1e-4, len(t))
    dde = fit.savgol_derivative(de_n, fit.savgol_window(TS), fit.SAVGOL_ORDER, TS)
    w = t > 1.0
    r = fit.fit_axis(f[w], e_n[w], de_n[w], dde[w], K, D, D, M)
    assert "reason" not in r and r["samples"] == int(np.sum(w))
    assert abs(r["K"] / K - 1) < 0.01 and abs(r["D"] / D - 1) < 0.02 and abs(r["M"] / M - 1) < 0.05
    assert 4.0 < r["fit_rms_N"] < 7.0                          # the noise, and nothing the model left out
    assert r["condition"] < 10 and abs(r["K"] - K) < r["K_uncertainty"] < 0.05 * K
    assert "note" not in r


def test_the_summary_entry_names_every_axis_and_nulls_the_unexcited_one():
    """`rendered_impedance` over a two-axis record: the mass-spring-damper on x, no force on y
    (its motion is tracking error: the frictionless surface's tangent), the window masking both."""
    t, e, de = _mass_spring_damper(_multisine)
    f = np.array([_multisine(s) for s in t])
    n = len(t)
    rec = {"Gf": np.column_stack([f, np.zeros(n)]), "f_d": np.zeros((n, 2)), "e": np.column_stack([e, 1e-3 * np.sin(t)]),
           "Gf_used": np.column_stack([f, np.zeros(n)]), "f_pred": np.column_stack([K * e + D * de, np.zeros(n)])}
    sig = {"axes": ["x", "y"], "de": np.column_stack([de, 1e-3 * np.cos(t)])}
    info = {"K_d": [[K, 0], [0, K]], "D_d": [[D, 0], [0, D]], "Ts": TS, "force_filter_hz": 2.0, "force_filter_type": "ramp"}
    window = t > 1.0
    out = fit.rendered_impedance(rec, sig, info, window)
    assert list(out) == ["x", "y"]
    x, y = out["x"], out["y"]
    assert abs(x["K"] / K - 1) < 0.005 and abs(x["D"] / D - 1) < 0.01 and abs(x["M"] / M - 1) < 0.02
    assert x["M_expected"] == pytest.approx(K / (2 * math.pi * 2.0) ** 2) and x["D_expected"] == D
    assert x["deviation_parts"]["force_used_N"] == 0.0
    assert y["K"] is None and y["D"] is None and y["M"] is None and "no force" in y["reason"]
    none = fit.rendered_impedance(rec, sig, info, np.zeros(n, bool))
    assert all(v["reason"] == "no contact window" and v["K"] is None for v in none.values())
    short = fit.rendered_impedance(rec, sig, info, t < 10 * TS)
    assert "fewer than" in short["x"]["reason"]
    assert json.loads(json.dumps(out))["x"]["K"] == x["K"]


def test_collinear_motion_is_null_and_a_missing_acceleration_drops_only_m():
    t = np.arange(0.0, 2.0, TS)
    lam = 3.0
    e = 0.01 * np.exp(-lam * t)                  # ė = −λ e, ë = λ² e: K, D and M cannot be told apart
    de, dde = -lam * e, lam ** 2 * e
    f = K * e + D * de
    r = fit.fit_axis(f, e, de, dde, K, D, D, 0.0)
    assert r["K"] is None and r["D"] is None and "ill-conditioned" in r["reason"] and r["condition"] > fit.KAPPA_MAX
    de = 0.01 * (1 + 0.5 * np.sin(3 * t))        # ë given as 0: K and D still determined, M not
    ramp = 0.002 + np.cumsum(de) * TS
    f = K * ramp + D * de + np.random.default_rng(2).normal(0, 1.0, len(t))
    r = fit.fit_axis(f, ramp, de, np.zeros_like(t), K, D, D, 0.0)
    assert r["M"] is None and "reason_M" in r
    assert abs(r["K"] / K - 1) < 0.01 and abs(r["D"] / D - 1) < 0.02
    still = fit.fit_axis(np.full(100, 50.0), np.zeros(100), np.zeros(100), np.zeros(100), K, D, D, 0.0)
    assert still["K"] is None and "unexcited" in still["reason"]


@pytest.mark.parametrize("kind", ["ramp", "lowpass"])
def test_the_filters_low_frequency_terms_are_the_series_of_the_rendered_impedance(kind):
    """The loop renders (P-30) for the filtered force: Gf = (K_d + D_d s)/H(s) e. Its series in s to
    second order (sympy) gives the expected D (s¹) and M (s²)."""
    import sympy as sp
    s, w, z = sp.symbols("s omega zeta", positive=True)
    Kd, Dd, fc, zeta = 1.0e6, 1.0e5, 2.0, 0.5
    H = (w ** 2 + 2 * z * w * s) / (s ** 2 + 2 * z * w * s + w ** 2) if kind == "ramp" else w / (s + w)
    series = sp.series((Kd + Dd * s) / H, s, 0, 3).removeO().subs({w: 2 * sp.pi * fc, z: zeta})
    D_exp, M_exp = fit.expected_terms(Kd, Dd, fc, kind)
    assert float(series.coeff(s, 0)) == pytest.approx(Kd, rel=1e-12)
    assert float(series.coeff(s, 1)) == pytest.approx(D_exp, rel=1e-12)
    assert float(series.coeff(s, 2)) == pytest.approx(M_exp, rel=1e-12)
    assert fit.expected_terms(Kd, Dd, None, None) == (Dd, 0.0)


@pytest.fixture(scope="module")
def impedance_2(tmp_path_factory):
    from vdcgen.sim.loop import run
    from vdcgen.sim.scenario import load_scenario
    from vdcgen.sim.summary import analyse, json_text
    sc = load_scenario("impedance-2", SPEC)
    rec, info = run(SPEC, sc, tmp_path_factory.mktemp("gen"), lambda *_: None)
    return json.loads(json_text(analyse(rec, info, info["scenario"])))


def test_the_rigs_compliant_axis_renders_its_design(impedance_2):
    """impedance-2 (k = 1e5): the fit of the run's own motion and true force gives the compliant Y
    axis within 10 % of K_d and D_d, and the ramp filter's mass K_d/ω² (70 kg) within a factor 2."""
    y = impedance_2["rendered_impedance"]["y"]
    assert y["samples"] > 1000 and y["condition"] < 10
    assert abs(y["K"] / 1.1e4 - 1) < 0.10 and abs(y["D"] / 2.2e3 - 1) < 0.10
    assert 0.5 < y["M"] / y["M_expected"] < 2.0 and y["fit_rms_N"] < 30.0
    x = impedance_2["rendered_impedance"]["x"]
    assert x["K"] is not None and x["K_d"] == 1e6
    assert abs(x["K"] / 1e6 - 1) <= fit.MISS or "velocity loops" in x["note"]
    lines = rendered_impedance_lines([impedance_2])
    assert sum(ln.startswith("| impedance-2 |") for ln in lines) == 2


@pytest.mark.parametrize("column", [0, 1, 2, 3])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_non_finite_sample_in_the_window_is_null_with_its_reason(column, bad):
    """A diverged run's record: a NaN or inf in f, e, ė or ë gives no fit and says so (it raised
    LinAlgError from the SVD, or returned K = NaN that summary.json turned into a bare null)."""
    t = np.arange(0.0, 2.0, TS)
    cols = [K * 1e-3 * np.sin(3 * t), 1e-3 * np.sin(3 * t), 3e-3 * np.cos(3 * t), -9e-3 * np.sin(3 * t)]
    cols[column] = np.where(t > 1.5, bad, cols[column])
    r = fit.fit_axis(*cols, K, D, D, M)
    assert r["K"] is None and r["D"] is None and r["M"] is None and "non-finite" in r["reason"]
    assert json.loads(json.dumps(r, allow_nan=False))["samples"] == len(t)


def test_the_derivative_of_a_record_shorter_than_its_window_is_nan_not_an_exception():
    d = fit.savgol_derivative(np.arange(7.0), 11, 3, TS)
    assert d.shape == (7,) and np.all(np.isnan(d))


def test_a_coupled_axis_is_null_not_fitted_against_its_diagonal():
    """K_d or D_d with off-diagonal terms (the spec allows an n x n matrix): (E-64) fits one axis
    alone, so a coupled axis gets no fit and says why (its K was compared with K_d[i, i] while the
    coupling's force went into the residual); an uncoupled axis of the same run is still fitted."""
    t, e, de = _mass_spring_damper(_multisine)
    f = np.array([_multisine(s) for s in t])
    n = len(t)
    rec = {"Gf": np.column_stack([f, f, f]), "f_d": np.zeros((n, 3)), "e": np.column_stack([e, e, e]),
           "Gf_used": np.column_stack([f, f, f]), "f_pred": np.column_stack([f, f, f])}
    sig = {"axes": ["x", "y", "z"], "de": np.column_stack([de, de, de])}
    info = {"K_d": [[K, 0.1 * K, 0], [0.1 * K, K, 0], [0, 0, K]], "D_d": [[D, 0, 0], [0, D, 0], [0, 0, D]], "Ts": TS,
            "force_filter_hz": None, "force_filter_type": None}
    out = fit.rendered_impedance(rec, sig, info, t > 1.0)
    for axis in "xy":
        assert out[axis]["K"] is None and "coupled" in out[axis]["reason"]
    assert abs(out["z"]["K"] / K - 1) < 0.005
    info["K_d"], info["D_d"] = info["D_d"], [[D, 0, 0], [0, D, 0.5 * D], [0, 0, D]]
    out = fit.rendered_impedance(rec, sig, info, t > 1.0)
    assert out["x"]["K"] is not None and out["y"]["K"] is None and "coupled" in out["y"]["reason"]


def test_the_reports_row_says_why_m_is_missing():
    """A fit without M (ë collinear) shows '—' for M and its reason_M in 'why not' (the column was
    empty: the row did not say why M was missing)."""
    t = np.arange(0.0, 2.0, TS)
    de = 0.01 * (1 + 0.5 * np.sin(3 * t))
    ramp = 0.002 + np.cumsum(de) * TS
    r = fit.fit_axis(K * ramp + D * de + np.random.default_rng(2).normal(0, 1.0, len(t)), ramp, de,
                     np.zeros_like(t), K, D, D, 0.0)
    row = rendered_impedance_lines([{"scenario": "s", "rendered_impedance": {"y": r}}])[4]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:2] == ["s", "y"] and cells[6] == "—" and cells[-1] == r["reason_M"]
