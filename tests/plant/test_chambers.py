import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vdcgen.plant import actuator_derivative, friction_force, holding_state, project_state
from vdcgen.plant.chambers import (hydraulic_stiffness, leakage_flow, limit_pressures, piston_force,
                                   pressure_derivatives, stored_energy, volumes)

from .helpers import reference_cylinders, rk4

NO_FRICTION = {"friction": {"coulomb": 0, "static": 0, "viscous": 0}, "hydraulics": {"leakage": 0}}


def chambers():
    return reference_cylinders()[0].chambers


def test_volumes_and_force():
    c = chambers()
    va, vb = volumes(c, 0.2)
    assert va == pytest.approx(c.Va0 + c.Aa * 0.2)
    assert vb == pytest.approx(c.Vb0 + c.Ab * (c.stroke - 0.2))
    # outside the stroke the volumes stay at least the dead volumes
    assert volumes(c, -0.5)[0] == pytest.approx(c.Va0)
    assert volumes(c, 2.0)[1] == pytest.approx(c.Vb0)
    assert leakage_flow(c, 10e6, 4e6) == pytest.approx(c.leakage * 6e6)


def test_flow_into_closed_chamber_raises_pressure_at_beta_over_v():
    c = chambers()
    q = 1e-4
    dpa, dpb = pressure_derivatives(c, 5e6, 5e6, q, 0.0, 0.3, 0.0)
    assert dpa == pytest.approx(c.beta * q / (c.Va0 + c.Aa * 0.3))
    assert dpb == 0.0
    dpa, dpb = pressure_derivatives(c, 5e6, 5e6, 0.0, q, 0.3, 0.0)
    assert dpb == pytest.approx(c.beta * q / (c.Vb0 + c.Ab * (c.stroke - 0.3)))


def test_piston_motion_compresses_a_and_expands_b():
    c = chambers()
    dpa, dpb = pressure_derivatives(c, 5e6, 5e6, 0.0, 0.0, 0.3, 0.01)     # extending
    assert dpa < 0 and dpb > 0
    dpa, dpb = pressure_derivatives(c, 5e6, 5e6, 0.0, 0.0, 0.3, -0.01)
    assert dpa > 0 and dpb < 0


def _mass_on_cylinder(cyl, m, f_load, u=0.0):
    def f(z):
        dz, force = actuator_derivative(cyl, z[:4], u, z[4], z[5])
        return np.concatenate([dz, [z[5], (force - f_load) / m]])
    return f


def test_hydraulic_spring_frequency_against_analytic():
    # a mass on the closed cylinder oscillates at sqrt(k_h/m), k_h = β(Aa²/Va + Ab²/Vb)
    cyl = reference_cylinders(NO_FRICTION)[1]
    m, x0, f_load = 500.0, 0.3, 2.0e4
    z0 = np.concatenate([holding_state(cyl, f_load), [x0, 0.02]])
    rhs = _mass_on_cylinder(cyl, m, f_load)
    sol = solve_ivp(lambda t, z: rhs(z), (0, 0.3), z0, method="Radau", rtol=1e-9,
                    atol=[1e-9, 1e-9, 1e-3, 1e-3, 1e-12, 1e-12], dense_output=True)
    assert sol.success
    t = np.linspace(0, 0.3, 30001)
    v = sol.sol(t)[5]
    ups = t[1:][(v[:-1] < 0) & (v[1:] >= 0)]           # upward zero crossings of ẋ
    period = np.mean(np.diff(ups))
    k_h = hydraulic_stiffness(cyl.chambers, x0)
    assert 2 * np.pi / period == pytest.approx(np.sqrt(k_h / m), rel=2e-3)


def _energy(cyl, m, f_load, z):
    return 0.5 * m * z[5] ** 2 + f_load * z[4] + stored_energy(cyl.chambers, z[2], z[3], z[4])


def test_stored_energy_is_about_v_p_squared_over_two_beta():
    c = chambers()
    va, vb = volumes(c, 0.3)
    w = stored_energy(c, 12e6, 3e6, 0.3)
    assert w == pytest.approx(va * 12e6 ** 2 / (2 * c.beta) + vb * 3e6 ** 2 / (2 * c.beta), rel=0.01)


def test_free_oscillation_conserves_energy_without_friction():
    cyl = reference_cylinders(NO_FRICTION)[0]
    m, f_load = 2000.0, 3.0e4
    z0 = np.concatenate([holding_state(cyl, f_load), [0.3, 0.05]])
    rhs = _mass_on_cylinder(cyl, m, f_load)
    sol = solve_ivp(lambda t, z: rhs(z), (0, 0.5), z0, method="DOP853", rtol=1e-11,
                    atol=[1e-12, 1e-12, 1e-4, 1e-4, 1e-13, 1e-13])
    e = np.array([_energy(cyl, m, f_load, z) for z in sol.y.T])
    swing = 0.5 * m * 0.05 ** 2
    assert np.ptp(sol.y[5]) > 0.09                       # it does oscillate
    assert np.max(np.abs(e - e[0])) < 1e-6 * swing


def test_energy_is_non_increasing_with_friction_and_leakage():
    cyl = reference_cylinders({"hydraulics": {"leakage": 1e-11}})[0]
    m, f_load = 2000.0, 3.0e4
    z0 = np.concatenate([holding_state(cyl, f_load), [0.3, 0.2]])
    rhs = _mass_on_cylinder(cyl, m, f_load)
    sol = solve_ivp(lambda t, z: rhs(z), (0, 0.3), z0, method="LSODA", rtol=1e-10,
                    atol=[1e-12, 1e-12, 1e-4, 1e-4, 1e-13, 1e-13])
    e = np.array([_energy(cyl, m, f_load, z) for z in sol.y.T])
    assert e[-1] < e[0] - 0.5 * 0.5 * m * 0.2 ** 2       # most of the kinetic energy is gone
    assert np.all(np.diff(e) <= 1e-7 * abs(e[0]))


def test_power_balance_is_dissipative_pointwise():
    # dE/dt = −ẋ F(ẋ) − β (exp(pa/β) − exp(pb/β)) QL ≤ 0 for a closed valve (exact identity)
    cyl = reference_cylinders({"hydraulics": {"leakage": 1e-11}})[1]
    c = cyl.chambers
    m, f_load = 1500.0, 1.0e4
    rhs = _mass_on_cylinder(cyl, m, f_load)
    rng = np.random.default_rng(3)
    for _ in range(50):
        z = np.array([0.0, 0.0, rng.uniform(1e6, 19e6), rng.uniform(1e6, 19e6),
                      rng.uniform(0.05, 0.5), rng.uniform(-0.3, 0.3)])
        dz = rhs(z)
        h = 1e-5
        grad = np.array([(_energy(cyl, m, f_load, z + h * s * e) - _energy(cyl, m, f_load, z - h * s * e))
                         / (2 * h * s) for e, s in zip(np.eye(6), [1, 1, 1e6, 1e6, 0.1, 0.1])])
        de = grad @ dz
        ql = leakage_flow(c, z[2], z[3])
        leak_loss = c.beta * (np.exp(z[2] / c.beta) - np.exp(z[3] / c.beta)) * ql
        expected = -z[5] * friction_force(cyl.friction, z[5]) - leak_loss
        assert de == pytest.approx(expected, rel=1e-5, abs=1e-3)
        assert de <= 1e-3


def test_pressures_stay_within_limits_and_never_negative():
    cyl = reference_cylinders()[0]
    c = cyl.chambers
    assert c.p_min == 0.0 and c.p_max == pytest.approx(20e6)
    z = holding_state(cyl, 2e4)
    for xdot in (0.5, -0.5):              # drive the piston hard with the valve closed
        f = lambda z: actuator_derivative(cyl, z, 0.0, 0.3, xdot)[0]  # noqa: E731
        traj = rk4(f, z, 1e-4, 1000, lambda z: project_state(cyl, z))
        assert traj[:, 2:].min() >= 0.0 and traj[:, 2:].max() <= c.p_max
        end = traj[-1]
        if xdot > 0:
            assert end[2] == c.p_min and end[3] == c.p_max   # A cavitates, B relieves
        else:
            assert end[2] == c.p_max and end[3] == c.p_min
        # and the derivative holds them there
        d = f(end)
        assert d[2] == 0.0 and d[3] == 0.0
    np.testing.assert_array_equal(limit_pressures(c, np.array([-1e6, 25e6]), np.array([5e6, 5e6]))[0], [0.0, 20e6])


def test_pressure_limits_hold_without_projection():
    cyl = reference_cylinders()[0]
    z = holding_state(cyl, 2e4)
    sol = solve_ivp(lambda t, z: actuator_derivative(cyl, z, 0.0, 0.3, 0.3)[0], (0, 0.05), z,
                    method="LSODA", rtol=1e-8, atol=[1e-9, 1e-9, 1.0, 1.0])
    assert sol.success
    assert sol.y[2:].min() > -1e3 and sol.y[2:].max() < cyl.chambers.p_max + 1e3


def test_pressure_ode_of_a_closed_moving_piston_is_the_mass_balance():
    """Closed valve, no leakage, piston at constant speed: (E-16) gives dp = −β dV/V, so
    p(t) = p(0) − β ln(V(t)/V(0)) in each chamber (the oil mass V exp(p/β) is constant)."""
    c = reference_cylinders({"hydraulics": {"leakage": 0.0}})[0].chambers
    x0, v = 0.2, 0.05

    def rhs(t, p):
        return pressure_derivatives(c, p[0], p[1], 0.0, 0.0, x0 + v * t, v)
    p0 = np.array([9e6, 8e6])
    t = np.linspace(0.0, 0.1, 11)
    sol = solve_ivp(rhs, (0.0, 0.1), p0, method="DOP853", rtol=1e-12, atol=1e-6, t_eval=t)
    va0, vb0 = volumes(c, x0)
    va, vb = volumes(c, x0 + v * t)
    np.testing.assert_allclose(sol.y[0], p0[0] - c.beta * np.log(va / va0), rtol=1e-10)
    np.testing.assert_allclose(sol.y[1], p0[1] - c.beta * np.log(vb / vb0), rtol=1e-10)
    assert sol.y[0, -1] < 5e6 and sol.y[1, -1] > 1.1e7              # A expands, B compresses


def test_leakage_conserves_the_volume_weighted_pressure_and_equalises_exponentially():
    """Piston still, valve closed: Va ṗa + Vb ṗb = β (−QL + QL) = 0, and pa − pb decays at the rate
    β cl (1/Va + 1/Vb)."""
    c = reference_cylinders({"hydraulics": {"leakage": 2e-12}})[1].chambers
    x = 0.3
    va, vb = volumes(c, x)
    rate = c.beta * c.leakage * (1 / va + 1 / vb)
    T = 2.0 / rate
    sol = solve_ivp(lambda t, p: pressure_derivatives(c, p[0], p[1], 0.0, 0.0, x, 0.0), (0.0, T),
                    [15e6, 3e6], method="DOP853", rtol=1e-12, atol=1e-6, t_eval=np.linspace(0, T, 9))
    np.testing.assert_allclose(va * sol.y[0] + vb * sol.y[1], va * 15e6 + vb * 3e6, rtol=1e-12)
    np.testing.assert_allclose(sol.y[0] - sol.y[1], 12e6 * np.exp(-rate * sol.t), rtol=1e-8, atol=1.0)


def test_piston_force_is_the_virtual_work_of_the_closed_chambers():
    """f_p (E-17) = −d(W_a + W_b)/dx at constant oil masses (p following p0 − β ln(V/V0)), by
    central differences of the stored energy."""
    c = reference_cylinders()[0].chambers
    x0, p0 = 0.25, np.array([11e6, 4e6])
    va0, vb0 = volumes(c, x0)

    def energy(x):
        va, vb = volumes(c, x)
        return stored_energy(c, p0[0] - c.beta * np.log(va / va0), p0[1] - c.beta * np.log(vb / vb0), x)
    h = 1e-6
    assert -(energy(x0 + h) - energy(x0 - h)) / (2 * h) == pytest.approx(
        piston_force(c, p0[0], p0[1]), rel=1e-7)
