"""The loop map Φ, its equilibrium, its modes and the rendered impedance (vdcgen.analysis)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from vdcgen.analysis import equilibrium
from vdcgen.analysis.case import load_case, pressing_hold
from vdcgen.analysis.impedance import rendered_impedance
from vdcgen.analysis.modes import QUASI_STATIC_RATE, mode, spectrum
from vdcgen.analysis.point import LoopAnalysis
from vdcgen.plant.compiled import plant_functions

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "specs" / "hydraulic_2dof.yaml"


@pytest.fixture(scope="module")
def rig():
    analysis = LoopAnalysis(load_case(RIG, "impedance-2"))
    loop, plant = analysis._loop(analysis.case.plane, 1, analysis.case.k)
    eq = equilibrium.solve(loop, plant, analysis.case.hold, analysis.K_n, analysis.case.axis, analysis.q_guess)
    return analysis, loop, plant, eq


def test_phi_is_the_plant_sample_after_the_delay_and_the_emitted_step(rig):
    analysis, loop, plant, eq = rig
    X = eq.X + 1e-3 * loop.size ** -0.5 * equilibrium.scales(loop) * np.random.default_rng(1).standard_normal(loop.size)
    chi_d = analysis.case.hold
    out = np.asarray(loop.phi(X, np.zeros(3), chi_d, loop.f_d)).ravel()
    y, pending = X[loop.parts["plant"]], X[loop.parts["delay"]]
    Ts, sub = loop.Ts, analysis.case.substeps
    _, sample, outputs = plant_functions(plant, Ts / sub, sub)
    # the loop's contact force is k F₁ (k an input, vdcgen.analysis.loop): rounding apart, the plant's at k
    np.testing.assert_allclose(out[loop.parts["plant"]], np.asarray(sample(y, pending[:loop.n])).ravel(), rtol=1e-12,
                               atol=1e-15)
    q, dq, pa, pb = y[:2], y[2:4], y[[6, 10]], y[[7, 11]]
    F = np.asarray(outputs(y, np.zeros(2))[2]).ravel()
    res = dict(zip(analysis.step.name_out(), analysis.step(loop.controller_state(X), chi_d, np.zeros(2), np.zeros(2),
                                                           loop.f_d, q, dq, pa, pb, -F[:2])))
    np.testing.assert_allclose(out[loop.parts["controller"]], np.asarray(res["state_next"]).ravel()[loop.free],
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[loop.parts["delay"]], np.asarray(res["u"]).ravel(), rtol=1e-12)


def test_jacobian_is_the_derivative_of_phi(rig):
    """A = ∂Φ/∂X against central differences (the test's oracle; the tool never differences)."""
    analysis, loop, _, eq = rig
    w, chi_d, f_d = np.zeros(3), analysis.case.hold, loop.f_d
    A = np.asarray(loop.linear(eq.X, w, chi_d, f_d)[1])
    S = equilibrium.scales(loop)
    for i in range(loop.size):
        h = 1e-6 * S[i]          # small: u sits 4e-4 from the valve's switch
        e = np.zeros(loop.size)
        e[i] = h
        fd = (np.asarray(loop.phi(eq.X + e, w, chi_d, f_d)) - np.asarray(loop.phi(eq.X - e, w, chi_d, f_d))).ravel() / (2 * h)
        np.testing.assert_allclose(A[:, i] * S[i] / S, fd * S[i] / S, rtol=1e-5, atol=1e-5, err_msg=loop.names[i])


def test_equilibrium_is_a_fixed_point_at_the_impedance_equilibrium(rig):
    analysis, loop, plant, eq = rig
    assert eq.residual < 1e-3 and eq.iterations < 10
    K, k, y_d, y_s = analysis.K_n, plant.contact.k, analysis.case.hold[1], plant.contact.point[1]
    assert eq.chi[1] == pytest.approx((K * y_d + k * y_s) / (K + k), abs=2e-3)
    assert eq.F_env[1] == pytest.approx(K * k / (K + k) * (y_s - y_d), rel=0.05)
    # heights above the plane: s_d = y_d − y_s; the equilibrium at K (s − s_d) = k (−s)
    assert equilibrium.contact_height(K, y_d - y_s, plant.contact) == pytest.approx(K * (y_d - y_s) / (K + k), abs=1e-9)
    # with a pressing Gf_d·n = f and χ_d on the plane: K s − f = −k s
    assert equilibrium.contact_height(K, 0.0, plant.contact, -500.0) == pytest.approx(-500.0 / (K + k), abs=1e-9)


def test_the_equilibriums_jacobian_is_the_one_at_its_x(rig):
    """The spectrum's A is Newton's last Jacobian only where X did not move after it: it is then
    bit for bit the Jacobian evaluated again at the equilibrium (no linearisation is saved twice)."""
    analysis, loop, _, eq = rig
    assert eq.A is not None
    assert np.array_equal(eq.A, np.asarray(loop.linear(eq.X, np.zeros(3), analysis.case.hold, eq.f_d)[1]))


def test_the_quasi_static_modes_are_the_chamber_pressure_levels(rig):
    analysis, loop, _, eq = rig
    spec = spectrum(np.asarray(loop.linear(eq.X, np.zeros(3), analysis.case.hold, loop.f_d)[1]), loop.Ts, loop.names,
                    equilibrium.scales(loop))
    assert len(spec.quasi_static) == 2
    assert all(m.state.split("[")[0] in ("pa", "pb") and abs(m.z - 1) < 1e-4 for m in spec.quasi_static)
    assert spec.stable and spec.spectral_radius < 0.99


def test_modes_frequency_damping_and_the_cluster():
    Ts = 0.003
    s = complex(-3.0, 2 * math.pi * 10)                # 10 Hz, ζ = 3/|s|
    z = np.exp(s * Ts)
    m = mode(z, Ts)
    assert m.hz == pytest.approx(10.0) and m.damping == pytest.approx(3 / abs(s))
    assert mode(-0.5, Ts).hz == pytest.approx(1 / (2 * Ts))
    A = np.diag([z.real, 1 - 1e-6, 1.001, 0.0])
    A[0, 3], A[3, 0] = 0.0, 0.0
    sp = spectrum(A, Ts)
    assert [q.z for q in sp.quasi_static] == [1 - 1e-6] and sp.spectral_radius == pytest.approx(1.001)
    assert not sp.stable and (1.001 - 1) / Ts > QUASI_STATIC_RATE


def test_rendered_impedance_of_a_sampled_spring_damper():
    """m ẍ + D ẋ + K x = w sampled with a held w: K exactly, D to within the hold's K Ts / 2."""
    m, D, K, Ts = 500.0, 2.0e3, 1.0e4, 1e-4
    Ac = np.array([[0.0, 1.0], [-K / m, -D / m]])
    E = expm(np.block([[Ac, np.array([[0.0], [1 / m]])], [np.zeros((1, 3))]]) * Ts)
    r = rendered_impedance(E[:2, :2], E[:2, 2:], np.array([[1.0, 0.0]]), Ts)
    assert r.stiffness[0, 0] == pytest.approx(K, rel=1e-9)
    assert r.damping[0, 0] == pytest.approx(D, abs=K * Ts)


def test_rig_renders_its_target_impedance_with_the_filter_lag(tmp_path):
    """Along Y: K_d,y, and D_d,y + K_d,y / ω_f with a 0.8 Hz first-order force filter (its lag adds
    damping); with impedance-2's ramp filter (E-30), which has no first-order lag, D_d,y itself."""
    K_d, D_d, w_f = 1.1e4, 2.2e3, 2 * math.pi * 0.8
    text = (ROOT / "specs" / "scenarios" / "impedance-2.yaml").read_text()
    lowpass = tmp_path / "impedance-2-lowpass.yaml"
    lowpass.write_text(text.replace("{force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}", "{force_filter: 0.8}"))
    assert lowpass.read_text() != text
    for scenario, damping in ((lowpass, D_d + K_d / w_f), ("impedance-2", D_d)):
        analysis = LoopAnalysis(load_case(RIG, scenario))
        assert analysis.free_space().stable
        r = analysis.contact(3.0e5)
        assert r.impedance.stiffness[1, 1] == pytest.approx(K_d, rel=0.02)
        assert r.impedance.damping[1, 1] == pytest.approx(damping, rel=0.06)
        assert not r.side_dependent and abs(r.sides[0].spectrum.spectral_radius - r.sides[1].spectrum.spectral_radius) < 1e-3


def test_pressing_hold_is_the_end_of_the_first_segment_below_the_surface():
    case = load_case(RIG, "impedance-3")
    chi, f_d = pressing_hold(case.scenario)
    assert np.allclose(chi, [2.0, -1.0]) and f_d is None and case.plane.point[1] == pytest.approx(-0.894)
    assert case.axis == 1 and np.allclose(case.plane.normal, [0.0, 1.0, 0.0])
    assert pressing_hold(load_case(RIG, "free-space").scenario) is None


def test_pressing_hold_follows_the_force_path():
    """serial_6dof's press-table: the hardest press is the end of the ramp to Gf_d = −100 N along z."""
    case = load_case(ROOT / "specs" / "serial_6dof.yaml", "press-table")
    assert case.axis == 2 and case.hold_force[2] == pytest.approx(-100.0)
    assert case.hold[2] == pytest.approx(0.2298 - 0.0302 - 0.0008)


def _drifting_loop(drift: float):
    """Φ(X) = X + [x0 − 1, drift]: the pressure entry moves by `drift` Pa every sample whatever X,
    so there is no fixed point; A − I = [[1, 0], [0, 0]] is singular (LU fails, the SVD drops the
    second direction and its residual)."""
    from types import SimpleNamespace

    import casadi as ca
    X = ca.SX.sym("X", 2)
    phi = ca.Function("phi", [X, ca.SX.sym("w", 3), ca.SX.sym("chi", 1), ca.SX.sym("f", 1)],
                      [X + ca.vertcat(X[0] - 1.0, drift)])
    out = ca.Function("out", [ca.SX.sym("y", 2), ca.SX.sym("u", 1)], [ca.DM.zeros(3), 0, ca.DM.zeros(3), 0, 0])
    return SimpleNamespace(phi=phi, outputs=out, names=["q[a]", "pa[b]"], parts={"plant": slice(0, 2)},
                           linear=lambda Xv, w, c, f: (np.asarray(phi(Xv, w, c, f)).ravel(), np.diag([2.0, 1.0])))


@pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning", "ignore::RuntimeWarning")
def test_newton_refuses_a_drift_its_minimum_norm_step_leaves_out():
    """A pressure drifting 100 kPa per sample is no equilibrium: Newton's SVD step is 0 along it and
    stopped there, returning it (residual 10 of what counts as small); now an EquilibriumError. The
    same map without the drift converges."""
    args = (np.array([0.0, 5e6]), np.zeros(3), np.zeros(1), np.zeros(1))
    with pytest.raises(equilibrium.EquilibriumError, match="pa\\[b\\]"):
        equilibrium.newton(_drifting_loop(1e5), *args)
    eq = equilibrium.newton(_drifting_loop(0.0), *args)
    assert eq.X[0] == pytest.approx(1.0) and eq.residual < equilibrium.RESIDUAL


def test_the_worse_side_of_two_sharing_their_spectral_radius_is_the_less_damped_on_every_run():
    """Both sides of the valve's switch often share the dominant pole (a controller filter's): which
    side's modes a study reports was decided by rounding in the last digit of ρ. Radii within
    TIE are one, and the side with the less damped oscillatory mode is the worse, in either order."""
    from vdcgen.analysis.modes import Mode, Spectrum
    from vdcgen.analysis.point import TIE, PointResult, SideResult
    pole = Mode(0.9813, 0.0, 1.0, 6.3, "f_filt")

    def side(s, rho, zeta):
        return SideResult(s, Spectrum((Mode(rho, 0.0, 1.0, 6.3, "f_filt"), Mode(0.9j, 4.3, zeta, 27.0, "q")), ()), None)
    calm, ringing = side(1, pole.z.real * (1 + 1e-13), 0.36), side(-1, pole.z.real, 0.26)
    for order in [(calm, ringing), (ringing, calm)]:
        assert PointResult(1e5, order, None).worse is ringing
    louder = side(1, pole.z.real * (1 + 10 * TIE), 0.36)         # a real difference of ρ still decides
    assert PointResult(1e5, (ringing, louder), None).worse is louder


def test_the_worse_of_two_tied_sides_is_the_unstable_one():
    """Radii within TIE on both sides of |z| = 1: the unstable side is the worse, however damped the
    stable one's modes are, so a point's verdict and the ρ it reports agree."""
    from vdcgen.analysis.modes import Mode, Spectrum
    from vdcgen.analysis.point import PointResult, SideResult

    def side(s, rho, zeta):
        return SideResult(s, Spectrum((Mode(rho, 0.0, 1.0, 6.3, "f_filt"), Mode(0.9j, 4.3, zeta, 27.0, "q")), ()), None)
    growing, ringing = side(1, 1.0 + 4e-10, 0.5), side(-1, 1.0 - 4e-10, 0.01)
    for order in [(growing, ringing), (ringing, growing)]:
        p = PointResult(1e5, order, None)
        assert p.verdict == "unstable" and p.worse is growing and p.spectral_radius > 1.0


def test_a_spec_with_another_retune_box_gets_a_controller_with_that_box():
    """The analysis's controller cache (analysis.point.controller) keys on the parsed spec, not its
    text's hash: margin.open_box and zwidth.plane_case change only the spec's retune box in memory,
    and a box of ×10 built after one of ×1.5 is its own (a reviewer's case: the plane of a second
    box reported cells stable that the fresh build calls unstable)."""
    from vdcgen.analysis import point
    from vdcgen.analysis.margin import open_box
    from vdcgen.controller.step import Controller
    from vdcgen.model import Model
    case = load_case(RIG, "impedance-2")
    narrow, wide = open_box(case, 1.5), open_box(case, 10.0)
    assert narrow.controller_spec.source_sha256 == wide.controller_spec.source_sha256
    _, first, _ = point.controller(narrow.controller_spec, True)
    _, ctrl, _ = point.controller(wide.controller_spec, True)
    expected = Controller(Model(wide.controller_spec)).params_layout.box
    assert ctrl is not first and np.array_equal(ctrl.params_layout.box.hi, expected.hi)
    assert point.controller(wide.controller_spec, True)[1] is ctrl           # and it is kept
