import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vdcgen.plant import ContactParams, contact_force
from vdcgen.plant.contact import elastic_energy, normal_force, penetration


def surface(**kw):
    return ContactParams(y_surface=-0.75, **kw)


def test_zero_out_of_contact_and_in_free_space():
    c = surface()
    np.testing.assert_array_equal(contact_force(c, (2.0, -0.70), (0.3, -0.5)), [0.0, 0.0])
    np.testing.assert_array_equal(contact_force(ContactParams(), (2.0, -5.0), (0.3, -0.5)), [0.0, 0.0])


def test_equals_k_delta_at_rest_and_pushes_the_tool_up():
    c = surface()
    delta = 0.004
    fx, fy = contact_force(c, (2.0, -0.75 - delta), (0.0, 0.0))
    assert fy == pytest.approx(c.k * delta)
    assert fy > 0 and fx == 0.0
    # the paper's Gf: force of the manipulator on the environment
    gf = -contact_force(c, (2.0, -0.75 - delta), (0.0, 0.0))
    assert gf[1] == pytest.approx(-c.k * delta)


def test_hunt_crossley_damping_and_no_pull():
    c = surface()
    d = 0.002
    pressing = normal_force(c, -0.75 - d, -0.2)          # δ̇ = +0.2
    assert pressing == pytest.approx(c.k * d * (1 + c.damping * 0.2))
    assert normal_force(c, -0.75 - d, 1.0) == 0.0        # separating fast: 1 + λ δ̇ < 0 → clipped
    assert normal_force(c, -0.75 - d, 0.5) > 0.0


def test_exponent_and_stiffness_range():
    for k in (1e5, 3e5, 1e6):
        c = surface(k=k, n=1.5)
        assert normal_force(c, -0.76, 0.0) == pytest.approx(k * 0.01 ** 1.5)
    assert penetration(surface(), -0.7) == 0.0


def test_friction_opposes_slip_and_is_bounded_by_mu_fn():
    c = surface()
    pos = (2.0, -0.755)
    fn = normal_force(c, pos[1], 0.0)
    for vx in (0.2, -0.2, 1e-4, -1e-4):
        fx, fy = contact_force(c, pos, (vx, 0.0))
        assert np.sign(fx) == -np.sign(vx)
        assert abs(fx) <= c.mu * fy + 1e-12
    fx, _ = contact_force(c, pos, (0.2, 0.0))
    assert fx == pytest.approx(-c.mu * fn)
    fx, _ = contact_force(c, pos, (0.0, 0.0))
    assert fx == 0.0


def test_vectorised_over_samples():
    c = surface()
    pos = np.array([[2.0, 2.0, 2.0], [-0.70, -0.76, -0.77]])
    vel = np.zeros((2, 3))
    f = contact_force(c, pos, vel)
    assert f.shape == (2, 3)
    np.testing.assert_allclose(f[1], [0.0, c.k * 0.01, c.k * 0.02])


def test_elastic_energy_is_the_potential_of_the_elastic_force():
    """−dU/dY = k δⁿ, the Hunt–Crossley force at δ̇ = 0 (central differences)."""
    for n in (1.0, 1.5):
        c = surface(n=n)
        for y in (-0.751, -0.76, -0.78):
            h = 1e-7
            dU = (elastic_energy(c, y + h) - elastic_energy(c, y - h)) / (2 * h)
            assert -dU == pytest.approx(normal_force(c, y, 0.0), rel=1e-7)
    assert elastic_energy(surface(), -0.7) == 0.0


@pytest.mark.parametrize("n, v_in", [(1.0, 0.02), (1.5, 0.05), (1.0, 0.1)])
def test_restitution_is_hunt_and_crossleys(n, v_in):
    """A free mass hitting the surface at v_in rebounds with e ≈ 1 − (2/3) λ v_in, Hunt and Crossley's
    relation λ = 3(1 − e)/(2 v_in) for small damping; the force starts and ends at zero."""
    c = surface(n=n, damping=0.2)
    m = 50.0

    def rhs(t, s):
        return [s[1], normal_force(c, s[0], s[1]) / m]
    leave = lambda t, s: s[0] - c.y_surface  # noqa: E731
    leave.terminal, leave.direction = True, 1.0
    sol = solve_ivp(rhs, (0, 5.0), [c.y_surface - 1e-12, -v_in], events=leave, method="DOP853",
                    rtol=1e-11, atol=1e-14)
    e = sol.y_events[0][0][1] / v_in
    assert 1 - e == pytest.approx(2.0 / 3.0 * c.damping * v_in, rel=0.02)
    assert normal_force(c, c.y_surface - 1e-12, -1.0) < 1e-6      # no jump at touch-down
