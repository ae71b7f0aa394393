"""J̇ w of the step's analytic q̈_r (E-24), from the forward recursion (E-7) carried to {G}, against
Pinocchio's frame Jacobian time variation, with w ≠ q̇. Random non-planar chains with prismatic
joints (linear axes: there J̇ w is the Hessian of the position, symmetric in q̇ and w), and the
6-DOF arm, whose rotational axes tell the frame's motion q̇ from the rates w it is applied to."""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from bench.chains import chain_model
from vdcgen.controller.step import Controller
from vdcgen.model import Model
from vdcgen.resources import SPECS_DIR
from vdcgen.spec import load_spec


def _models():
    yield "chain6", chain_model(6, seed=3)
    yield "serial_6dof", Model(load_spec(SPECS_DIR / "serial_6dof.yaml"))


@pytest.mark.parametrize("name,model", list(_models()), ids=lambda v: v if isinstance(v, str) else "")
def test_jacobian_rate_times_equals_pinocchio(name, model):
    ctl = Controller(model)
    n = model.n_dof
    q, dq, w = (ca.MX.sym(k, n) for k in ("q", "dq", "w"))
    _, R_G = ctl.fk(q)
    f = ca.Function("Jdot_w", [q, dq, w], [ctl.jacobian_rate_times(q, dq, w, R_G)])
    pm = model.to_pinocchio()
    data = pm.createData()
    fid = pm.getFrameId(model.spec.contact.frame)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(50):
        qv = rng.uniform(-1.0, 1.0, n)
        dqv, wv = rng.normal(size=(2, n))
        pin.computeJointJacobiansTimeVariation(pm, data, qv, dqv)
        pin.updateFramePlacements(pm, data)
        dJ = pin.getFrameJacobianTimeVariation(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)[ctl.axes]
        ref = dJ @ wv
        got = np.array(f(qv, dqv, wv)).ravel()
        worst = max(worst, np.max(np.abs(got - ref)) / max(1.0, np.max(np.abs(ref))))
    assert worst < 1e-11, f"{name}: J̇ w differs from Pinocchio's by {worst:.2e} (relative)"
