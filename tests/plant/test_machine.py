"""The Python plant (vdcgen.plant.machine): passive on its own, and its RK4 with projection (E-28)
converges at fourth order to scipy's solve_ivp on the whole machine."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import vdcgen
from vdcgen.plant import Plant, plant_params_from_spec

from .helpers import SPEC

START = np.radians([35.9, -99.8])


def plant(overrides=None):
    model = vdcgen.load(SPEC)
    return Plant(model, plant_params_from_spec(model.spec, overrides or {}))


def moving_state(p):
    """At the start pose, joints moving, spools open a little: no stop or limit is reached in 30 ms."""
    y = p.rest_state(START)
    y[2:4] = [0.05, -0.08]
    y[4::4] = [0.1, -0.1]
    return y


def test_plant_alone_is_passive():
    p = plant()
    y = p.rest_state(START)
    y[2:4] = [0.05, -0.08]                      # a kick: joint velocities, valves closed
    u = np.zeros(2)
    e0 = p.energy(y)["total"]
    es = [e0]
    for _ in range(100):                        # 0.3 s
        y = p.rk4(y, u, 2.5e-4, 12)
        es.append(p.energy(y)["total"])
    es = np.array(es)
    assert np.all(np.isfinite(es))
    assert np.max(np.diff(es)) <= 1e-6 * abs(e0) + 1e-3   # never grows (up to integration error)
    assert es[-1] < es[0]                                   # friction and leakage dissipate


def test_rk4_converges_at_fourth_order_to_solve_ivp_on_the_whole_plant():
    p = plant({"contact": {"point": [0.0, -0.6, 0.0]}})
    y0, u, T = moving_state(p), np.array([0.15, -0.1]), 0.03
    scale = np.r_[1.0, 1.0, 1.0, 1.0, np.tile([1.0, 100.0, 1e7, 1e7], 2)]       # rad, rad/s, -, 1/s, Pa
    ref = solve_ivp(lambda t, y: p.derivative(y, u), (0.0, T), y0, method="DOP853", rtol=1e-12,
                    atol=1e-13 * scale).y[:, -1]
    errors = [np.max(np.abs(p.rk4(y0, u, T / n, n) - ref) / scale) for n in (30, 60, 120)]   # h = 1 … 0.25 ms
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-8                                # at the loop's h = 0.25 ms
    assert orders == pytest.approx([4.0, 4.0], abs=0.3)
