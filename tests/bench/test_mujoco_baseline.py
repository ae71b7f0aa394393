"""bench/mujoco_baseline.py's MJCF is the arm of `Model.to_pinocchio()` (its timing is a benchmark,
not a test): MuJoCo's inverse dynamics and mass matrix against pinocchio.rnea and pinocchio.crba on
both arms it times and on a random chain with a prismatic joint and unaligned axes; and the check
refuses an arm that differs. Skipped without mujoco (the `bench` extra)."""
import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import vdcgen                                        # noqa: E402
from bench import mujoco_baseline as B               # noqa: E402
from bench.chains import chain_model                 # noqa: E402
from vdcgen.resources import SPECS_DIR               # noqa: E402


def _arm(pm, integrator="Euler"):
    return mujoco.MjModel.from_xml_string(B.mjcf(pm, 1e-3, integrator))


@pytest.mark.parametrize("name", [s for s, _ in B.CASES])
def test_the_mjcf_is_the_spec_arm(name):
    pm = vdcgen.load(SPECS_DIR / f"{name}.yaml").to_pinocchio()
    m = _arm(pm)
    errs = B.same_arm(pm, m)
    assert max(errs.values()) < 1e-13
    assert m.ngeom == 0 and not m.jnt_limited.any() and not m.dof_damping.any() and not m.dof_armature.any()
    assert np.allclose(m.opt.gravity, [0, 0, -9.81]) and m.opt.timestep == 1e-3


def test_a_chain_with_a_prismatic_joint():
    pm = chain_model(8).to_pinocchio()
    m = _arm(pm, "RK4")
    assert set(m.jnt_type) == {int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)}
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert max(B.same_arm(pm, m).values()) < 1e-13


def test_principal_axes_are_a_rotation_of_the_inertia():
    I = np.array([[0.70337, -0.000139, 0.006772], [-0.000139, 0.70661, 0.019169], [0.006772, 0.019169, 0.009117]])
    moments, R = B.principal(I)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert np.abs(R @ np.diag(moments) @ R.T - I).max() < 1e-15


def test_a_different_arm_is_refused():
    pm = vdcgen.load(SPECS_DIR / "serial_6dof.yaml").to_pinocchio()
    m = _arm(pm)
    other = pm.copy()
    I = other.inertias[3]
    other.inertias[3] = type(I)(I.mass * (1 + 1e-6), I.lever, I.inertia)
    with pytest.raises(RuntimeError, match="not the same arm"):
        B.same_arm(other, m)
