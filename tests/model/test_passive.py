"""Passive joints below {G} (vdcgen.model.passive): the controller's model lumps each passive subtree
at its pivot, which at the subtree's hanging rest is the load the whole machine puts on the active
joints (Pinocchio on the whole machine); and the spec's rules on unactuated joints."""
import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize

from vdcgen.errors import SpecError
from vdcgen.model import Model
from vdcgen.model.passive import controlled_spec, passive_joints
from vdcgen.spec import load_spec

from ..conftest import SPECS
from ..controller.variants import variant

CRANE = SPECS / "timber_crane_4dof.yaml"


def test_the_controller_sees_no_passive_joint():
    spec = load_spec(CRANE)
    assert [j.name for j in passive_joints(spec)] == ["swing_x", "swing_y"]
    model, whole = Model(spec), Model(spec, whole=True)
    assert model.joint_names == ["slew", "lift", "jib", "telescope"]
    assert whole.joint_names == model.joint_names + ["swing_x", "swing_y"]
    assert sum(o.mass for o in model.objects) == pytest.approx(sum(b.mass for b in spec.bodies))
    assert not passive_joints(controlled_spec(spec))
    assert "grapple_tip" not in {f.name for f in model.spec.frames}


def test_lumped_load_is_the_hanging_subtree_against_pinocchio():
    """At poses of the active joints, with the grapple hanging at rest (its gravity torques 0, found
    by scipy on Pinocchio's whole machine), the whole machine's gravity torques on the active joints
    are the controller's model's (its own recursion), ≤ 1e-10 relative."""
    spec = load_spec(CRANE)
    model, whole = Model(spec), Model(spec, whole=True)
    pm = whole.to_pinocchio()
    data = pm.createData()
    rng = np.random.default_rng(0)
    for _ in range(5):
        qa = np.array([rng.uniform(-3, 3), rng.uniform(-0.3, 1.2), rng.uniform(-2.3, -0.2), rng.uniform(0, 1.8)])

        def passive_torque(qp):
            return pin.rnea(pm, data, np.concatenate([qa, qp]), np.zeros(6), np.zeros(6))[4:]
        sol = scipy.optimize.least_squares(passive_torque, np.zeros(2), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        assert np.max(np.abs(sol.fun)) < 1e-9
        # hanging, not balanced upside down: the grapple's COM below the pivot
        tau_whole = pin.rnea(pm, data, np.concatenate([qa, sol.x]), np.zeros(6), np.zeros(6))[:4]
        tau = model.inverse_dynamics(qa, np.zeros(4), np.zeros(4))
        assert np.allclose(tau, tau_whole, rtol=1e-10, atol=1e-7), (tau, tau_whole)


@pytest.mark.parametrize("change, says", [
    ({"actuators.1": None}, "has no actuator and is not below the contact frame {G}"),
    ({"joints.1.damping": 10.0}, "damping only on a passive"),
])
def test_unactuated_joints_only_below_G(change, says):
    changes = dict(change)
    if "actuators.1" in changes:                       # take the lift cylinder away
        import yaml
        data = yaml.safe_load(CRANE.read_text())
        del data["actuators"][1]
        from vdcgen.spec import parse_spec
        with pytest.raises(SpecError) as e:
            parse_spec(yaml.safe_dump(data, sort_keys=False), "crane.yaml")
    else:
        with pytest.raises(SpecError) as e:
            variant("timber_crane_4dof", changes)
    assert says in str(e.value) and "\n" not in str(e.value)
