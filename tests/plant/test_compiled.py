"""The compiled plant (vdcgen.plant.compiled) against independent oracles.

- its rigid body (vdcgen.plant.rnea) is `pinocchio.rnea` and `pinocchio.aba`, on all reference specs;
- its derivative is `pinocchio.aba` of the cylinder torques J_x (f_p − F) and the contact torque
  J_Gᵀ F_env, with the frame Jacobian and the tool kinematics from Pinocchio, and its cylinder
  rates are the plant laws evaluated by numpy (the same definitions, so this checks the C they
  were emitted to, at states in and out of contact, at and past the stops); the ideal-actuator
  machines (tests/plant/test_ideal_plant.py) likewise;
- its power balance: d/dt(kinetic + gravity + chamber + contact energy, from Pinocchio and W of
  (E-16)) is the friction and contact dissipation, pointwise;
- its sample is RK4 (E-28) of its derivative: against solve_ivp at tight tolerance.
"""
import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import vdcgen
from vdcgen.plant.linkage import lever, piston_position
from vdcgen.plant import (CompiledPlant, Plant, actuator_derivative, contact_force, friction_force, plant_params_from_spec,
                          stack)
from vdcgen.plant.rnea import Rnea

from ..conftest import REFERENCE_SPECS
from .helpers import RIG_START, SPEC, cylinders, random_states

H, SUBSTEPS = 2.5e-4, 12
START = RIG_START
OVERRIDES = [{}, {"contact": {"point": [0.0, -0.6, 0.0]}},
             {"payload_mass": 617.5, "contact": {"point": [0.0, -0.55, 0.0], "k": 1e6}}]


def build(overrides):
    model = vdcgen.load(SPEC)
    plant = Plant(model, plant_params_from_spec(model.spec, overrides))
    return plant, CompiledPlant(plant, H, SUBSTEPS)


@pytest.fixture(scope="module", params=OVERRIDES, ids=["free", "contact", "payload-stiff-contact"])
def plants(request):
    return build(request.param)


def split(y):
    """(θ, θ̇, z (2, 4)): the rig's state, its two cylinders' [s, ṡ, pa, pb] in joint order (vdcgen.plant.layout)."""
    return y[:2], y[2:4], y[4:].reshape(2, 4)


def tool(plant, q, dq):
    """Pinocchio's tool point: its position, [v; ω] and the LOCAL_WORLD_ALIGNED Jacobian (base axes)."""
    m, d = plant.pin, plant.pin.createData()
    pin.forwardKinematics(m, d, q)
    pin.updateFramePlacements(m, d)
    J = pin.computeFrameJacobian(m, d, q, plant.fid, pin.LOCAL_WORLD_ALIGNED)
    return d.oMf[plant.fid].translation.copy(), J @ dq, J


@pytest.mark.parametrize("spec", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_rigid_body_is_pinocchio(spec):
    import casadi as ca
    pm = vdcgen.load(spec).to_pinocchio()
    data, rnea, n = pm.createData(), Rnea(pm), pm.nv
    q, dq, ddq, tau = (ca.SX.sym(s, n) for s in ("q", "dq", "ddq", "tau"))
    f = ca.Function("f", [q, dq, ddq, tau], [rnea(q, dq, ddq), rnea.forward_dynamics(q, dq, tau)])
    rng = np.random.default_rng(1)
    for _ in range(10):
        a, b, c, d = (rng.normal(size=n) for _ in range(4))
        t_c, acc_c = (np.asarray(x, float).ravel() for x in f(a, b, c, d))
        t_p, acc_p = pin.rnea(pm, data, a, b, c), pin.aba(pm, data, a, b, d)
        np.testing.assert_allclose(t_c, t_p, rtol=1e-10, atol=1e-10 * np.abs(t_p).max())
        np.testing.assert_allclose(acc_c, acc_p, rtol=1e-9, atol=1e-9 * np.abs(acc_p).max())


def test_derivative_is_aba_of_the_cylinder_and_contact_forces(plants):
    plant, cp = plants
    cyl = stack(cylinders(plant))
    link, in_contact = cyl.linkage, 0
    for y, u in random_states(plant, 120):
        q, dq, z = split(y)
        d = cp.derivative(y, u)
        jx = lever(link, q)
        dz, f = actuator_derivative(cyl, z, u, piston_position(link, q), jx * dq)   # (E-13)-(E-18)
        p, V, J = tool(plant, q, dq)
        F = np.asarray(contact_force(plant.contact, p, V[:3]), float)                      # (E-27)
        ddq = pin.aba(plant.pin, plant.pin.createData(), q, dq, jx * f + J[:3].T @ F)
        np.testing.assert_array_equal(d[:2], dq)
        np.testing.assert_allclose(d[2:4], ddq, rtol=1e-9, atol=1e-9 * np.abs(ddq).max())
        np.testing.assert_allclose(d[4:], dz.ravel(), rtol=1e-9, atol=1e-9 * np.abs(dz).max())
        in_contact += F[1] > 0
    assert in_contact > 10 or not plant.contact.active


def test_outputs_are_pinocchio_kinematics_contact_and_piston_force(plants):
    plant, cp = plants
    c = stack(cylinders(plant)).chambers
    for y, u in random_states(plant, 30, seed=2):
        q, dq, z = split(y)
        p, V, _ = tool(plant, q, dq)
        p_c, V_c, F_c, R_c, fp_c = cp.outputs(y, u)
        np.testing.assert_allclose(p_c, p, atol=1e-12)
        np.testing.assert_allclose(V_c, V, atol=1e-12)
        np.testing.assert_allclose(R_c.reshape(3, 3, order="F"), plant.tool(q, dq)[1], atol=1e-12)
        np.testing.assert_allclose(F_c, contact_force(plant.contact, p, V[:3]), rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(fp_c, c.Aa * z[:, 2] - c.Ab * z[:, 3], rtol=1e-12)     # (E-17)


@pytest.mark.parametrize("surface", [None, 0.005], ids=["free", "contact"])
def test_power_balance_with_closed_valves(surface):
    """Valves closed, no leakage: dE/dt = −Σ ẋ F(ẋ) + F_env·v_G + k δⁿ δ̇ ≤ 0, where E is Pinocchio's
    kinetic and gravity energy, the chambers' W (E-16) and the contact's k δⁿ⁺¹/(n + 1); E's gradient
    by central differences, its rate along the compiled derivative. `surface`: this far above the
    tool at the start pose, so that about half the states press into it."""
    overrides = {"hydraulics": {"leakage": 0.0}}
    if surface is not None:
        p0, _, _ = tool(build(overrides)[0], START, np.zeros(2))
        overrides["contact"] = {"point": [0.0, float(p0[1]) + surface, 0.0]}
    plant, cp = build(overrides)
    energy = lambda y: plant.energy(y)["total"]          # noqa: E731
    scale = np.r_[1e-6 * np.ones(4), np.tile([1e-6, 1e-6, 10.0, 10.0], 2)]
    rng = np.random.default_rng(4)
    pressing = 0
    for i in range(20):
        y = plant.rest_state(START + rng.normal(0, 0.005, 2))
        y[2:4] = rng.normal(0, 0.1, 2)
        y[6::4], y[7::4] = rng.uniform(2e6, 18e6, 2), rng.uniform(2e6, 18e6, 2)
        grad = np.array([(energy(y + e * s) - energy(y - e * s)) / (2 * s) for e, s in zip(np.eye(12), scale)])
        rate = grad @ cp.derivative(y, np.zeros(2))
        q, dq, _ = split(y)
        cyl = stack(cylinders(plant))
        xdot = lever(cyl.linkage, q) * dq
        p_G, V_G, F, _, _ = cp.outputs(y, np.zeros(2))
        expected = -np.sum(xdot * friction_force(cyl.friction, xdot)) + F @ V_G[:3]
        if surface is not None and p_G[1] < plant.contact.point[1]:
            pressing += 1
            delta, delta_dot = plant.contact.point[1] - p_G[1], -V_G[1]
            expected += plant.contact.k * delta ** plant.contact.n * delta_dot          # dU/dt
        assert rate == pytest.approx(expected, rel=1e-6, abs=1e-3), i
        assert expected <= 1e-9
    assert surface is None or 5 <= pressing <= 15


def test_sample_is_rk4_of_the_derivative_against_solve_ivp():
    plant, cp = build({"contact": {"point": [0.0, -0.6, 0.0]}})
    y = plant.rest_state(START)
    y[2:4], y[4::4] = [0.05, -0.08], [0.1, -0.1]
    u, samples = np.array([0.15, -0.1]), 10
    scale = np.r_[1.0, 1.0, 1.0, 1.0, np.tile([1.0, 100.0, 1e7, 1e7], 2)]       # rad, rad/s, -, 1/s, Pa
    ref = solve_ivp(lambda t, x: cp.derivative(x, u), (0.0, samples * SUBSTEPS * H), y, method="DOP853",
                    rtol=1e-12, atol=1e-13 * scale).y[:, -1]
    for _ in range(samples):
        y = cp.sample(y, u)
    assert np.max(np.abs(y - ref) / scale) < 1e-8


def test_sample_projects_onto_the_stops():
    plant, cp = build({})
    y = plant.rest_state(START)
    y[4:] = [1.3, 40.0, 25e6, -2e6, -1.1, -5.0, 8e6, 21e6]            # both spools and all pressures out
    y1 = cp.sample(y, np.array([2.0, -2.0]))
    z, c = y1[4:].reshape(2, 4), stack(cylinders(plant)).chambers
    np.testing.assert_array_equal(z[:, 0], [1.0, -1.0])              # pushed against the stops
    np.testing.assert_array_equal(z[:, 1], [0.0, 0.0])
    assert np.all((z[:, 2:] >= c.p_min[:, None]) & (z[:, 2:] <= c.p_max[:, None]))


def test_an_edited_cached_plant_source_is_written_again(tmp_path, capsys):
    """Issue 20: an edited cached plant C silently changed the plant. The kept source is compared
    with the plant's text before it is compiled; an edited one is reported and written again."""
    model = vdcgen.load(SPEC)
    plant = Plant(model, plant_params_from_spec(model.spec, {}))
    first = CompiledPlant(plant, H, SUBSTEPS, cache_dir=tmp_path)
    text = first.source.read_text()
    y, u = next(random_states(plant, 1, seed=3))
    want = first.sample(y, u)
    assert "9.81" in text or "9.8100000000000005e+00" in text
    first.source.write_text(text.replace("9.81", "19.62").replace("9.8100000000000005e+00", "1.9620000000000001e+01"))
    capsys.readouterr()
    again = CompiledPlant(plant, H, SUBSTEPS, cache_dir=tmp_path)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"warning: cached compiled plant C {first.source} ")
    assert again.source == first.source and again.source.read_text() == text
    assert np.array_equal(again.sample(y, u), want)


def test_a_plant_built_before_is_neither_derived_nor_generated_again(tmp_path, monkeypatch):
    """Issue 24: the compiled plant's C is kept under a key of what it is made from
    (vdcgen.plant.compiled.inputs_key); a plant built before loads it without building its CasADi
    functions, a plant that differs only in its runtime parameters too, and a plant that differs in
    a constant of the C (the supply pressure) gets a key of its own."""
    import dataclasses
    import vdcgen.plant.compiled as compiled
    model = vdcgen.load(SPEC)
    params = plant_params_from_spec(model.spec, {})
    plant = Plant(model, params)
    first = CompiledPlant(plant, H, SUBSTEPS, cache_dir=tmp_path)
    y, u = next(random_states(plant, 1, seed=5))
    want = first.sample(y, u)

    def refuse(*_a, **_k):
        raise AssertionError("the plant was derived again")
    monkeypatch.setattr(compiled, "plant_functions", refuse)
    again = CompiledPlant(Plant(model, params), H, SUBSTEPS, cache_dir=tmp_path)
    assert again.source == first.source and np.array_equal(again.sample(y, u), want)
    # θ_p (vdcgen.plant.runtime) is an input of the one build: a heavier payload, slower valves,
    # more friction and a softer oil load the same C, and it is their machine (Pinocchio's ABA in RK4)
    scaled = plant_params_from_spec(model.spec, {"scale": {"payload_mass": 1.3, "valve": 0.8, "friction": 2.0,
                                                           "beta": 0.7}})
    heavier = Plant(model, scaled)
    other = CompiledPlant(heavier, H, SUBSTEPS, cache_dir=tmp_path)
    assert other.source == first.source and not np.array_equal(other.sample(y, u), want)
    np.testing.assert_allclose(other.sample(y, u), heavier.rk4(y, u, H, SUBSTEPS), rtol=1e-9, atol=1e-9)
    monkeypatch.undo()
    cyl = params.actuators[0]
    higher = dataclasses.replace(cyl, chambers=dataclasses.replace(cyl.chambers, p_supply=cyl.chambers.p_supply * 1.1))
    supply = Plant(model, dataclasses.replace(params, actuators=(higher, *params.actuators[1:])))
    assert compiled.inputs_key(supply, H, SUBSTEPS, "rk4") != compiled.inputs_key(plant, H, SUBSTEPS, "rk4")
    assert compiled.inputs_key(plant, H, SUBSTEPS, "ros2") != compiled.inputs_key(plant, H, SUBSTEPS, "rk4")
    assert compiled.inputs_key(plant, H / 2, SUBSTEPS, "rk4") != compiled.inputs_key(plant, H, SUBSTEPS, "rk4")
