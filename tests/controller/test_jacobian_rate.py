"""J̇ w of the step's analytic q̈_r (E-24), from the forward recursion (E-7) carried to {G} (E-39),
and the geometric Jacobian, against Pinocchio's frame Jacobian and its time variation, with w ≠ q̇.

The machines mix revolute and prismatic joints (one first), branch, put the contact frame on a
middle body with a rotated pose, and have 6 task axes: the rotational rows tell the frame's motion
q̇ from the rates w (on linear axes J̇ w is the Hessian of the position, symmetric in q̇ and w),
and a rotated {G} tells R from Rᵀ. Also the 6-DOF arm."""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from bench.chains import chain_spec_data
from vdcgen.controller.step import Controller
from vdcgen.model import Model
from vdcgen.resources import SPECS_DIR
from vdcgen.spec import load_spec, parse_spec
from vdcgen.spec.writer import spec_text

SIX_AXES = ["x", "y", "z", "rx", "ry", "rz"]


def _machine(seed, types, parents, frame_body, rpy):
    """A random chain_spec_data machine with these joint types and parents (a tree), and the
    contact frame on `frame_body` at a rotated pose."""
    d = chain_spec_data(len(types), seed)
    for j, t, parent in zip(d["joints"], types, parents):
        j["type"], j["parent"] = t, parent
        j["limits"] = {"lower": -0.2, "upper": 0.2} if t == "prismatic" else {"lower": -3.1, "upper": 3.1}
    d["frames"] = [{"name": "tool", "body": frame_body, "origin": {"xyz": [0.03, -0.05, 0.08], "rpy": rpy}}]
    d["contact"]["axes"] = SIX_AXES
    d["impedance"] = {"D_d": [400.0] * 6, "K_d": [4000.0] * 6, "gains": "condition_1"}
    return Model(parse_spec(spec_text(d), f"<machine {seed}>"))


def _models():
    P, R = "prismatic", "revolute"
    yield "serial, frame on a middle body", _machine(2, [R, P, R, P, R], ["base", "link1", "link2", "link3", "link4"],
                                                     "link3", [0.4, -1.1, 2.0])
    yield "branching, prismatic first", _machine(3, [P, R, R, P, R], ["base", "link1", "link1", "link3", "link2"],
                                                 "link4", [0.7, 0.3, -1.0])
    yield "serial_6dof", Model(load_spec(SPECS_DIR / "serial_6dof.yaml"))


@pytest.mark.parametrize("name,model", list(_models()), ids=lambda v: v if isinstance(v, str) else "")
def test_jacobian_and_its_rate_equal_pinocchio(name, model):
    ctl = Controller(model)
    n = model.n_dof
    q, dq, w = (ca.MX.sym(k, n) for k in ("q", "dq", "w"))
    _, R_G = ctl.fk(q)
    V, _ = ctl.measured_motion(q, dq)
    f = ca.Function("Jdot_w", [q, dq, w], [ctl.jacobian_rate_times(q, dq, w, R_G, V)])
    pm = model.to_pinocchio()
    data = pm.createData()
    fid = pm.getFrameId(model.spec.contact.frame)
    rng = np.random.default_rng(5)
    worst_J, worst_rate = 0.0, 0.0
    for _ in range(50):
        qv = rng.uniform(-0.2, 0.2, n)
        dqv, wv = rng.normal(size=(2, n))
        pin.computeJointJacobiansTimeVariation(pm, data, qv, dqv)
        pin.updateFramePlacements(pm, data)
        dJ = pin.getFrameJacobianTimeVariation(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)[ctl.axes]
        J = pin.getFrameJacobian(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)
        ref = dJ @ wv
        got = np.array(f(qv, dqv, wv)).ravel()
        worst_rate = max(worst_rate, np.max(np.abs(got - ref)) / max(1.0, np.max(np.abs(ref))))
        worst_J = max(worst_J, np.max(np.abs(model.jacobian(model.spec.contact.frame, qv) - J)))
    assert worst_J < 1e-12, f"{name}: J differs from Pinocchio's by {worst_J:.2e}"
    assert worst_rate < 1e-11, f"{name}: J̇ w differs from Pinocchio's by {worst_rate:.2e} (relative)"
