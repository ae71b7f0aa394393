import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from vdcgen.plant import ContactParams, contact_force
from vdcgen.plant.contact import elastic_energy, horizontal, normal_force, penetration

UP = (0.0, 1.0, 0.0)


def surface(**kw):
    """The rig's surface Y = −0.75 m, normal +Y."""
    return ContactParams(point=(0.0, -0.75, 0.0), normal=UP, **kw)


def at(x, y, z=0.0):
    return np.array([x, y, z])


def test_zero_out_of_contact_and_in_free_space():
    c = surface()
    np.testing.assert_array_equal(contact_force(c, at(2.0, -0.70), at(0.3, -0.5)), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(contact_force(ContactParams(), at(2.0, -5.0), at(0.3, -0.5)), [0.0, 0.0, 0.0])


def test_equals_k_delta_at_rest_and_pushes_the_tool_out():
    c = surface()
    delta = 0.004
    fx, fy, fz = contact_force(c, at(2.0, -0.75 - delta), at(0.0, 0.0))
    assert fy == pytest.approx(c.k * delta)
    assert fy > 0 and fx == 0.0 and fz == 0.0
    gf = -contact_force(c, at(2.0, -0.75 - delta), at(0.0, 0.0))     # the paper's Gf
    assert gf[1] == pytest.approx(-c.k * delta)


def test_hunt_crossley_damping_and_no_pull():
    c = surface()
    d = 0.002
    assert normal_force(c, d, 0.2) == pytest.approx(c.k * d * (1 + c.damping * 0.2))
    assert normal_force(c, d, -1.0) == 0.0        # separating fast: 1 + λ δ̇ < 0 → clipped
    assert normal_force(c, d, -0.5) > 0.0
    assert normal_force(c, -d, 0.0) == 0.0


def test_exponent_and_stiffness_range():
    for k in (1e5, 3e5, 1e6):
        c = surface(k=k, n=1.5)
        assert normal_force(c, 0.01, 0.0) == pytest.approx(k * 0.01 ** 1.5)
    assert penetration(surface(), at(0.0, -0.7)) == 0.0


def test_friction_opposes_slip_in_the_plane_and_is_bounded_by_mu_fn():
    c = surface()
    pos = at(2.0, -0.755)
    fn = normal_force(c, 0.005, 0.0)
    for v in (at(0.2, 0.0), at(-0.2, 0.0), at(1e-4, 0.0), at(0.0, 0.0, 0.3), at(0.1, 0.0, -0.1)):
        F = contact_force(c, pos, v)
        ft = F - F[1] * np.array(UP)
        assert ft @ v < 0 and np.linalg.norm(np.cross(ft, v)) < 1e-9 * np.linalg.norm(ft)   # against the slip
        assert np.linalg.norm(ft) <= c.mu * F[1] + 1e-12
    assert contact_force(c, pos, at(0.2, 0.0))[0] == pytest.approx(-c.mu * fn)
    assert contact_force(c, pos, at(0.0, 0.0))[0] == 0.0
    # one slip axis: the 1-D law −μ Fn tanh(v / v_slip)
    assert contact_force(c, pos, at(4e-4, 0.0))[0] == pytest.approx(-c.mu * fn * np.tanh(0.4), rel=1e-9)


def test_a_plane_of_any_orientation_is_the_rig_surface_turned():
    """Turning the plane, the tool's position and velocity together turns the force with them."""
    c = surface(mu=0.4, damping=2.0)
    rng = np.random.default_rng(3)
    for _ in range(20):
        R = Rotation.random(random_state=rng).as_matrix()
        p0 = rng.normal(size=3)
        turned = ContactParams(point=tuple(R @ (np.array(c.point)) + p0), normal=tuple(R @ np.array(UP)),
                               k=c.k, damping=c.damping, mu=c.mu)
        p, v = at(*rng.uniform([-1, -0.76, -1], [1, -0.74, 1])), rng.normal(0, 0.05, 3)
        np.testing.assert_allclose(contact_force(turned, R @ p + p0, R @ v), R @ contact_force(c, p, v),
                                   rtol=1e-9, atol=1e-9)


def test_horizontal_plane_against_gravity():
    p, n = horizontal(-0.75, (0.0, -9.81, 0.0))
    assert np.allclose(p, [0.0, -0.75, 0.0]) and np.allclose(n, UP)
    p, n = horizontal(0.2, (0.0, 0.0, -9.81))
    assert np.allclose(p, [0.0, 0.0, 0.2]) and np.allclose(n, [0.0, 0.0, 1.0])


def test_vectorised_over_samples():
    c = surface()
    pos = np.array([[2.0, 2.0, 2.0], [-0.70, -0.76, -0.77], [0.0, 0.0, 0.0]])
    vel = np.zeros((3, 3))
    f = contact_force(c, pos, vel)
    assert f.shape == (3, 3)
    np.testing.assert_allclose(f[1], [0.0, c.k * 0.01, c.k * 0.02])


def test_elastic_energy_is_the_potential_of_the_elastic_force():
    """−∇U = k δⁿ n, the Hunt–Crossley force at rest (central differences along the normal)."""
    for n in (1.0, 1.5):
        c = surface(n=n)
        for y in (-0.751, -0.76, -0.78):
            h = 1e-7
            dU = (elastic_energy(c, at(0.3, y + h)) - elastic_energy(c, at(0.3, y - h))) / (2 * h)
            assert -dU == pytest.approx(contact_force(c, at(0.3, y), at(0.0, 0.0))[1], rel=1e-7)
    assert elastic_energy(surface(), at(0.0, -0.7)) == 0.0


@pytest.mark.parametrize("n, v_in", [(1.0, 0.02), (1.5, 0.05), (1.0, 0.1)])
def test_restitution_is_hunt_and_crossleys(n, v_in):
    """A free mass hitting the surface at v_in rebounds with e ≈ 1 − (2/3) λ v_in, Hunt and Crossley's
    relation λ = 3(1 − e)/(2 v_in) for small damping; the force starts and ends at zero."""
    c = surface(n=n, damping=0.2)
    m = 50.0
    y_s = c.point[1]

    def rhs(t, s):
        return [s[1], contact_force(c, at(0.0, s[0]), at(0.0, s[1]))[1] / m]
    leave = lambda t, s: s[0] - y_s  # noqa: E731
    leave.terminal, leave.direction = True, 1.0
    sol = solve_ivp(rhs, (0, 5.0), [y_s - 1e-12, -v_in], events=leave, method="DOP853", rtol=1e-11, atol=1e-14)
    e = sol.y_events[0][0][1] / v_in
    assert 1 - e == pytest.approx(2.0 / 3.0 * c.damping * v_in, rel=0.02)
    assert normal_force(c, 1e-12, 1.0) < 1e-6      # no jump at touch-down
