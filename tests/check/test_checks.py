"""The stability checks against the paper's statements (Sections IV-B, V, Appendices A–C).

Fixed points from the paper: Table I. Everything else is recomputed here from the definitions
(P-30), (P-31) and Definition 5, independently of the item that reports it.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from vdcgen.check import cli_check, run_checks
from vdcgen.check.passivity import find_storage, storage_lmi
from vdcgen.check.projection import projection_trial
from vdcgen.spec import load_spec, parse_spec
from vdcgen.controller import adaptation
from vdcgen.controller import impedance as imp

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "specs" / "hydraulic_2dof.yaml"
SIX_DOF = ROOT / "specs" / "serial_6dof.yaml"

# Table I of the paper
TABLE_I_D = np.diag([1.0e5, 2.2e3])
TABLE_I_K = np.diag([1.0e6, 1.1e4])
TABLE_I_LAMBDA_F = [1.0e-5, 4.545e-4]
TABLE_I_LAMBDA_CHI = [10.0, 5.0]


def explicit_text(Lambda_f: str, Lambda_chi: str) -> str:
    """The reference spec's YAML with `gains: explicit` and the given Λ_f, Λ_χ."""
    text = REFERENCE.read_text()
    assert "gains: condition_1" in text
    return text.replace("gains: condition_1",
                        f"gains: explicit\n  Lambda_f: {Lambda_f}\n  Lambda_chi: {Lambda_chi}")


def explicit_spec(Lambda_f: str, Lambda_chi: str):
    return parse_spec(explicit_text(Lambda_f, Lambda_chi), "explicit.yaml")


# ---------------------------------------------------------------- independent recomputation
N_C = np.array(imp.selection_matrix(("x", "y")), dtype=float)     # (P-14)


def p_G_at(D, K, Lf, Lx, e, e_dot) -> float:
    """p_G = (GV_r − GV)ᵀ(GF_r − GF) at one state, numerically from (P-14)–(P-31), Definition 5."""
    force_error = -D @ e_dot - K @ e                     # (P-30): Gf_d − Gf
    chi_dot_r_minus_chi_dot = e_dot + Lx @ e + Lf @ force_error   # (P-31) − χ̇
    return float((N_C @ chi_dot_r_minus_chi_dot) @ (N_C @ force_error))


def integral_over_period(p_of_state, e_of_t, e_dot_of_t, omega, samples=20001) -> float:
    t = np.linspace(0.0, 2 * np.pi / omega, samples)
    values = [p_of_state(e_of_t(ti), e_dot_of_t(ti)) for ti in t]
    return float(np.trapezoid(values, t))


# ---------------------------------------------------------------- reference spec
@pytest.fixture(scope="module")
def reference_report():
    return run_checks(load_spec(REFERENCE), ReferenceGraph())


def test_table_I_numbers(reference_report):
    spec = load_spec(REFERENCE)
    Lf, Lx = imp.gains(spec.impedance)
    np.testing.assert_allclose(np.diag(Lf), TABLE_I_LAMBDA_F, rtol=5e-4)   # 4 digits as printed
    np.testing.assert_allclose(np.diag(Lx), TABLE_I_LAMBDA_CHI, rtol=1e-12)
    Lf1, Lx1 = imp.condition_1(TABLE_I_D, TABLE_I_K)
    np.testing.assert_allclose(Lf1, Lf) and np.testing.assert_allclose(Lx1, Lx)

    item = reference_report.item("gains")
    assert item.holds and item.details["table_I"]["matches"]
    assert "diag(1.0e-5, 4.545e-4)" in item.value_at_spec and "diag(10, 5)" in item.value_at_spec
    js = reference_report.to_json()
    gains = next(i for i in js["items"] if i["name"] == "gains")["details"]
    np.testing.assert_allclose(gains["Lambda_f_diag"], TABLE_I_LAMBDA_F, rtol=5e-4)
    np.testing.assert_allclose(gains["Lambda_chi_diag"], TABLE_I_LAMBDA_CHI, rtol=1e-12)
    md = reference_report.to_markdown()
    assert "Λ_f = diag(1.0e-5, 4.545e-4), Λ_χ = diag(10, 5)" in md


def test_reference_spec_all_hold(reference_report):
    assert reference_report.ok, [i.name for i in reference_report.failures]
    # the rig filters its pressure-based force estimate: flagged as beyond the paper, nothing else
    assert [w.name for w in reference_report.warnings] == ["force_filter"]
    names = [i.name for i in reference_report.items]
    for required in ("theorem_1", "lemma_5", "lemma_6", "theorem_2", "passivity",
                     "virtual_stability", "projection"):
        assert required in names
    assert "Condition 1 holds" in reference_report.item("theorem_2").value_at_spec
    assert reference_report.run_time_s > 0


# ---------------------------------------------------------------- Theorem 1
@pytest.mark.parametrize("n", [2, 3])
def test_theorem_1_residual(n):
    x = imp.task_symbols(n)
    D, K = imp.diagonal_symbols("d", n), imp.diagonal_symbols("k", n)
    Lf, Lx = imp.diagonal_symbols("lambda_f", n), imp.diagonal_symbols("lambda_chi", n)
    general = imp.theorem_1_residual(D, K, Lf, Lx, x)
    assert general != sp.zeros(n, 1)
    # Appendix A: χ̇_r − χ̇ = (I − Λ_f D_d) ė + (Λ_χ − Λ_f K_d) e
    expected = (sp.eye(n) - Lf * D) * x.e_dot + (Lx - Lf * K) * x.e
    assert (general - expected).applyfunc(sp.expand) == sp.zeros(n, 1)
    Lf1, Lx1 = imp.condition_1_symbolic(D, K)
    assert imp.theorem_1_residual(D, K, Lf1, Lx1, x).applyfunc(sp.simplify) == sp.zeros(n, 1)


def test_theorem_1_item_and_value_at_spec(reference_report):
    item = reference_report.item("theorem_1")
    assert item.holds and item.details["only_if"] and item.details["zero_under_condition_1"]
    assert item.details["residual_zero_at_spec"]
    # gains that do not meet Condition 1: the residual at the spec is (I − Λ_f D_d), (Λ_χ − Λ_f K_d)
    report = run_checks(explicit_spec("[2.0e-5, 1.0e-3]", "[10.0, 5.0]"))
    t1 = report.item("theorem_1")
    Lf, Lx = np.diag([2.0e-5, 1.0e-3]), np.diag([10.0, 5.0])
    np.testing.assert_allclose(t1.details["R_v_at_spec"], np.eye(2) - Lf @ TABLE_I_D)
    np.testing.assert_allclose(t1.details["R_e_at_spec"], Lx - Lf @ TABLE_I_K)
    assert not t1.details["residual_zero_at_spec"] and "≠ 0" in t1.value_at_spec


# ---------------------------------------------------------------- Lemma 5
@pytest.mark.parametrize("axes", [("x", "y"), ("x", "y", "z")])
def test_lemma_5_equality(axes):
    n = len(axes)
    x = imp.task_symbols(n)
    gains = (imp.diagonal_symbols("d", n), imp.diagonal_symbols("k", n),
             imp.diagonal_symbols("lambda_f", n), imp.diagonal_symbols("lambda_chi", n))
    p_def5 = imp.p_G_from_definition_5(imp.selection_matrix(axes), *gains, x)
    assert sp.expand(p_def5 - imp.p_G_lemma_5(*gains, x)) == 0
    Q_ee, B, Q_vv = imp.quadratic_form_blocks(p_def5, x)
    vv, ee, ev = imp.lemma_5_blocks(*gains)
    for derived, paper in ((Q_vv, vv), (Q_ee, ee), (B, ev)):
        assert (derived - paper).applyfunc(sp.expand) == sp.zeros(n, n)


def test_lemma_5_needs_diagonal_gains():
    """Footnote 3: with general (non-symmetric) matrices, Definition 5 does not give (P-34)."""
    x = imp.task_symbols(2)
    gains = [imp.full_symbols(name, 2) for name in ("D", "K", "Lf", "Lx")]
    p_def5 = imp.p_G_from_definition_5(imp.selection_matrix(("x", "y")), *gains, x)
    assert sp.expand(p_def5 - imp.p_G_lemma_5(*gains, x)) != 0


def test_lemma_5_item_matches_numeric_p_G(reference_report):
    assert reference_report.item("lemma_5").holds
    spec = explicit_spec("[2.0e-5, 1.0e-3]", "[10.0, 5.0]")
    item = run_checks(spec).item("lemma_5")
    Q = np.array(item.details["Q_at_spec"])
    Lf, Lx = np.diag([2.0e-5, 1.0e-3]), np.diag([10.0, 5.0])
    rng = np.random.default_rng(3)
    for _ in range(5):
        z = rng.normal(size=4)
        assert z @ Q @ z == pytest.approx(p_G_at(TABLE_I_D, TABLE_I_K, Lf, Lx, z[:2], z[2:]), rel=1e-9)


# ---------------------------------------------------------------- Lemma 6, violations
def _check_witnesses(report, Lf, Lx, condition):
    lemma_6 = report.item("lemma_6")
    w = lemma_6.details["witnesses"][condition]
    e, e_dot = np.array(w["e"]), np.array(w["e_dot"])
    p = p_G_at(TABLE_I_D, TABLE_I_K, Lf, Lx, e, e_dot)
    A1 = 2 * TABLE_I_D @ Lf @ TABLE_I_K - Lx @ TABLE_I_D - TABLE_I_K
    assert p == pytest.approx(w["p_G"], rel=1e-9)
    assert p < e @ A1 @ e_dot                          # the Lemma 6 bound (P-46) fails here
    traj = w["trajectory"]
    u, omega = np.array(traj["u"]), traj["omega"]
    integral = integral_over_period(lambda a, b: p_G_at(TABLE_I_D, TABLE_I_K, Lf, Lx, a, b),
                                    lambda t: np.sin(omega * t) * u,
                                    lambda t: omega * np.cos(omega * t) * u, omega)
    assert integral < 0                                # so ∫p_G → −∞ over N periods: (P-37) fails
    assert integral == pytest.approx(traj["integral_per_period"], rel=1e-6)


def test_P35_violation_fails_and_names_it(tmp_path, capsys):
    Lf, Lx = np.diag([0.5e-5, 4.6e-4]), np.diag([4.0, 5.0])     # Λ_f,1 < 1/d_1; (P-36) holds
    assert np.all(np.diag(Lx) <= np.diag(TABLE_I_K @ Lf))
    text = explicit_text("[0.5e-5, 4.6e-4]", "[4.0, 5.0]")
    report = run_checks(parse_spec(text, "p35.yaml"))
    assert not report.ok
    lemma_6 = report.item("lemma_6")
    assert not lemma_6.holds and lemma_6.required
    assert "(P-35)" in lemma_6.details["violated"] and "(P-36)" not in lemma_6.details["violated"]
    assert "violates (P-35)" in lemma_6.value_at_spec
    _check_witnesses(report, Lf, Lx, "(P-35)")
    assert not report.item("passivity").holds and report.item("passivity").details["none_exists"]

    path = tmp_path / "p35.yaml"
    path.write_text(text)
    assert cli_check(str(path), json_out=False, report_path=str(tmp_path / "r.md")) == 1
    out = capsys.readouterr().out
    assert "FAILED" in out and "(P-35)" in out
    assert "(P-35)" in (tmp_path / "r.md").read_text()


def test_P36_violation_fails_and_names_it():
    Lf, Lx = np.diag([2.0e-5, 1.0e-3]), np.diag([30.0, 15.0])   # Λ_χ > K_d Λ_f; (P-35) holds
    report = run_checks(explicit_spec("[2.0e-5, 1.0e-3]", "[30.0, 15.0]"))
    assert not report.ok
    lemma_6 = report.item("lemma_6")
    assert lemma_6.details["violated"] == ["(P-36)"]
    assert "violates (P-36)" in lemma_6.value_at_spec
    _check_witnesses(report, Lf, Lx, "(P-36)")


def test_lemma_6_symbolic_proof(reference_report):
    proof = reference_report.item("lemma_6").details["proof"]
    assert proof["A1_nonnegative"] and proof["bound_nonnegative"] and proof["d/dt(½eᵀA1e) = eᵀA1ė"]
    # A1 at Condition 1 is zero, at the Lemma-6 gains below it is what (P-46) says
    Lf, Lx = np.diag([2.0e-5, 1.0e-3]), np.diag([10.0, 5.0])
    A1 = imp.A1(TABLE_I_D, TABLE_I_K, Lf, Lx)
    conditions = run_checks(explicit_spec("[2.0e-5, 1.0e-3]", "[10.0, 5.0]")).item("lemma_6").details["conditions"]
    np.testing.assert_allclose(conditions["A1"]["margin"], A1)
    assert np.all(np.diag(A1) >= 0)


# ---------------------------------------------------------------- passivity beyond the paper
def test_passivity_finds_S_for_lemma_6_gains_without_condition_1():
    Lf, Lx = np.diag([2.0e-5, 1.0e-3]), np.diag([10.0, 5.0])   # (P-35), (P-36) hold, not Condition 1
    report = run_checks(explicit_spec("[2.0e-5, 1.0e-3]", "[10.0, 5.0]"))
    assert report.ok and report.item("lemma_6").holds
    item = report.item("passivity")
    assert item.holds
    S, Q = np.array(item.details["S"]), np.array(item.details["Q"])
    assert np.linalg.eigvalsh(S).min() >= -1e-9 * np.abs(S).max()
    M = storage_lmi(Q, S)
    assert np.linalg.eigvalsh(M).min() >= -1e-9 * np.abs(Q).max()
    # Theorem 2 does not apply; the realised impedance (Remark 5) differs from D_d, K_d
    assert "does not apply" in report.item("theorem_2").value_at_spec
    target = report.item("target_impedance")
    assert not target.holds and not target.required and target in report.warnings
    D, K = np.array(target.details["D_realised"]), np.array(target.details["K_realised"])
    rng = np.random.default_rng(0)
    e, e_dot = rng.normal(size=2), rng.normal(size=2)
    chi_dot_r_minus_chi_dot = e_dot + Lx @ e + Lf @ (-D @ e_dot - K @ e)   # (P-31) with that impedance
    np.testing.assert_allclose(chi_dot_r_minus_chi_dot, 0, atol=1e-9)


def test_passivity_non_diagonal_gains():
    report = run_checks(explicit_spec("[[2.0e-5, 1.0e-6], [1.0e-6, 1.0e-3]]", "[[10.0, 0.5], [0.5, 5.0]]"))
    assert report.ok
    assert not report.item("lemma_6").required and "does not apply" in report.item("lemma_6").value_at_spec
    item = report.item("passivity")
    S, Q = np.array(item.details["S"]), np.array(item.details["Q"])
    assert np.linalg.eigvalsh(storage_lmi(Q, S)).min() >= -1e-9 * np.abs(Q).max()


def test_passivity_search_recovers_a_planted_storage():
    """Q = M + ½[[0,S],[S,0]] with M ⪰ 0 and S ⪰ 0 is passive by construction; the search must
    find some S', also where the e-ė block of Q alone is not a storage."""
    rng = np.random.default_rng(7)
    searched = 0
    for _ in range(8):
        n = 3
        X = rng.normal(size=(2 * n, 2 * n - 1))
        Y = rng.normal(size=(n, n))
        Z = np.zeros((n, n))
        S_true = Y @ Y.T
        Q = X @ X.T + 0.5 * np.block([[Z, S_true], [S_true, Z]])
        r = find_storage(Q, n)
        assert r["found"]
        S = r["S"]
        assert np.linalg.eigvalsh(S).min() >= -1e-9 * np.abs(Q).max()
        assert np.linalg.eigvalsh(storage_lmi(Q, S)).min() >= -1e-9 * np.abs(Q).max()
        searched += r["method"].startswith("Nelder")
    assert searched > 0


def test_passivity_witness_when_no_storage_exists():
    """A gyroscopic e-ė coupling: both diagonal blocks ⪰ 0, yet ∫p_G is unbounded below."""
    eps, n = 0.1, 2
    C = np.array([[0.0, 1.0], [-1.0, 0.0]])
    Q = np.block([[eps * np.eye(2), C], [C.T, eps * np.eye(2)]])
    r = find_storage(Q, n)
    assert not r["found"] and r["none_exists"]
    w = r["witness"]
    wc = np.array(w["w_re"]) + 1j * np.array(w["w_im"])
    omega = w["omega"]
    e_of_t = lambda t: (wc * np.exp(1j * omega * t)).real
    e_dot_of_t = lambda t: (1j * omega * wc * np.exp(1j * omega * t)).real
    integral = integral_over_period(lambda a, b: np.concatenate([a, b]) @ Q @ np.concatenate([a, b]),
                                    e_of_t, e_dot_of_t, omega)
    assert integral < 0 and integral == pytest.approx(w["integral_per_period"], rel=1e-6)


# ---------------------------------------------------------------- projection (P-3), (P-4)
def test_projection_keeps_theta_within_bounds_1e5_updates():
    rng = np.random.default_rng(42)
    n_params, steps = 100, 1000                          # 1e5 scalar updates
    lo = rng.normal(size=n_params) - 1.0
    hi = lo + rng.uniform(0.01, 2.0, n_params)
    theta = rng.uniform(lo, hi)
    rho, Ts = rng.uniform(1e-5, 1.0, n_params), 0.003
    for _ in range(steps):
        s = rng.standard_cauchy(n_params) / (Ts * rho)
        theta = adaptation.projection_update(theta, s, rho, Ts, lo, hi)
        assert np.all(theta >= lo) and np.all(theta <= hi)
    trial = projection_trial(100_000, np.random.default_rng(1), Ts, 1e-4)
    assert trial["updates"] >= 100_000 and trial["inside_bounds"] and trial["P4_holds"]
    assert 0 < trial["clamped_updates"] < trial["updates"]       # both branches exercised


def test_projection_casadi_matches_numpy():
    n = 4
    th, s = ca.SX.sym("theta", n), ca.SX.sym("s", n)
    rho, Ts = np.array([1e-3, 1e-2, 1.0, 10.0]), 0.003
    lo, hi = -np.ones(n), np.ones(n)
    f = ca.Function("proj", [th, s], [adaptation.projection_update(th, s, rho, Ts, lo, hi)])
    rng = np.random.default_rng(5)
    for _ in range(50):
        t0, s0 = rng.uniform(-1, 1, n), rng.normal(size=n) * 300
        np.testing.assert_allclose(np.array(f(t0, s0)).ravel(),
                                   adaptation.projection_update(t0, s0, rho, Ts, lo, hi))


def test_projection_property_proof(reference_report):
    item = reference_report.item("projection")
    assert item.holds
    proof = item.details["proof"]
    assert len(proof["continuous"]) == 3 and all(c["holds"] for c in proof["continuous"].values())
    assert len(proof["discrete"]) == 3 and all(c["holds"] for c in proof["discrete"].values())
    # κ of (P-3) at numeric points agrees with Definition 1
    a, b = -1.0, 1.0
    for P, s, expected in ((-2.0, -1.0, 0), (2.0, 1.0, 0), (-2.0, 1.0, 1), (0.0, -5.0, 1)):
        assert adaptation.kappa(sp.Float(P), sp.Float(s), a, b) == expected


# ---------------------------------------------------------------- virtual stability over the graph
@dataclass
class Node:
    name: str
    driven: list[str] = field(default_factory=list)
    driving: list[str] = field(default_factory=list)


@dataclass
class Edge:
    name: str
    driving_subsystem: str
    driven_subsystem: str


class ReferenceGraph:
    """Stand-in for the model's graph: base → chain_lift → object_1 → chain_tilt → object_2 → environment."""

    def __init__(self, edges=None):
        order = ["base", "chain_lift", "object_1", "chain_tilt", "object_2", "environment"]
        names = ["B", "T_lift", "T_O1", "T_tilt", "G"]
        self.vcps = edges or [Edge(v, a, b) for v, a, b in zip(names, order, order[1:])]
        self.subsystems = [Node(n, [v.name for v in self.vcps if v.driven_subsystem == n],
                                [v.name for v in self.vcps if v.driving_subsystem == n]) for n in order]


def test_vpfs_cancel_across_reference_graph(reference_report):
    item = reference_report.item("virtual_stability")
    assert item.holds
    p = {n: sp.Symbol(f"p_{n}", real=True) for n in ("B", "G")}
    assert sp.sympify(item.details["sum"], locals={"p_B": p["B"], "p_G": p["G"]}) == p["B"] - p["G"]
    assert sorted(item.details["internal_vcps"]) == ["T_O1", "T_lift", "T_tilt"]
    subsystems = item.details["subsystems"]
    assert subsystems["object_2"]["driven"] == ["T_tilt"] and subsystems["object_2"]["driving"] == ["G"]
    assert subsystems["base"]["terminal"] and subsystems["environment"]["terminal"]


def test_broken_graph_fails():
    graph = ReferenceGraph()
    graph.subsystems[2].driving = []                     # object_1 forgets its driving VCP T_O1
    report = run_checks(load_spec(REFERENCE), graph)
    item = report.item("virtual_stability")
    assert not item.holds and not report.ok
    assert any("T_O1" in p for p in item.details["problems"])
    loop = ReferenceGraph()
    loop.vcps.append(Edge("back", "object_2", "chain_lift"))
    loop.subsystems = ReferenceGraph(loop.vcps).subsystems
    item = run_checks(load_spec(REFERENCE), loop).item("virtual_stability")
    assert not item.holds and any("loop" in p for p in item.details["problems"])


# ---------------------------------------------------------------- report, CLI, run time
def test_json_is_plain_and_markdown_readable(reference_report):
    js = reference_report.to_json()
    text = json.dumps(js, allow_nan=False)
    assert json.loads(text)["ok"] is True
    assert {i["name"] for i in js["items"]} >= {"gains", "theorem_1", "lemma_5", "lemma_6"}
    for i in js["items"]:
        assert set(i) == {"name", "statement", "derived", "value_at_spec", "holds", "required",
                          "evaluated", "time_s", "details", "headline"} and i["evaluated"]
    md = reference_report.to_markdown()
    assert md.startswith("# Stability check: hydraulic_2dof") and "## lemma_5: holds" in md


def test_cli_check_json_and_report(tmp_path, capsys):
    assert cli_check(str(REFERENCE), json_out=True, report_path=str(tmp_path / "out" / "check.md")) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["ok"] and js["failures"] == [] and js["run_time_s"] > 0
    assert "virtual_stability" in {i["name"] for i in js["items"]}    # graph from vdcgen.model
    assert (tmp_path / "out" / "check.md").read_text().startswith("# Stability check")


def test_six_dof_spec_n_6():
    """The 6-D diagonal case: Theorem 1, Lemmas 5-6, Theorem 2 with the same symbolic machinery,
    and the orientation item (E-35)."""
    spec = load_spec(SIX_DOF)
    report = run_checks(spec)
    assert report.ok and tuple(spec.contact.axes) == ("x", "y", "z", "rx", "ry", "rz")
    assert "N_cᵀN_c = I: True" in report.item("lemma_5").derived
    assert np.array(report.item("lemma_5").details["Q_at_spec"]).shape == (12, 12)
    for name in ("theorem_1", "lemma_5", "lemma_6", "theorem_2", "orientation"):
        assert report.item(name).holds and report.item(name).required, name
    assert report.item("theorem_1").details["only_if"] and report.item("theorem_2").details["p_G_zero"]
    assert report.item("orientation").details["isotropic"]


def test_orientation_item_only_with_rotational_axes_and_its_first_order_case():
    assert "orientation" not in [i.name for i in run_checks(load_spec(REFERENCE)).items]
    text = SIX_DOF.read_text().replace("gains: condition_1", "gains: explicit\n  Lambda_f: [0.0025, 0.0025, 0.0025, 1.0, 0.5, 0.5]\n"
                                       "  Lambda_chi: [25.0, 25.0, 5.0, 20.0, 20.0, 20.0]")
    item = run_checks(parse_spec(text, "explicit.yaml")).item("orientation")
    assert not item.holds and item.required and not item.details["isotropic"] and "first order" in item.value_at_spec


def test_the_log_error_rate_is_the_inverse_left_jacobian(tmp_path):
    """The kinematics behind (E-35), by finite differences on SO(3) (pinocchio's exp3/log3):
    d/dt log(R_d Rᵀ) = J_l⁻¹(e)(ω_d − R_e ω) and d/dt ½‖e‖² = eᵀ(ω_d − ω)."""
    import pinocchio as pin
    rng = np.random.default_rng(0)
    for _ in range(20):
        R0, Rd0 = pin.exp3(rng.normal(size=3)), pin.exp3(rng.normal(size=3))
        w, wd = rng.normal(size=3), rng.normal(size=3)
        e_at = lambda t: pin.log3(pin.exp3(wd * t) @ Rd0 @ (pin.exp3(w * t) @ R0).T)   # noqa: E731
        e, h = e_at(0.0), 1e-6
        if np.linalg.norm(e) > 2.8:
            continue
        de = (e_at(h) - e_at(-h)) / (2 * h)
        E, th = pin.skew(e), np.linalg.norm(e)
        J_inv = np.eye(3) - E / 2 + (1 / th ** 2 - (1 + np.cos(th)) / (2 * th * np.sin(th))) * E @ E
        Re = pin.exp3(e)
        np.testing.assert_allclose(de, J_inv @ (wd - Re @ w), atol=1e-6)
        assert e @ de == pytest.approx(e @ (wd - w), abs=1e-6)


def test_spec_without_impedance():
    text = REFERENCE.read_text()
    text = text[:text.index("\nimpedance:")] + text[text.index("\ncontrol:"):text.index("\nretune:")]
    report = run_checks(parse_spec(text, "no_impedance.yaml"))      # (its retune box retunes the impedance)
    assert [i.name for i in report.items] == ["impedance_layer", "projection", "force_filter"]
    assert not report.ok and [i.name for i in report.not_checked] == ["impedance_layer"]
    assert report.item("impedance_layer").details["not_checked"] == "the spec has no impedance section"


def test_whole_check_is_fast():
    code = ("import time; t = time.perf_counter(); from vdcgen.check import cli_check; "
            f"rc = cli_check({str(REFERENCE)!r}, True, None); "
            "import sys; print(time.perf_counter() - t, file=sys.stderr); sys.exit(rc)")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    assert elapsed < 10.0


@pytest.mark.parametrize("name", ["hydraulic_2dof", "crane_3dof", "serial_6dof", "panda"])
def test_check_of_every_shipped_spec_holds_from_the_cli(name, capsys):
    """`vdcgen check` end to end on each shipped spec: exit 0, every required item holds."""
    from vdcgen.cli import main
    assert main(["check", str(ROOT / "specs" / f"{name}.yaml"), "--json"]) == 0
    items = json.loads(capsys.readouterr().out)["items"]
    assert items and all(i["holds"] for i in items if i["required"])


@pytest.mark.parametrize("offdiag", [0.0, 1e-9])
def test_passivity_rounding_is_judged_per_entry_not_overall(offdiag):
    """Under Condition 1 the exact Q is 0 and the computed one is rounding: passive. One axis's Λ_f a
    part in 1e6 below D_d⁻¹ is not rounding of that axis's terms (another axis's 1e7 must not hide
    it): not passive, with a witness of ∫p_G → −∞, also where Lemma 6 does not apply (off-diagonal)."""
    from vdcgen.check.gains import SpecGains
    from vdcgen.check.passivity import passivity_item
    D, K = np.diag([1.85187721e5, 551.390954]), np.diag([6.86462505e5, 11275.087282])
    Lf, Lx = imp.condition_1(D, K)
    assert passivity_item(SpecGains(("x", "y"), D, K, np.zeros(2), Lf, Lx, "condition_1")).holds
    D = np.diag([1e5, 2.2e3])
    D[0, 1] = D[1, 0] = offdiag
    K = np.diag([1e6, 1.1e4])
    Lf = np.diag([1e-5, (1 / 2.2e3) * (1 - 1e-6)])
    item = passivity_item(SpecGains(("x", "y"), D, K, np.zeros(2), Lf, K @ Lf, "explicit"))
    assert not item.holds and item.details["none_exists"]
