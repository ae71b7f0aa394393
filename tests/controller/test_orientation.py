"""The orientation law of the step (E-35) against Pinocchio as the oracle: exp and log on SO(3)
(pinocchio.exp3, log3), and the task coordinates and rates of a 6-D step from pinocchio's frame
placement and Jacobian."""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from vdcgen.controller.orientation import log_rotation, rotation_from_vector, task_coordinates
from vdcgen.controller.step import Controller, initial_state

from .variants import variant


def _random_rotation_vectors(rng, n, th_max):
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return axes * rng.uniform(0.0, th_max, size=(n, 1))


def test_exp_and_log_equal_pinocchio_up_to_near_pi():
    rng = np.random.default_rng(3)
    phi = ca.SX.sym("phi", 3)
    R = ca.SX.sym("R", 3, 3)
    exp_f = ca.Function("exp", [phi], [rotation_from_vector(phi)])
    log_f = ca.Function("log", [R], [log_rotation(R)[0]])
    for v in list(_random_rotation_vectors(rng, 300, 2.9)) + [np.zeros(3), np.array([1e-9, 0, 0])]:
        np.testing.assert_allclose(np.array(exp_f(v)), pin.exp3(v), atol=1e-13)
        np.testing.assert_allclose(np.array(log_f(pin.exp3(v))).ravel(), pin.log3(pin.exp3(v)), atol=1e-9)


def test_task_coordinates_give_the_log_error_of_pinocchio():
    """χ_d − χ on the rotational axes is log(R_d Rᵀ), R_d = exp(φ_d×); the linear axes are p."""
    rng = np.random.default_rng(4)
    axes = ["x", "y", "z", "rx", "ry", "rz"]
    chi_d, p, R = ca.SX.sym("chi_d", 6), ca.SX.sym("p", 3), ca.SX.sym("R", 3, 3)
    f = ca.Function("tc", [chi_d, p, R], [task_coordinates(axes, chi_d, p, R)[0]])
    for _ in range(200):
        phi_d, phi = _random_rotation_vectors(rng, 2, 3.0)
        Rm = pin.exp3(phi)
        if np.linalg.norm(pin.log3(pin.exp3(phi_d) @ Rm.T)) > 2.8:
            continue
        pos, cd = rng.normal(size=3), np.concatenate([rng.normal(size=3), phi_d])
        chi = np.array(f(cd, pos, Rm)).ravel()
        np.testing.assert_allclose(chi[:3], pos, atol=1e-14)
        np.testing.assert_allclose(cd[3:] - chi[3:], pin.log3(pin.exp3(phi_d) @ Rm.T), atol=1e-9)


@pytest.mark.parametrize("name", ["serial_6dof", "panda"])
def test_the_step_measures_pose_and_maps_wrenches_as_pinocchio(name):
    """The step's χ, χ̇ at random joint positions against pinocchio's placement and LOCAL_WORLD_ALIGNED
    Jacobian of the contact frame."""
    model = variant(name, {})
    pm = model.to_pinocchio()
    fid = pm.getFrameId(model.spec.contact.frame)
    step = Controller(model).step_function()
    rng = np.random.default_rng(5)
    lo = np.array([j.lower for j in model.joints])
    hi = np.array([j.upper for j in model.joints])
    for _ in range(5):
        q = lo + (hi - lo) * rng.uniform(0.3, 0.7, size=len(lo))
        dq = rng.normal(scale=0.05, size=len(lo))
        d = pm.createData()
        pin.forwardKinematics(pm, d, q)
        pin.updateFramePlacements(pm, d)
        pose = d.oMf[fid]
        J = pin.computeFrameJacobian(pm, d, q, fid, pin.LOCAL_WORLD_ALIGNED)
        turn = rng.normal(scale=0.02, size=3)
        chi_d = np.concatenate([pose.translation + rng.normal(scale=1e-3, size=3),
                                pin.log3(pin.exp3(turn) @ pose.rotation)])
        args = {step.name_in(i): np.zeros(step.nnz_in(i)) for i in range(step.n_in())}
        args.update(state=initial_state(model), chi_d=chi_d, q=q, dq=dq)
        out = step(**args)
        assert int(out["fault"]) == 0
        chi = np.array(out["chi"]).ravel()
        np.testing.assert_allclose(chi[:3], pose.translation, atol=1e-12)
        np.testing.assert_allclose(chi_d[3:] - chi[3:], pin.log3(pin.exp3(chi_d[3:]) @ pose.rotation.T), atol=1e-9)
        np.testing.assert_allclose(np.array(out["dchi"]).ravel(), J @ dq, atol=1e-12)
