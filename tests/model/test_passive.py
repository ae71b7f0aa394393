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


def _crane_plant(joint, body):
    """The crane's whole machine (the plant's) with a joint and a body added."""
    import yaml

    from vdcgen.plant import Plant, plant_params_from_spec
    from vdcgen.spec import parse_spec
    data = yaml.safe_load(CRANE.read_text())
    data["joints"].append(joint)
    data["bodies"].append(body)
    spec = parse_spec(yaml.safe_dump(data, sort_keys=False), "crane.yaml")
    return Plant(Model(spec, whole=True), plant_params_from_spec(spec, {}))


def _passive_gravity(plant, q):
    """The passive joints' gravity torques at q (Pinocchio): 0 where they hang at rest."""
    return pin.computeGeneralizedGravity(plant.pin, plant.pin.createData(), q)[plant.passive]


POSE = np.array([0.165, 0.544, -1.598, 0.533, 0.0, 0.0])     # about log-press's start


def test_hanging_keeps_the_passive_joints_within_their_limits(tmp_path):
    """With limits on the swing joints, log-press starts with the grapple hanging inside them, its
    passive gravity torques 0 (Pinocchio). Before, hanging took the π-turned pose of the same potential
    and the start was refused ("needs joint 'swing_x' at 3.142, outside its limits [-1.5, 1.5]")."""
    import yaml

    from vdcgen.sim.preflight import prepare
    from vdcgen.sim.scenario import load_scenario
    data = yaml.safe_load(CRANE.read_text())
    data["joints"][4]["limits"] = {"lower": -1.5, "upper": 1.5}
    data["joints"][5]["limits"] = {"lower": -2.0, "upper": 2.0}
    spec = tmp_path / "timber_crane_4dof.yaml"
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    setup = prepare(spec, load_scenario("log-press", CRANE))
    q = setup.q0
    assert -1.5 <= q[4] <= 1.5 and -2.0 <= q[5] <= 2.0
    assert np.max(np.abs(_passive_gravity(setup.plant, q))) < 1e-3     # N m, against 500 kg on 0.9 m


def test_hanging_prefers_the_pose_it_started_from_among_equals():
    """Without limits the pose from q and the π-turned one hang equally low; the one from q is kept
    (at log-press's start it was the other, by rounding: swing_x = π)."""
    from vdcgen.sim.preflight import prepare
    from vdcgen.sim.scenario import load_scenario
    setup = prepare(CRANE, load_scenario("log-press", CRANE))
    q = setup.q0
    assert abs(q[4]) < 1e-6 and abs(q[5]) < np.pi / 2
    assert np.max(np.abs(_passive_gravity(setup.plant, q))) < 1e-3


def test_a_passive_slide_that_falls_without_end_is_one_clear_error():
    """A passive prismatic joint along gravity without limits has no hanging pose: a SpecError naming
    it, not a start "out of reach" after BFGS overflows."""
    from vdcgen.sim.preflight import hanging
    slide = {"name": "slide", "type": "prismatic", "parent": "grapple", "child": "block", "axis": [0, 0, 1]}
    block = {"name": "block", "mass": 5.0, "inertia": {"ixx": 0.1, "iyy": 0.1, "izz": 0.1}}
    plant = _crane_plant(joint=slide, body=block)
    with pytest.raises(SpecError) as e:
        hanging(plant, np.concatenate([POSE, [0.0]]))
    assert "'slide'" in str(e.value) and "joints[6]" in e.value.path and "\n" not in str(e.value)
    limited = _crane_plant(joint={**slide, "limits": {"lower": -0.2, "upper": 0.5}}, body=block)
    q = hanging(limited, np.concatenate([POSE, [0.0]]))
    assert q[6] == pytest.approx(-0.2)           # on its lower stop: the grapple hangs z up, gravity pulls down


def test_a_single_swing_axis_is_refused():
    """With one passive axis (swing_y welded), the grapple cannot hang below its pivot when the
    boom pitches: the controller's lump would miss a moment (6.9 % of the lift's gravity torque),
    so validate refuses it in one line."""
    import yaml

    from vdcgen.spec import parse_spec
    data = yaml.safe_load(CRANE.read_text())
    swing_y = next(j for j in data["joints"] if j["name"] == "swing_y")
    swing_y["type"] = "fixed"
    swing_y.pop("damping")
    with pytest.raises(SpecError) as e:
        parse_spec(yaml.safe_dump(data, sort_keys=False), "crane.yaml")
    assert "does not hang from two crossing axes" in str(e.value) and e.value.path.startswith("joints[")
