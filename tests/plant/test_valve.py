import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vdcgen.plant import ValveParams, flows, signed_sqrt
from vdcgen.plant.valve import limit_spool, saturate_command, spool_derivative

from .helpers import reference_cylinders, rk4

PS, PR = 19e6, 1e6


def valve():
    return reference_cylinders()[0].valve


def test_positive_command_fills_a_from_supply_and_drains_b():
    v = valve()
    pa, pb = 8e6, 6e6
    qa, qb = flows(v, 0.5, pa, pb, PS, PR)
    assert qa > 0 and qb < 0
    assert qa == pytest.approx(v.cp1 * np.sqrt(PS - pa) * 0.5)
    assert qb == pytest.approx(-v.cn2 * np.sqrt(pb - PR) * 0.5)


def test_negative_command_drains_a_and_fills_b():
    v = valve()
    pa, pb = 8e6, 6e6
    qa, qb = flows(v, -0.25, pa, pb, PS, PR)
    assert qa < 0 and qb > 0
    assert qa == pytest.approx(-v.cn1 * np.sqrt(pa - PR) * 0.25)
    assert qb == pytest.approx(v.cp2 * np.sqrt(PS - pb) * 0.25)


def test_closed_spool_gives_no_flow_and_spool_is_clipped():
    v = valve()
    assert flows(v, 0.0, 8e6, 6e6, PS, PR) == (0.0, 0.0)
    np.testing.assert_allclose(flows(v, 3.0, 8e6, 6e6, PS, PR), flows(v, 1.0, 8e6, 6e6, PS, PR))


def test_reference_valve_rating():
    # 100 dm³/min at 3.5 MPa per notch (reference rig)
    v = valve()
    q, _ = flows(v, 1.0, PS - 3.5e6, PR + 3.5e6, PS, PR)
    assert q * 60e3 == pytest.approx(100.0, rel=0.01)


def test_signed_sqrt_is_odd_monotone_and_exact_outside_the_band():
    pt = 5e4
    dp = np.linspace(-3e5, 3e5, 6001)
    nu = signed_sqrt(dp, pt)
    np.testing.assert_allclose(signed_sqrt(-dp, pt), -nu, atol=1e-15)
    assert np.all(np.diff(nu) > 0)
    out = np.abs(dp) >= pt
    np.testing.assert_allclose(nu[out], np.sign(dp[out]) * np.sqrt(np.abs(dp[out])), rtol=1e-14)
    assert signed_sqrt(0.0, pt) == 0.0
    assert signed_sqrt(1e6, pt) == pytest.approx(1e3)


def test_signed_sqrt_blend_is_c1_at_the_transition():
    pt = 5e4
    e = 1e-3 * pt
    for edge in (pt, -pt):
        left, right = signed_sqrt(edge - e, pt), signed_sqrt(edge + e, pt)
        assert abs(right - left) == pytest.approx(2 * e / (2 * np.sqrt(pt)), rel=1e-3)   # no jump
        h = 1e-6 * pt * np.sign(edge)
        slope = lambda a, b: (signed_sqrt(b, pt) - signed_sqrt(a, pt)) / (b - a)  # noqa: E731
        d_in = slope(edge - 2 * h, edge - h)       # inside the laminar band
        d_out = slope(edge + h, edge + 2 * h)      # outside it
        assert d_in == pytest.approx(1 / (2 * np.sqrt(pt)), rel=1e-4)
        assert d_out == pytest.approx(1 / (2 * np.sqrt(pt)), rel=1e-4)
    # laminar slope at zero: finite, 1.25/sqrt(pt)
    h = 1e-3
    assert (signed_sqrt(h, pt) - signed_sqrt(-h, pt)) / (2 * h) == pytest.approx(1.25 / np.sqrt(pt), rel=1e-9)


def test_command_saturates():
    np.testing.assert_array_equal(saturate_command([-3.0, -0.5, 0.0, 0.7, 2.0]), [-1.0, -0.5, 0.0, 0.7, 1.0])


def _spool_rhs(v, u):
    def f(z):
        return np.array(spool_derivative(v, z[0], z[1], u), dtype=float)
    return f


def test_spool_step_response_is_the_second_order_lag():
    v = ValveParams(1e-7, 1e-7, 1e-7, 1e-7, spool_frequency=40.0, spool_damping=0.7)
    h = 1e-4
    traj = rk4(_spool_rhs(v, 0.5), [0.0, 0.0], h, 1500)
    s = traj[:, 0]
    assert s[-1] == pytest.approx(0.5, abs=1e-6)
    zeta = 0.7
    overshoot = np.exp(-zeta * np.pi / np.sqrt(1 - zeta ** 2))
    assert s.max() / 0.5 - 1 == pytest.approx(overshoot, rel=0.02)
    wd = 2 * np.pi * 40.0 * np.sqrt(1 - zeta ** 2)
    assert np.argmax(s) * h == pytest.approx(np.pi / wd, abs=2 * h)


def test_spool_stroke_limit_with_projection():
    v = ValveParams(1e-7, 1e-7, 1e-7, 1e-7, spool_frequency=40.0, spool_damping=0.3)
    project = lambda z: np.array(limit_spool(z[0], z[1]))  # noqa: E731
    traj = rk4(_spool_rhs(v, 5.0), [-1.0, 0.0], 1e-4, 800, project)
    assert traj[:, 0].max() <= 1.0
    at_stop = traj[:, 0] >= 1.0
    assert at_stop.any()
    assert np.all(traj[at_stop, 1] <= 0.0)          # velocity zeroed at the stop
    assert traj[-1, 0] == 1.0 and traj[-1, 1] == 0.0
    # and back off the stop when the command returns
    back = rk4(_spool_rhs(v, 0.0), traj[-1], 1e-4, 300, project)
    assert back[-1, 0] < 0.5


def test_spool_stroke_limit_without_projection_stays_in_stroke():
    # an adaptive integrator with no projection: the masked derivative keeps |s| ≤ 1
    v = ValveParams(1e-7, 1e-7, 1e-7, 1e-7, spool_frequency=40.0, spool_damping=0.3)
    sol = solve_ivp(lambda t, z: _spool_rhs(v, 1.0)(z), (0, 0.2), [-1.0, 0.0], method="LSODA",
                    rtol=1e-8, atol=1e-10, max_step=1e-3)
    assert sol.success
    assert sol.y[0].max() <= 1.0 + 1e-6
