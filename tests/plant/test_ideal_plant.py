"""The plant of machines with ideal actuators (issue 12): every moving joint a torque source,
saturated, optionally lagged (E-36); a cylinder and an ideal actuator on one machine; a contact
plane of any orientation (E-27). Oracles: `pinocchio.aba` with Pinocchio's own frame Jacobian,
the exact solution of the lag, and the rig's hydraulic laws evaluated by numpy."""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from vdcgen.plant.linkage import lever, piston_position
from vdcgen.plant import CompiledPlant, Plant, actuator_derivative, contact_force, plant_params_from_spec
from vdcgen.spec import parse_spec

from .helpers import cylinders, ideals

ROOT = Path(__file__).resolve().parents[2]
TILTED = {"contact": {"point": [0.55, -0.1, 0.25], "normal": [0.3, -0.2, 1.0], "mu": 0.4}}


def lagged(spec_path, T=0.004):
    """The spec with a first-order lag T on every ideal actuator (the schema's time_constant)."""
    text = spec_path.read_text().replace("type: ideal,", f"type: ideal, time_constant: {T},")
    return parse_spec(text, str(spec_path))


def pin_tool(plant, q, dq):
    d = plant.pin.createData()
    pin.forwardKinematics(plant.pin, d, q, dq)
    pin.updateFramePlacements(plant.pin, d)
    J = pin.computeFrameJacobian(plant.pin, d, q, plant.fid, pin.LOCAL_WORLD_ALIGNED)
    return d.oMf[plant.fid].translation.copy(), J @ dq, J


def inside_limits(model, rng):
    return np.array([rng.uniform(j.lower + 0.05, j.upper - 0.05) for j in model.joints])


@pytest.mark.parametrize("name", ["serial_6dof", "panda"])
@pytest.mark.parametrize("lag", [0.0, 0.004], ids=["no lag", "lag"])
def test_derivative_is_aba_of_the_saturated_torques_and_the_contact(name, lag):
    spec = lagged(ROOT / "specs" / f"{name}.yaml", lag)
    from vdcgen.model import Model
    model = Model(spec)
    plant = Plant(model, plant_params_from_spec(spec, TILTED))
    cp = CompiledPlant(plant, 2.5e-4, 2)
    limits = np.array([a.effort_limit for a in ideals(plant)])
    rng, n, touching = np.random.default_rng(5), plant.n, 0
    assert plant.size == 2 * n + (n if lag else 0)
    for _ in range(40):
        q, dq = inside_limits(model, rng), rng.normal(0, 0.5, n)
        e = rng.uniform(-1.0, 1.0, n) * limits
        y = np.concatenate([q, dq, e if lag else []])
        u = rng.uniform(-2.0, 2.0, n) * limits                         # half of them saturate
        tau = e if lag else np.clip(u, -limits, limits)                # (E-36)
        p, V, J = pin_tool(plant, q, dq)
        F = np.asarray(contact_force(plant.contact, p, V[:3]), float)
        touching += F @ np.array(plant.contact.normal) > 0
        ddq = pin.aba(plant.pin, plant.pin.createData(), q, dq, tau + J[:3].T @ F)
        expected = np.concatenate([dq, ddq, (np.clip(u, -limits, limits) - e) / lag if lag else []])
        for d in (plant.derivative(y, u), cp.derivative(y, u)):
            np.testing.assert_allclose(d, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
        out = cp.outputs(y, u)
        np.testing.assert_allclose(out[0], p, atol=1e-12)
        np.testing.assert_allclose(out[1], V, atol=1e-10)
        np.testing.assert_allclose(out[4], tau, atol=1e-12)
    assert 5 <= touching <= 35 or name == "panda"


def test_lag_is_the_exact_first_order_response():
    """T ė = sat(u) − e with the command held: e(t) = s + (e0 − s) exp(−t / T), s = sat(u)."""
    spec = lagged(ROOT / "specs" / "serial_6dof.yaml", 0.01)
    from vdcgen.model import Model
    model = Model(spec)
    plant = Plant(model, plant_params_from_spec(spec, {}))
    q0 = np.array(spec.control.redundancy.posture)
    y = plant.rest_state(q0)
    limits = np.array([a.effort_limit for a in ideals(plant)])
    u = np.array([10.0, -500.0, 5.0, 100.0, -1.0, 0.0])
    s = np.clip(u, -limits, limits)
    t = 0.02
    e = plant.rk4(y, u, 1e-4, int(round(t / 1e-4)))[2 * plant.n:]
    np.testing.assert_allclose(e, s + (y[2 * plant.n:] - s) * np.exp(-t / 0.01), rtol=1e-8, atol=1e-9)


def test_a_mixed_machine_is_a_cylinder_and_a_torque_source():
    """The rig with its tilt cylinder replaced by an ideal actuator: the lift's torque from the
    hydraulic laws (numpy), the tilt's the saturated command, both through pinocchio.aba."""
    text = (ROOT / "specs" / "hydraulic_2dof.yaml").read_text()
    start = text.index("  - name: tilt_cylinder")
    end = text.index("\n\n", start)
    text = text[:start] + "  - {name: tilt_motor, joint: tilt, type: ideal, effort_limit: 2.0e+4}" + text[end:]
    text = text[:text.index("\nretune:")]          # its box names the tilt cylinder's gains
    spec = parse_spec(text.replace("force: estimated ", "force: measured "), "mixed.yaml")
    from vdcgen.model import Model
    model = Model(spec)
    plant = Plant(model, plant_params_from_spec(spec, {"contact": {"point": [0.0, -0.6, 0.0]}}))
    cp = CompiledPlant(plant, 2.5e-4, 2)
    assert [c.name for c in cylinders(plant)] == ["lift_cylinder"] and [a.name for a in ideals(plant)] == ["tilt_motor"]
    assert plant.size == 4 + 4
    rng = np.random.default_rng(2)
    y0 = plant.rest_state(np.radians([35.9, -99.8]))
    c = cylinders(plant)[0]
    for _ in range(30):
        y = y0.copy()
        y[:2] += rng.normal(0, 0.03, 2)
        y[2:4] = rng.normal(0, 0.2, 2)
        y[4:] = [rng.uniform(-1, 1), rng.normal(0, 20), rng.uniform(2e6, 18e6), rng.uniform(2e6, 18e6)]
        u = np.array([rng.uniform(-1.2, 1.2), rng.uniform(-4e4, 4e4)])
        q, dq = y[:2], y[2:4]
        jx = lever(c.linkage, q[0])
        dz, f = actuator_derivative(c, y[4:], u[0], piston_position(c.linkage, q[0]), jx * dq[0])
        p, V, J = pin_tool(plant, q, dq)
        F = np.asarray(contact_force(plant.contact, p, V[:3]), float)
        tau = np.array([jx * f, np.clip(u[1], -2e4, 2e4)])
        ddq = pin.aba(plant.pin, plant.pin.createData(), q, dq, tau + J[:3].T @ F)
        expected = np.concatenate([dq, ddq, dz])
        for d in (plant.derivative(y, u), cp.derivative(y, u)):
            np.testing.assert_allclose(d, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
