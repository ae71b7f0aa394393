"""The closed-loop item's nonlinear evidence (vdcgen.analysis.evidence, docs/check.md): the scenario's
run through simulate's oscillation detector and the describing function of the friction and its
compensation (E-55). The rig's impedance-2-estimated limit-cycles near 26 Hz in simulation (an
independent path: the compiled plant with its friction, not the linearisation); check must fail it."""
import json

import numpy as np
import pytest
from scipy import integrate, signal

from vdcgen.analysis.evidence import (HarmonicBalance, coulomb_part, compensation, describing_function,
                                      frequency_response)
from vdcgen.cli import main
from vdcgen.plant.friction import PlantFriction

from ..conftest import SPECS

RIG = str(SPECS / "hydraulic_2dof.yaml")


@pytest.fixture(scope="module")
def rig_before(tmp_path_factory):
    """The rig as it shipped before issue 22: the compensation's tanh 1 mm/s wide (friction_smoothing
    1e-3), which limit-cycles at 26-28 Hz with the adapted F̂_c (the shipped rig uses 1e-2)."""
    text = (SPECS / "hydraulic_2dof.yaml").read_text()
    assert text.count("friction_smoothing: 1.0e-2") == 2
    p = tmp_path_factory.mktemp("rig_before") / "hydraulic_2dof.yaml"
    p.write_text(text.replace("friction_smoothing: 1.0e-2", "friction_smoothing: 1.0e-3"))
    return str(p)


def _closed_loop(capsys, *args):
    code = main(["check", *args, "--json"])
    doc = json.loads(capsys.readouterr().out)
    return code, doc, next(i for i in doc["items"] if i["name"] == "closed_loop")


def test_estimated_force_limit_cycle_fails_closed_loop_and_is_named(capsys, rig_before):
    code, doc, item = _closed_loop(capsys, rig_before, "--scenario", "impedance-2-estimated")
    ev = item["details"]["nonlinear_evidence"]
    assert code == 1 and "closed_loop" in doc["failures"] and not item["holds"]
    run = ev["run"]
    assert run["oscillating"] and 20.0 < run["oscillation_hz"] < 32.0
    assert f"{run['oscillation_hz']:.1f} Hz oscillation" in item["headline"] and "lift_cylinder" in item["headline"]
    df = ev["describing_function"]
    assert df and all(p["self_excited"] and p["oscillates"] for p in df)
    assert all(20.0 < p["hz"] < 40.0 and p["actuator"] == "lift_cylinder" for p in df)
    assert "describing function (E-55)" in item["headline"]
    # the linear model alone holds: the evidence is what fails it
    assert all(item["details"][w]["stable"] for w in ("free space", "in contact at k = 1e+05 N/m"))
    # the remedy (docs/check.md, Remedies): the keys that move the weakest mode, largest first, with
    # their direction, and a suggestion only where the check, evaluated again on a copy, holds
    rem = item["details"]["remedy"]
    slopes = [abs(s["d_margin_d_ln"]) for s in rem["sensitivities"]]
    assert slopes == sorted(slopes, reverse=True) and slopes[0] > 0.01
    top = rem["sensitivities"][0]
    assert f"{top['move']} {top['key']}" in item["headline"]
    assert rem["suggestions_tried"], "a key moves the mode, so a value along it is tried"
    assert all(t["margin"] >= 0.15 for t in rem["suggestions_tried"])
    assert (rem["suggestion"] is None) == (not any(t["check_passes"] for t in rem["suggestions_tried"]))


def test_the_shipped_rig_holds_with_the_force_estimate(capsys):
    """friction_smoothing 1e-2 (the shipped rig): the describing function finds no self-excited cycle,
    and the run does not oscillate, with the paper's force from pressures and without a scenario."""
    for args in (("--scenario", "impedance-2-estimated"), ()):
        code, doc, item = _closed_loop(capsys, RIG, *args, "--no-remedy")
        ev = item["details"]["nonlinear_evidence"]
        assert item["holds"] and not ev["run"]["oscillating"], item["headline"]
        assert not any(p["self_excited"] for p in ev["describing_function"])


def test_measured_force_holds_with_its_evidence(capsys):
    code, doc, item = _closed_loop(capsys, RIG, "--scenario", "impedance-2")
    ev = item["details"]["nonlinear_evidence"]
    assert item["holds"] and not ev["run"]["oscillating"] and ev["run"]["finite"]
    assert "remedy" not in item["details"], "a holding item has nothing to remedy"
    assert len(ev["describing_function"]) == 2 and not any(p["self_excited"] for p in ev["describing_function"])
    assert all(p["small_amplitude_radius"] < 1.0 for p in ev["describing_function"])


def test_coulomb_describing_function_against_its_closed_form_and_quadrature():
    """N(a) of F_c sign(v) is 4 F_c/(π a); of the smoothed laws (E-18), (E-19), scipy's quad of the
    defining integral."""
    F_c = 1500.0
    for a in (1e-3, 0.02, 0.5):
        assert describing_function(lambda v: F_c * np.sign(v), a) == pytest.approx(4 * F_c / (np.pi * a), rel=1e-4)
    laws = {"plant (E-18)": coulomb_part(PlantFriction()), "compensation (E-19)": compensation(F_c, 1e-3)}
    for name, F in laws.items():
        for a in (2e-4, 3e-3, 0.05, 0.1):
            ref = integrate.quad(lambda p: float(F(a * np.sin(p))) * np.sin(p), 0, 2 * np.pi, limit=400,
                                 points=[np.pi])[0] / (np.pi * a)
            assert describing_function(F, a) == pytest.approx(ref, rel=1e-6), (name, a)
    # the small-amplitude limit is the law's slope at zero: F_c/ε for the compensation
    assert describing_function(compensation(F_c, 1e-3), 1e-9) == pytest.approx(F_c / 1e-3, rel=1e-6)


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
def test_frequency_response_against_scipy():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    b, c, Ts = rng.normal(size=6), rng.normal(size=6), 3e-3
    w = np.linspace(1.0, np.pi / Ts, 40)
    _, ref = signal.dfreqresp(signal.dlti(A, b[:, None], c[None, :], np.zeros((1, 1)), dt=Ts), w * Ts)
    assert np.allclose(frequency_response(A, b, c, w, Ts), ref.ravel(), rtol=1e-10, atol=1e-12)


def test_compensation_channel_is_rank_one_and_its_eigenvalues_solve_the_siso_balance():
    """A(N) = A + N b cᵀ for the compensation's gain N on θ̂_f,2 (exact: the loop rebuilt), so an
    eigenvalue z of it satisfies 1 − N G(z) = 0 with G(z) = cᵀ(zI − A)⁻¹ b (the matrix determinant
    lemma): −1/N meets −G where the cycle's frequency lies on the unit circle."""
    from vdcgen.analysis import LoopAnalysis, load_case
    case = load_case(RIG, "impedance-2-estimated")
    la = LoopAnalysis(case)
    p = la.free_space()
    hb = HarmonicBalance(la, p.worse.equilibrium, p.worse.side, None, case.k, case.start)
    N = 4.0e5
    for k in range(len(hb.names)):
        g = np.zeros(len(hb.names))
        g[k] = N
        A = hb._A(g, np.zeros(len(hb.names)))[1]
        b, c = hb.B_r[k], hb.C_r[k]
        assert np.allclose(A, hb.A0 + N * np.outer(b, c), atol=1e-9 * max(1.0, abs(A).max()))
        for z in np.linalg.eigvals(A):
            if min(abs(z - np.linalg.eigvals(hb.A0))) > 1e-3:
                G = c @ np.linalg.solve(z * np.eye(len(A)) - hb.A0, b)
                assert abs(1 - N * G) < 1e-6


def test_default_case_prediction_is_confirmed_by_a_longer_run(capsys, tmp_path, rig_before):
    """Without --scenario the rig's closed_loop (as it shipped before, friction_smoothing 1e-3) fails on
    the describing function alone (its 4 s run is too short for the compensation to adapt); simulating
    the same press held for 12 s more (independent: the compiled plant with its friction) oscillates
    at the predicted frequency."""
    RIG = rig_before
    code, doc, item = _closed_loop(capsys, RIG, "--no-remedy")
    ev = item["details"]["nonlinear_evidence"]
    assert code == 1 and not ev["run"]["oscillating"]
    hz = [p["hz"] for p in ev["describing_function"] if p["oscillates"]]
    assert hz and all(p["actuator"] == "lift_cylinder" for p in ev["describing_function"])
    from vdcgen.analysis.case import default_scenario
    sc = default_scenario(RIG)
    start, seg = [float(v) for v in sc.start], sc.segments[0]
    (tmp_path / "long.yaml").write_text(
        f"name: long-default\nstart: {start}\npath:\n  - {{duration: 3.0, to: {[float(v) for v in seg.end]}}}\n"
        f"  - {{duration: 12.0}}\nsurface: {float(sc.plane.point[1])!r}\nforce: spec\nnoise: false\n")
    from vdcgen.sim.api import simulate
    s = simulate(RIG, str(tmp_path / "long.yaml"), tmp_path / "out", progress=lambda *a: None)
    assert s["oscillating"] and abs(s["oscillation_hz"] - np.mean(hz)) < 5.0
