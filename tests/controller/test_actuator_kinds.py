"""The actuator-kind protocol on the controller's side (vdcgen.controller.actuators): the hydraulic
motor against Pinocchio, and a kind that only this test defines, added without touching vdcgen."""
import sys
import types
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from vdcgen.controller import actuators as kinds
from vdcgen.controller.estimator import contact_force_estimate_function
from vdcgen.controller.layout import initial_state
from vdcgen.controller.step import Controller, diagnostics_ports, ports
from vdcgen.spec.parse import actuators as parse_actuators

from .variants import variant

# a slew drive on the rig's lift joint: 100 cm³/rev through a 1:100 pinion, 30 kN m at the relief
MOTOR = {"name": "lift_motor", "joint": "lift", "type": "hydraulic_motor",
         "hydraulics": {"displacement": 1.6e-5, "ratio": 100.0, "Va0": 1.0e-3, "Vb0": 1.0e-3, "beta": 8.0e8,
                        "p_supply": 19.0e6, "p_return": 1.0e6, "leakage": 1.0e-13,
                        "valve": {"c": 8.9e-7, "spool_frequency": 40.0, "spool_damping": 0.7}},
         "control": {"k_x": 4.6e-7, "k_f": 2.2e-9}}


def _pinocchio_load(pm, data, q, f):
    """(τ, J): Pinocchio's joint efforts holding the rig at rest at q against gravity and the force
    f at {G} on the task axes x, y (τ = g(q) + Jᵀ f), and that J."""
    g = pin.rnea(pm, data, q, np.zeros(2), np.zeros(2))
    pin.computeJointJacobians(pm, data, q)
    pin.updateFramePlacements(pm, data)
    J = pin.getFrameJacobian(pm, data, pm.getFrameId("G"), pin.LOCAL_WORLD_ALIGNED)[:2]
    return g + J.T @ f, J


@pytest.fixture(scope="module")
def motor_rig():
    return variant("hydraulic_2dof", {"actuators.0": MOTOR})


def test_motor_has_the_hydraulic_blocks_and_ports(motor_rig):
    ctl = Controller(motor_rig)
    assert ctl.pressured == ["lift", "tilt"]                       # the motor reads pressures too
    inputs, outputs = ports(motor_rig)
    assert "pa" in inputs and "f_pr" in outputs and "actuator_vpf" in diagnostics_ports(motor_rig)
    for b, size in kinds.KINDS["hydraulic_motor"].STATE_BLOCKS:
        assert ctl.layout[f"lift.{b}"].stop - ctl.layout[f"lift.{b}"].start == size
    x0 = initial_state(motor_rig)
    h = motor_rig.spec.actuator_of("lift").hydraulics
    assert np.allclose(x0[ctl.layout["lift.theta_d"]], [1 / h.beta, h.displacement, h.displacement, h.leakage])


def test_motor_torque_estimate_against_pinocchio(motor_rig):
    """(E-26) with the motor's τ = r D (pa − pb) (E-52): pressures that balance Pinocchio's
    gravity torques plus Jᵀ f give back f."""
    rng = np.random.default_rng(3)
    pm = motor_rig.to_pinocchio()
    data = pm.createData()
    est = contact_force_estimate_function(Controller(motor_rig))
    for _ in range(5):
        q = np.array([rng.uniform(0.0, 1.2), rng.uniform(-2.5, -0.8)])
        f = rng.uniform(-3e3, 3e3, 2)
        tau, J = _pinocchio_load(pm, data, q, f)
        m = motor_rig.spec.actuator_of("lift").hydraulics
        pb = np.array([5e6, 5e6])
        pa = np.empty(2)
        pa[0] = pb[0] + tau[0] / (m.ratio * m.displacement)                          # (E-52)
        c = motor_rig.spec.actuator_of("tilt")
        jt = next(j for j in motor_rig.joints if j.name == "tilt")
        _, Jx = kinds.of(jt).kinematics(c, jt, q[1])
        pa[1] = (tau[1] / float(Jx) + c.hydraulics.Ab * pb[1]) / c.hydraulics.Aa     # (E-11), (E-17)
        got = np.array(est(q, pa, pb)).ravel()
        lam = motor_rig.spec.control.jacobian_damping          # the estimate's damped inverse (E-26)
        want = np.linalg.solve(J @ J.T + lam ** 2 * np.eye(2), J @ J.T @ f)
        assert np.allclose(got, want, rtol=1e-10, atol=1e-10), (got, want)


def test_motor_law_maps_through_the_ratio(motor_rig):
    """The step's f_cr of the motor is τ_r / r (E-11), (E-52), and its command is a finite valve opening."""
    ctl = Controller(motor_rig)
    step = ctl.step_function_at()
    x = initial_state(motor_rig)
    q = np.array([0.5, -1.5])
    args = {"state": x, "chi_d": np.zeros(2), "dchi_d": np.zeros(2), "ddchi_d": np.zeros(2), "f_d": np.zeros(2),
            "q": q, "dq": np.zeros(2), "pa": np.array([9e6, 9e6]), "pb": np.array([5e6, 5e6]),
            "f_contact": np.zeros(2)}
    fk, _ = motor_rig.frame_functions("G")
    args["chi_d"] = np.array(fk(q)[0]).ravel()[:2]
    out = step(**args)
    assert float(out["fault"]) == 0
    r = motor_rig.spec.actuator_of("lift").hydraulics.ratio
    assert float(out["f_cr"][0]) == pytest.approx(float(out["tau_r"][0]) / r, rel=1e-12)
    u = np.array(out["u"]).ravel()
    assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)


# ---------------------------------------------------------------- a kind only this test knows
@dataclass(frozen=True)
class ServoSpec:
    name: str
    joint: str
    gear: float
    current_limit: float
    type: ClassVar[str] = "test_servo"
    pressures: ClassVar[bool] = False


def _servo_module():
    """An electric servo: u is a motor current, τ = gear · k_t · i with k_t = 1 N m/A."""
    m = types.ModuleType("test_servo")
    m.TYPE, m.STATE_BLOCKS, m.CLAMPED, m.BRIDGING, m.GAINS = "test_servo", (), (), (), ()
    m.initial_state = m.gain_defaults = m.adaptation_gains = lambda a: {}
    m.command_limit = lambda a: a.current_limit
    m.command_unit = lambda a, j: "A"
    m.slew = lambda a, Ts: None
    m.slew_floor = lambda a: None
    m.kinematics = lambda a, j, q: (q, 1.0)
    m.reading = lambda a, j, q, dq: (q, dq)
    m.reading_range = lambda a, j: None
    m.rate_default = lambda a, j, spec: 5.0
    m.joint_rate = lambda a, j, q, rate: rate
    m.effort_bound = lambda a, j, Q: np.full(np.shape(Q), a.gear * a.current_limit)
    m.domain = lambda a, j, q_in, x, J, pistons: {}
    m.law = lambda c: kinds.LawOutput(ca.fmin(ca.fmax(c.tau_r / c.j.actuator.gear, -c.j.actuator.current_limit),
                                              c.j.actuator.current_limit))
    return m


def test_a_new_kind_is_its_module_and_its_parser(monkeypatch):
    """A kind added by registering its parser and its controller module only: the step builds, and
    its command is the servo's current τ_r / gear."""
    def parse(n, name, joint):
        return ServoSpec(name, joint.name, n.get("gear").number(positive=True),
                         n.get("current_limit").number(positive=True))
    monkeypatch.setitem(parse_actuators.PARSERS, "test_servo", (("gear", "current_limit"), parse))
    monkeypatch.setitem(kinds.KINDS, "test_servo", _servo_module())
    model = variant("serial_6dof", {"actuators.0": {"name": "a0", "joint": "j1", "type": "test_servo",
                                                    "gear": 100.0, "current_limit": 20.0}})
    assert model.spec.actuator_of("j1").type == "test_servo"
    ctl = Controller(model)
    step = ctl.step_function_at()
    q = np.zeros(model.n_dof)
    fk, _ = model.frame_functions(model.spec.contact.frame)
    out = step(state=initial_state(model), chi_d=ctl_task(model, q), dchi_d=np.zeros(ctl.m), ddchi_d=np.zeros(ctl.m),
               f_d=np.zeros(ctl.m), q=q, dq=np.zeros(model.n_dof), f_contact=np.zeros(ctl.m))
    assert float(out["fault"]) == 0
    u, tau = np.array(out["u"]).ravel(), np.array(out["tau_r"]).ravel()
    assert u[0] == pytest.approx(np.clip(tau[0] / 100.0, -20, 20), rel=1e-9, abs=1e-12)
    assert "A" in __import__("vdcgen.controller.step", fromlist=["port_units"]).port_units(model, "rad", "rad/s", "N m")["u"]


def ctl_task(model, q):
    """χ_d at the pose q: the frame's position and rotation vector (R_d = R, no error) on the task axes."""
    fk, _ = model.frame_functions(model.spec.contact.frame)
    p, R = (np.array(v) for v in fk(q))
    full = np.concatenate([p.ravel(), pin.log3(R)])
    return np.array([full["x y z rx ry rz".split().index(a)] for a in model.spec.contact.axes])


def test_four_bar_cylinder_torque_estimate_against_pinocchio():
    """(E-26) through a four-bar tilt cylinder (E-53): pressures that give Pinocchio's gravity
    torque plus Jᵀ f through the PLANT's lever (its own derivation) give back f."""
    import copy

    from vdcgen.plant import four_bar as plant_four_bar

    from ..plant.test_four_bar import TILT_FOUR_BAR
    model = variant("hydraulic_2dof", {"actuators.1.geometry": copy.deepcopy(TILT_FOUR_BAR)})
    pm = model.to_pinocchio()
    data = pm.createData()
    est = contact_force_estimate_function(Controller(model))
    rng = np.random.default_rng(5)
    jt = next(j for j in model.joints if j.name == "tilt")
    mounts = plant_four_bar.mounts_from_four_bar(model.spec.actuator_of("tilt").geometry, jt.axis)
    for _ in range(5):
        q = np.array([rng.uniform(0.0, 1.2), rng.uniform(-2.6, -0.7)])
        f = rng.uniform(-3e3, 3e3, 2)
        tau, J = _pinocchio_load(pm, data, q, f)
        pb = np.array([5e6, 5e6])
        pa = np.empty(2)
        for k, (name, lever) in enumerate((("lift", None), ("tilt", float(plant_four_bar.lever(mounts, q[1]))))):
            c = model.spec.actuator_of(name)
            if lever is None:
                j = next(j for j in model.joints if j.name == name)
                lever = float(kinds.of(j).kinematics(c, j, q[0])[1])
            pa[k] = (tau[k] / lever + c.hydraulics.Ab * pb[k]) / c.hydraulics.Aa
        got = np.array(est(q, pa, pb)).ravel()
        lam = model.spec.control.jacobian_damping              # the estimate's damped inverse (E-26)
        want = np.linalg.solve(J @ J.T + lam ** 2 * np.eye(2), J @ J.T @ f)
        assert np.allclose(got, want, rtol=1e-10, atol=1e-10), (got, want)


def _servo_plant_module():
    """The servo on the plant's side: τ = gear · i, i the command saturated at its limit; no state."""
    from vdcgen.mathops import ops

    @dataclass(frozen=True)
    class ServoParams:
        name: str
        joint: str
        gear: float
        current_limit: float
        type: ClassVar[str] = "test_servo"

    m = types.ModuleType("test_servo_plant")
    m.TYPE, m.NOUN, m.SECTION, m.GROUPS, m.SCALES = "test_servo", "servo", None, (), ()
    m.PRESSURES, m.PISTON, m.EFFORT = None, False, ("τ", "N m")
    m.params = lambda a, joint, sensors, layers, scale: ServoParams(a.name, a.joint, a.gear, a.current_limit)
    m.state = lambda p: ()
    m.stop_gains = lambda p, stops, inertia, q: ()

    def torque(p, u):
        return p.gear * ops(u).clip(u, -p.current_limit, p.current_limit)
    m.rates = lambda p, gains, z, u, q, dq: ((), torque(p, u))
    m.project = lambda p, z: tuple(z)
    m.effort = lambda p, z, u: torque(p, u)
    m.rest = lambda p, tau, q, pressures=None: ()
    m.sensed = lambda p, pistons: None
    m.sensed_step = lambda p, sensors, pistons: sensors.joint_resolution
    m.energy = lambda p, gains, z, q: (0.0, 0.0)
    m.effort_limit = lambda p: p.gear * p.current_limit
    m.linear = lambda p, leakage: p
    return m


def test_a_new_kind_runs_in_the_closed_loop(monkeypatch, tmp_path):
    """The same kind, with its plant module registered too, in the closed loop (the emitted C step,
    the compiled plant): the arm tracks its 6-D free-space path with a servo on its first joint."""
    import yaml

    from vdcgen.plant import actuators as plant_kinds
    from vdcgen.sim.loop import run
    from vdcgen.sim.scenario import load_scenario

    from ..conftest import SPECS

    def parse(n, name, joint):
        return ServoSpec(name, joint.name, n.get("gear").number(positive=True),
                         n.get("current_limit").number(positive=True))
    monkeypatch.setitem(parse_actuators.PARSERS, "test_servo", (("gear", "current_limit"), parse))
    monkeypatch.setitem(kinds.KINDS, "test_servo", _servo_module())
    monkeypatch.setitem(plant_kinds.KINDS, "test_servo", _servo_plant_module())
    data = yaml.safe_load((SPECS / "serial_6dof.yaml").read_text())
    data["name"] = "servo_6dof"
    data["actuators"][0] = {"name": "a0", "joint": "j1", "type": "test_servo", "gear": 100.0, "current_limit": 20.0}
    spec = tmp_path / "servo_6dof.yaml"
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    sc = load_scenario("free-space-6d", SPECS / "serial_6dof.yaml")
    rec, info = run(spec, sc, tmp_path / "gen", lambda *_: None)
    assert info["finite"] and not np.any(rec["fault"])
    assert info["actuators"][0] == "a0" and info["effort_limits"][0] == 2000.0
    err = np.linalg.norm(rec["p"] - rec["chi_d"][:, :3], axis=1)
    assert np.max(err) < 5e-3, np.max(err)
