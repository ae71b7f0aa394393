"""The stiff, damped end stops of the joint limits and the cylinder strokes (E-37), against the
exact solution of a mass on a spring-damper, and their tuning in the plant."""
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from vdcgen.plant import Plant, plant_params_from_spec
from vdcgen.plant.stops import StopParams, end_stop_force, stop_energy, stop_gains

from .helpers import SPEC


def test_zero_inside_and_never_pulling():
    k, d = 1e4, 50.0
    assert end_stop_force(0.5, 3.0, -1.0, 1.0, k, d) == 0.0
    assert end_stop_force(1.01, 0.0, -1.0, 1.0, k, d) == pytest.approx(-k * 0.01)
    assert end_stop_force(-1.01, 0.0, -1.0, 1.0, k, d) == pytest.approx(k * 0.01)
    assert end_stop_force(1.01, -10.0, -1.0, 1.0, k, d) == 0.0          # leaving fast: no pull
    assert end_stop_force(1.01, 1.0, -1.0, 1.0, k, d) == pytest.approx(-(k * 0.01 + d))
    assert stop_energy(1.01, -1.0, 1.0, k) == pytest.approx(0.5 * k * 1e-4)


def test_a_mass_hitting_the_stop_is_the_damped_oscillator():
    """m ẍ = f_stop(x, ẋ) from x = hi at v0: until the spring-damper would pull, x − hi is
    (v0/ω_d) exp(−ζωt) sin(ω_d t); the largest excursion is at tan(ω_d t*) = ω_d/(ζω)."""
    m, p, v0 = 2e-3, StopParams(), 0.5
    k, d = stop_gains(p, m)
    w = 2 * math.pi * p.frequency
    assert (k, d) == pytest.approx((m * w ** 2, 2 * p.damping * m * w))
    wd = w * math.sqrt(1 - p.damping ** 2)
    sol = solve_ivp(lambda t, s: [s[1], end_stop_force(s[0], s[1], -1.0, 1.0, k, d) / m], (0, 0.2 / p.frequency),
                    [1.0, v0], method="DOP853", rtol=1e-11, atol=1e-14, dense_output=True)
    t_star = math.atan(wd / (p.damping * w)) / wd
    exact = v0 / wd * math.exp(-p.damping * w * t_star) * math.sin(wd * t_star)
    assert sol.sol(t_star)[0] - 1.0 == pytest.approx(exact, rel=1e-7)
    assert exact < v0 / w                                    # stiff: a 0.5 rad/s hit stays within 0.4 mrad


def test_the_plant_tunes_each_stop_to_its_joint():
    import vdcgen
    model = vdcgen.load(SPEC)
    plant = Plant(model, plant_params_from_spec(model.spec, {"stops": {"frequency": 100.0, "damping": 1.0}}))
    q_mid = np.array([0.5 * (j.lower + j.upper) for j in model.joints])
    M = pin.crba(plant.pin, plant.pin.createData(), q_mid)
    for j in model.joints:
        lo, hi, k, d = plant.joint_stops[j.index]
        assert (lo, hi) == (j.lower, j.upper)
        assert k == pytest.approx(M[j.index, j.index] * (2 * math.pi * 100.0) ** 2)
        assert d == pytest.approx(2.0 * math.sqrt(k * M[j.index, j.index]))
    y = plant.rest_state(q_mid)
    y[0] = model.joints[0].upper + 0.01                    # past the lift's upper limit: pushed back
    assert plant.derivative(y, np.zeros(2))[2] < plant.derivative(plant.rest_state(q_mid), np.zeros(2))[2] - 10
