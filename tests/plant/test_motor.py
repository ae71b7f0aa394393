"""The hydraulic motor of the plant (vdcgen.plant.actuators.hydraulic_motor, (E-54)) against oracles
that are not its code:

- its chambers: the flow work into the oil, pa Qa + pb Qb, is the shaft's hydraulic power
  D (pa − pb) ẋ plus the rate of the stored energy plus the leakage's loss (the stored energy of
  linear compressibility, written here, its rate by central differences);
- its torque: τ = −dW/dθ of the closed chambers (the oil displaced by the turning shaft), by
  central differences, and τ θ̇ = (τ_m − F) ẋ (virtual work through the gear);
- its hydraulic spring: a closed motor on an inertia oscillates at sqrt(k/I),
  k = r² β D² (1/Va0 + 1/Vb0), by solve_ivp and zero crossings;
- the machine with a motor (a copy of hydraulic_2dof, the lift a slew drive): `pinocchio.aba`
  of the motor's and the cylinder's torques and the contact, the Python and the compiled plant
  alike and equal to each other at random states, at and past the stops; its power balance
  with closed valves; its rest state; its overrides, layout and sensors.
"""
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from vdcgen.errors import SpecError
from vdcgen.model import Model
from vdcgen.plant import CompiledPlant, Plant, contact_force, friction_force, plant_params_from_spec
from vdcgen.plant.actuators import KINDS, hydraulic_motor as motor
from vdcgen.plant.hydraulic_actuator import HoldingError, actuator_derivative
from vdcgen.plant.linkage import lever, piston_position
from vdcgen.plant.valve import flows

from .helpers import RIG_START, motor_spec, random_states

START = RIG_START
H, SUBSTEPS = 2.5e-4, 4


def params(overrides=None):
    return plant_params_from_spec(motor_spec(), overrides or {})


def lift(overrides=None):
    return params(overrides).actuator("lift_motor")


def test_the_motor_is_its_spec():
    m = lift()
    assert m.type == "hydraulic_motor" and KINDS[m.type] is motor
    assert m.ratio == 100.0 and m.chambers.Aa == m.chambers.Ab == 1e-5 and m.chambers.stroke is None
    assert (m.chambers.Va0, m.chambers.Vb0, m.chambers.beta) == (1e-3, 1e-3, 8e8)
    stall = 1e-5 * 18e6                                    # D (pS − pR) = 180 N m at the shaft
    assert m.friction.coulomb == pytest.approx(0.02 * stall) and m.friction.static == pytest.approx(0.03 * stall)
    assert m.encoder_step == plant_params_from_spec(motor_spec()).sensors.joint_resolution


def test_flow_work_is_the_shaft_power_plus_the_stored_energys_rate_plus_the_leakage_loss():
    """pa Qa + pb Qb = D (pa − pb) ẋ + dW/dt + (pa − pb) QL, W = Σ V0 p²/(2β), ∂W/∂p by central
    differences; Qa, Qb of the valve (E-14) into A and B; over open and closed spools, both
    directions of turning, leakage on."""
    m = lift({"motors": {"lift_motor": {"hydraulics": {"leakage": 3e-12}}}})
    c, rng = m.chambers, np.random.default_rng(0)
    W = lambda pa, pb: (c.Va0 * pa ** 2 + c.Vb0 * pb ** 2) / (2 * c.beta)      # noqa: E731
    for i in range(200):
        s = 0.0 if i % 4 == 0 else rng.uniform(-1, 1)
        pa, pb = rng.uniform(2e6, 18e6, 2)
        q, dq = rng.uniform(-1, 1), rng.normal(0, 0.5)
        (_, _, dpa, dpb), tau = motor.rates(m, (), (s, 0.0, pa, pb), s, q, dq)
        qa, qb = flows(m.valve, s, pa, pb, c.p_supply, c.p_return)
        xdot, ql = m.ratio * dq, c.leakage * (pa - pb)
        h = 1e5                                       # W is quadratic: the difference is exact but for rounding
        dW = (W(pa + h, pb) - W(pa - h, pb)) / (2 * h) * dpa + (W(pa, pb + h) - W(pa, pb - h)) / (2 * h) * dpb
        shaft = 1e-5 * (pa - pb) * xdot
        assert pa * qa + pb * qb == pytest.approx(shaft + dW + (pa - pb) * ql, rel=1e-9, abs=1e-6 * abs(shaft) + 1e-6)
        # virtual work through the gear: τ θ̇ = (τ_m − F(ẋ)) ẋ
        assert tau * dq == pytest.approx((1e-5 * (pa - pb) - friction_force(m.friction, xdot)) * xdot, rel=1e-12)


def test_torque_is_minus_the_gradient_of_the_closed_chambers_energy():
    """Valve closed, no leakage: turning the joint by dθ displaces D r dθ from A to B, so
    pa(θ) = pa0 − β D r (θ − θ0)/Va0, pb(θ) = pb0 + β D r (θ − θ0)/Vb0; τ = −dW/dθ (no friction)."""
    m = lift({"motors": {"lift_motor": {"hydraulics": {"leakage": 0.0},
                                        "friction": {"coulomb": 0, "static": 0, "viscous": 0}}}})
    c, r, D = m.chambers, m.ratio, 1e-5
    for pa0, pb0, th0 in [(12e6, 3e6, 0.3), (4e6, 15e6, -0.7), (9e6, 9e6, 0.0)]:
        def W(th):
            pa, pb = pa0 - c.beta * D * r * (th - th0) / c.Va0, pb0 + c.beta * D * r * (th - th0) / c.Vb0
            return (c.Va0 * pa ** 2 + c.Vb0 * pb ** 2) / (2 * c.beta)
        h = 1e-7
        _, tau = motor.rates(m, (), (0.0, 0.0, pa0, pb0), 0.0, th0, 0.0)
        assert tau == pytest.approx(-(W(th0 + h) - W(th0 - h)) / (2 * h), rel=1e-6)
        assert motor.energy(m, (), (0.0, 0.0, pa0, pb0), th0)[0] == pytest.approx(W(th0), rel=1e-12)


def test_a_closed_motor_on_an_inertia_is_its_hydraulic_spring():
    m = lift({"motors": {"lift_motor": {"hydraulics": {"leakage": 0.0},
                                        "friction": {"coulomb": 0, "static": 0, "viscous": 0}}}})
    c, I, tau_load = m.chambers, 4000.0, 8000.0
    z0 = motor.rest(m, tau_load, 0.0)

    def rhs(t, y):
        r, tau = motor.rates(m, (), tuple(y[:4]), 0.0, y[4], y[5])
        return [*r, y[5], (tau - tau_load) / I]
    sol = solve_ivp(rhs, (0, 2.0), [*z0, 0.0, 0.01], method="DOP853", rtol=1e-11, atol=[1e-9, 1e-9, 1e-2, 1e-2, 1e-12, 1e-12],
                    dense_output=True)
    t = np.linspace(0, 2.0, 200001)
    v = sol.sol(t)[5]
    ups = t[1:][(v[:-1] < 0) & (v[1:] >= 0)]
    k = m.ratio ** 2 * c.beta * 1e-10 * (1 / c.Va0 + 1 / c.Vb0)
    assert len(ups) >= 3
    assert 2 * np.pi / np.mean(np.diff(ups)) == pytest.approx(np.sqrt(k / I), rel=1e-4)
    kinetic = 0.5 * I * sol.y[5] ** 2 + tau_load * sol.y[4]
    stored = np.array([motor.energy(m, (), tuple(y[:4]), y[4])[0] for y in sol.y.T])
    e = kinetic + stored
    assert np.max(np.abs(e - e[0])) < 1e-7 * 0.5 * I * 0.01 ** 2 * 1e3


# ------------------------------------------------------------------ the machine with a motor
@pytest.fixture(scope="module")
def machine():
    spec = motor_spec()
    plant = Plant(Model(spec), plant_params_from_spec(spec, {"contact": {"point": [0.0, -0.6, 0.0]}}))
    return plant, CompiledPlant(plant, H, SUBSTEPS)


def motor_law(m, z, u, q, dq):
    """(E-54) written out: the spool (E-15) and flows (E-14) of the valve, constant volumes."""
    from vdcgen.plant.valve import spool_derivative
    c = m.chambers
    s, sv, pa, pb = z
    pa, pb = np.clip([pa, pb], c.p_min, c.p_max)
    ds, dsv = spool_derivative(m.valve, s, sv, u)
    qa, qb = flows(m.valve, s, pa, pb, c.p_supply, c.p_return)
    xdot, ql = m.ratio * dq, c.leakage * (pa - pb)
    dpa, dpb = c.beta * (qa - 1e-5 * xdot - ql) / c.Va0, c.beta * (qb + 1e-5 * xdot + ql) / c.Vb0
    dpa = 0.0 if (pa >= c.p_max and dpa > 0) or (pa <= c.p_min and dpa < 0) else dpa
    dpb = 0.0 if (pb >= c.p_max and dpb > 0) or (pb <= c.p_min and dpb < 0) else dpb
    return np.array([ds, dsv, dpa, dpb]), m.ratio * (1e-5 * (pa - pb) - friction_force(m.friction, xdot))


def test_layout_names_and_pressures(machine):
    plant, _ = machine
    lay = plant.layout
    assert lay.size == 12 and [p.actuator for p in lay.hydraulic] == ["lift_motor", "tilt_cylinder"]
    assert lay.pressure_indices(0) == [6, 10] and lay.pressure_indices(1) == [7, 11]
    assert lay.names(["lift", "tilt"])[4:8] == ["spool[lift_motor]", "spool_velocity[lift_motor]", "pa[lift_motor]",
                                                 "pb[lift_motor]"]


def test_derivative_is_aba_of_the_motor_cylinder_and_contact(machine):
    plant, cp = machine
    m, c = plant.drives[0].params, plant.drives[1].params
    data, touching = plant.pin.createData(), 0
    for y, u in random_states(plant, 80):
        q, dq = y[:2], y[2:4]
        dz_m, tau_m = motor_law(m, y[4:8], u[0], q[0], dq[0])
        jx = lever(c.linkage, q[1])
        dz_c, f = actuator_derivative(c, y[8:12], u[1], piston_position(c.linkage, q[1]), jx * dq[1])
        pin.forwardKinematics(plant.pin, data, q)
        pin.updateFramePlacements(plant.pin, data)
        J = pin.computeFrameJacobian(plant.pin, data, q, plant.fid, pin.LOCAL_WORLD_ALIGNED)
        F = np.asarray(contact_force(plant.contact, data.oMf[plant.fid].translation, (J @ dq)[:3]), float)
        touching += F[1] > 0
        tau = np.array([tau_m, jx * f])
        for j, (lo, hi, k, d) in plant.joint_stops.items():       # (E-37), outside the limits only
            assert lo < q[j] < hi
        ddq = pin.aba(plant.pin, data, q, dq, tau + J[:3].T @ F)
        expected = np.concatenate([dq, ddq, dz_m, dz_c])
        py, cc = plant.derivative(y, u), cp.derivative(y, u)
        scale = np.abs(expected).max()
        np.testing.assert_allclose(py, expected, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(cc, expected, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(cc, py, rtol=1e-10, atol=1e-10 * scale)
        eff = cp.outputs(y, u)[4]
        np.testing.assert_allclose(eff, [1e-5 * (y[6] - y[7]), c.chambers.Aa * y[10] - c.chambers.Ab * y[11]],
                                   rtol=1e-12)                      # τ_m (E-54), f_p (E-17)
    assert touching > 5


def test_python_and_compiled_samples_agree_and_project(machine):
    plant, cp = machine
    for y, u in random_states(plant, 10, seed=3):
        a, b = plant.rk4(y, u, H, SUBSTEPS), cp.sample(y, u)
        scale = np.r_[np.ones(4), np.tile([1.0, 100.0, 1e7, 1e7], 2)]
        assert np.max(np.abs(a - b) / scale) < 1e-9
        for k in (0, 4):
            s, sv, pa, pb = b[4 + k:8 + k]
            c = plant.drives[k // 4].params.chambers
            assert -1.0 <= s <= 1.0 and c.p_min <= pa <= c.p_max and c.p_min <= pb <= c.p_max


def test_power_balance_with_closed_valves():
    """Valves closed, no leakage, no contact: dE/dt (E from Pinocchio, the motor's and the
    cylinder's chambers, by central differences) = −Σ ẋ F(ẋ), the friction of both."""
    spec = motor_spec()
    ov = {"hydraulics": {"leakage": 0.0}, "motors": {"lift_motor": {"hydraulics": {"leakage": 0.0}}}}
    plant = Plant(Model(spec), plant_params_from_spec(spec, ov))
    m, c = plant.drives[0].params, plant.drives[1].params
    rng = np.random.default_rng(4)
    scale = np.r_[1e-6 * np.ones(4), np.tile([1e-6, 1e-6, 10.0, 10.0], 2)]
    for _ in range(20):
        y = plant.rest_state(START + rng.normal(0, 0.01, 2))
        y[2:4] = rng.normal(0, 0.1, 2)
        y[6::4], y[7::4] = rng.uniform(2e6, 18e6, 2), rng.uniform(2e6, 18e6, 2)
        energy = lambda x: plant.energy(x)["total"]                          # noqa: E731
        grad = np.array([(energy(y + e * s) - energy(y - e * s)) / (2 * s) for e, s in zip(np.eye(12), scale)])
        rate = grad @ plant.derivative(y, np.zeros(2))
        xm, xc = m.ratio * y[2], lever(c.linkage, y[1]) * y[3]
        expected = -xm * friction_force(m.friction, xm) - xc * friction_force(c.friction, xc)
        assert rate == pytest.approx(expected, rel=1e-5, abs=1e-3)


def test_rest_state_holds_and_an_unholdable_load_names_the_motor():
    spec = motor_spec()
    plant = Plant(Model(spec), plant_params_from_spec(spec, {"hydraulics": {"leakage": 0.0},
                                                             "motors": {"lift_motor": {"hydraulics": {"leakage": 0.0}}}}))
    y = plant.rest_state(START)
    d = plant.derivative(y, np.zeros(2))
    assert np.max(np.abs(d[2:4])) < 1e-9 and np.all(d[4:] == 0.0)
    assert 1e-5 * 100 * (y[6] - y[7]) == pytest.approx(plant.gravity(START)[0], rel=1e-12)
    with pytest.raises(HoldingError) as err:
        plant.rest_state(START, np.array([3e4, 0.0]))                 # 30 kN m: 30 MPa across the motor
    assert err.value.actuator == "lift_motor"


def test_motor_overrides_and_scale():
    base = lift()
    m = lift({"motors": {"lift_motor": {"hydraulics": {"displacement": 2e-5, "Va0": 2e-3},
                                        "friction": {"coulomb": 1.0}, "valve": {"c": 1e-6}}},
              "friction": {"coulomb": 999.0}})                      # the cylinders' group: not the motor's
    assert m.chambers.Aa == m.chambers.Ab == 2e-5 and m.chambers.Va0 == 2e-3 and m.friction.coulomb == 1.0
    assert m.valve.cp1 == m.valve.cn2 == 1e-6
    assert params({"friction": {"coulomb": 999.0}}).actuator("tilt_cylinder").friction.coulomb == 999.0
    s = lift({"scale": {"friction": 2.0, "beta": 0.5, "valve": 0.8}})
    assert s.friction.coulomb == pytest.approx(2 * base.friction.coulomb)
    assert s.chambers.beta == pytest.approx(4e8) and s.valve.cp2 == pytest.approx(0.8 * base.valve.cp2)
    for ov, path in [({"motors": {"nope": {}}}, "motors.nope"),
                     ({"motors": {"lift_motor": {"hydraulics": {"stroke": 1.0}}}}, "motors.lift_motor.hydraulics.stroke"),
                     ({"motors": {"lift_motor": {"hydraulics": {"displacement": 0}}}},
                      "motors.lift_motor.hydraulics.displacement"),
                     ({"cylinders": {"lift_motor": {}}}, "cylinders.lift_motor")]:
        with pytest.raises(SpecError) as err:
            params(ov)
        assert err.value.path == path


def test_sensors_read_both_hydraulic_actuators_and_the_motors_encoder():
    """The loop's sensors (vdcgen.sim.loop): pa, pb of the motor and the cylinder in joint order;
    with piston sensors the cylinder's joint reads x, the motor's its angle."""
    from vdcgen.plant.sensors import SensorParams
    from vdcgen.sim.loop import _sensors
    spec = motor_spec()
    plant = Plant(Model(spec), plant_params_from_spec(spec))
    y = plant.rest_state(START)
    y[2:4] = [0.03, -0.05]
    sensors = SensorParams(pressure_noise=0.0)
    for mode in ("angles", "pistons"):
        model = SimpleNamespace(spec=SimpleNamespace(control=SimpleNamespace(joint_sensors=mode),
                                                     sample_time=spec.sample_time))
        reader, positions, _ = _sensors(model, plant, sensors, np.random.default_rng(0), 3)
        q_m, dq_m, pa_m, pb_m = np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)
        reader(y, q_m, dq_m, pa_m, pb_m)(1)
        np.testing.assert_array_equal(pa_m, y[[6, 10]])
        np.testing.assert_array_equal(pb_m, y[[7, 11]])
        step = plant.drives[0].params.encoder_step
        assert q_m[0] == pytest.approx(y[0], abs=step / 2) and dq_m[0] == y[2]
        c = plant.drives[1].params
        if mode == "pistons":
            x = float(piston_position(c.linkage, y[1]))
            assert q_m[1] == pytest.approx(x, abs=sensors.piston_resolution / 2)
            assert dq_m[1] == pytest.approx(float(lever(c.linkage, y[1])) * y[3])
        else:
            assert q_m[1] == pytest.approx(y[1], abs=c.encoder_step / 2) and dq_m[1] == y[3]
