"""ROS2 (vdcgen.plant.integrator.ros2_step), the plant's linearly implicit integrator, against
independent oracles: the exact solution of linear systems (order 2, L-stability: a mode with
h·λ = −10⁴ is damped, where RK4 diverges), scipy's Radau on the compiled plant's own derivative,
and the converged RK4 loop of a stiff-friction press."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from tests.conftest import SPECS
from vdcgen.plant.compiled import CompiledPlant
from vdcgen.plant.integrator import casadi_step, rk4_step, ros2_step
from vdcgen.sim.loop import run
from vdcgen.sim.preflight import prepare
from vdcgen.sim.scenario import load_scenario, parse_scenario

A = np.array([[0.0, 1.0], [-400.0, -4.0]])          # a lightly damped 3 Hz oscillator


def _ros2_numpy(f, y, h, steps, J):
    for _ in range(steps):
        y = ros2_step(f, y, h, jacobian=lambda _: J, solve=np.linalg.solve)
    return y


def test_ros2_is_second_order_on_a_linear_system():
    y0, T = np.array([1.0, 0.0]), 0.5
    exact = expm(A * T) @ y0
    errors = [np.linalg.norm(_ros2_numpy(lambda y: A @ y, y0, T / n, n, A) - exact) for n in (1000, 2000, 4000)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 2.0, atol=0.05)


def test_ros2_damps_a_stiff_mode_that_rk4_amplifies():
    lam, h = -1.0e7, 1.0e-3                          # h·λ = −10⁴
    f = lambda y: lam * y                            # noqa: E731
    y_ros = _ros2_numpy(f, np.array([1.0]), h, 10, np.array([[lam]]))
    y_rk4 = np.array([1.0])
    for _ in range(10):
        y_rk4 = rk4_step(f, y_rk4, h)
    assert abs(y_ros[0]) < 1e-6 and abs(y_rk4[0]) > 1e10


def test_the_compiled_ros2_plant_follows_radau_on_its_derivative():
    """The timber crane (a passive grapple: a stiff mode of −1.3·10⁴ 1/s at rest) for 0.1 s with the
    valves held: ROS2 at 1 ms against scipy's Radau (rtol 1e-10) on the same compiled derivative
    (RK4 at 1 ms, h·λ = −13, is outside its stability region there)."""
    spec = SPECS / "timber_crane_4dof.yaml"
    setup = prepare(spec, load_scenario("log-press", spec))
    u = np.zeros(setup.plant.n)
    ros = CompiledPlant(setup.plant, 1e-3, 1, integrator="ros2")
    y, T = setup.y0.copy(), 0.1
    for _ in range(int(round(T / 1e-3))):
        y = ros.sample(y, u)
    ref = solve_ivp(lambda t, x: ros.derivative(x, u), (0.0, T), setup.y0, method="Radau", rtol=1e-10,
                    atol=1e-12, jac=lambda t, x: np.array(_jacobian(ros)(x, u)))
    n = setup.plant.n
    np.testing.assert_allclose(y[:n], ref.y[:n, -1], atol=1e-6)        # joint positions [rad, m]
    np.testing.assert_allclose(y[n:2 * n], ref.y[n:2 * n, -1], atol=1e-4)


def _jacobian(cplant):
    from vdcgen.plant.compiled import plant_functions
    deriv, _, _ = plant_functions(cplant.plant, cplant.h, 1)
    y, u = ca.SX.sym("y", cplant.plant.size), ca.SX.sym("u", cplant.plant.n)
    return ca.Function("J", [y, u], [ca.jacobian(deriv(y, u), y)])


def test_casadi_step_refuses_an_unknown_integrator():
    y = ca.SX.sym("y")
    with pytest.raises(ValueError, match="rk4, ros2"):
        casadi_step("euler", lambda x: -x, y, 1e-3, lambda x: x)


def test_ros2_on_the_press_matches_the_converged_rk4(tmp_path):
    """serial_6dof's press, its table's friction stiff on the tool's light tangential mode: ROS2 at
    2.5e-4 s against RK4 at 2e-5 s (converged, docs/benchmarks.md), over the press."""
    spec = SPECS / "serial_6dof.yaml"
    base = dataclasses.replace(load_scenario("press-table", spec), duration=5.0)
    ref, _ = run(spec, dataclasses.replace(base, integrator="rk4", substep=2e-5), tmp_path, lambda *_: None)
    ros, info = run(spec, dataclasses.replace(base, integrator="ros2", substep=2.5e-4), tmp_path, lambda *_: None)
    assert info["integrator"].startswith("ROS2")
    assert np.abs(ros["F_env"]).max() > 50.0
    np.testing.assert_allclose(ros["F_env"], ref["F_env"], atol=0.1)        # N, of 100 N pressed
    np.testing.assert_allclose(ros["q"], ref["q"], atol=2e-5)


def test_a_scenario_names_its_integrator():
    sc = parse_scenario("name: s\npath: [{duration: 0.1}]\nintegrator: ros2\n")
    assert sc.integrator == "ros2"
    from vdcgen.errors import SpecError
    with pytest.raises(SpecError) as e:
        parse_scenario("name: s\npath: [{duration: 0.1}]\nintegrator: euler\n", "s.yaml")
    assert e.value.path == "integrator" and "rk4, ros2" in e.value.expected


def test_the_compiled_ros2_step_is_the_formula_with_a_pivoted_solve():
    """The rig's ROS2 substep, compiled (its solve equilibrated by the states' scales, CasADi's
    symbolic solve does not pivot), against the same formula in numpy with LAPACK's pivoted LU on
    CasADi's exact Jacobian, at random states in and out of contact (cond(W) up to ~1e11 unscaled):
    the increments agree to 1e-6 of their own size."""
    import vdcgen
    from vdcgen.plant import Plant, plant_params_from_spec
    from vdcgen.plant.actuation import project
    from vdcgen.plant.compiled import plant_functions
    from vdcgen.plant.integrator import ROS2_GAMMA
    from .helpers import SPEC as RIG_SPEC, random_states
    model = vdcgen.load(RIG_SPEC)
    plant = Plant(model, plant_params_from_spec(model.spec, {"contact": {"point": [0.0, -0.75, 0.0], "k": 1.0e6}}))
    h = 2.5e-4
    cp = CompiledPlant(plant, h, 1, integrator="ros2")
    deriv, _, _ = plant_functions(plant, h, 1)
    ys, us = ca.SX.sym("y", plant.size), ca.SX.sym("u", plant.n)
    jac = ca.Function("J", [ys, us], [ca.jacobian(deriv(ys, us), ys)])
    worst = 0.0
    for y, u in random_states(plant, 10, seed=11):
        y = np.array(project(plant, y), float)                 # start inside the stops
        f = lambda x: np.asarray(deriv(x, u), float).ravel()   # noqa: E731
        W = np.eye(plant.size) - ROS2_GAMMA * h * np.array(jac(y, u), float)
        k1 = np.linalg.solve(W, f(y))
        k2 = np.linalg.solve(W, f(y + h * k1) - 2.0 * k1)
        want = np.array(project(plant, y + h * (1.5 * k1 + 0.5 * k2)), float)
        got = cp.sample(y, u)
        moved = np.abs(want - y) > 1e-12 * np.maximum(np.abs(y), 1.0)       # entries the step moves
        worst = max(worst, float(np.max(np.abs(got - want)[moved] / np.abs(want - y)[moved])))
    assert worst < 1e-6, worst
