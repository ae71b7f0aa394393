import json

import numpy as np
import pytest

from vdcgen.errors import SpecError
from vdcgen.plant import PlantFriction, plant_params_from_spec

from .helpers import cylinders, ideals, reference_cylinders, reference_plant, reference_spec


def test_from_spec_collects_both_cylinders():
    spec = reference_spec()
    p = plant_params_from_spec(spec)
    assert [c.name for c in cylinders(p)] == ["lift_cylinder", "tilt_cylinder"]
    lift = p.actuator("lift")
    h = spec.actuators[0].hydraulics
    assert lift.chambers.Aa == pytest.approx(5.027e-3, rel=1e-3)
    assert lift.chambers.Ab == pytest.approx(3.436e-3, rel=1e-3)
    assert (lift.chambers.Va0, lift.chambers.beta, lift.chambers.p_supply) == (h.Va0, h.beta, h.p_supply)
    assert p.actuator("tilt_cylinder").chambers.Va0 == 4e-3
    assert lift.valve.cp1 == 8.9e-7 and lift.valve.spool_frequency == 40.0
    assert lift.friction == PlantFriction()
    g = spec.actuators[0].geometry                        # the pins at L1 and L11 from the joint axis
    assert np.linalg.norm(lift.linkage.A) == pytest.approx(g.L1) and np.linalg.norm(lift.linkage.B) == pytest.approx(g.L11)
    assert lift.linkage.x0 == g.x0 and lift.linkage.axis == (0.0, 0.0, 1.0)
    assert p.payload_body == "payload" and p.payload_mass == 475.0 == p.nominal_payload_mass
    assert p.contact.point is None and p.contact.k == 3e5
    assert ideals(p) == ()


def test_overrides_make_the_plant_differ_from_the_nominal_model():
    ov = {"payload_mass": 617.5, "friction": {"coulomb": 2000},
          "contact": {"k": 1e6, "point": [0.0, -0.75, 0.0], "normal": [0.0, 2.0, 0.0]},
          "valve": {"c": 1e-6, "spool_frequency": 30}, "hydraulics": {"beta": 1e9},
          "sensors": {"seed": 11},
          "cylinders": {"tilt_cylinder": {"friction": {"coulomb": 2500, "viscous": 8000}}}}
    p = reference_plant(ov)
    lift, tilt = cylinders(p)
    assert p.payload_mass == 617.5 and p.nominal_payload_mass == 475.0
    assert lift.friction.coulomb == 2000 and lift.friction.viscous == 5000
    assert tilt.friction.coulomb == 2500 and tilt.friction.viscous == 8000     # per cylinder wins
    assert p.contact.k == 1e6 and p.contact.point == (0.0, -0.75, 0.0) and p.contact.normal == (0.0, 1.0, 0.0)
    assert {lift.valve.cp1, lift.valve.cn1, lift.valve.cp2, lift.valve.cn2} == {1e-6}
    assert tilt.valve.spool_frequency == 30.0
    assert lift.chambers.beta == 1e9
    assert p.sensors.seed == 11
    assert json.loads(p.overrides) == ov


@pytest.mark.parametrize("ov, path", [
    ({"frction": {}}, "frction"),
    ({"friction": {"colomb": 1}}, "friction.colomb"),
    ({"friction": {"coulomb": -1}}, "friction.coulomb"),
    ({"friction": {"smoothing_velocity": 0}}, "friction.smoothing_velocity"),
    ({"contact": {"k": "stiff"}}, "contact.k"),
    ({"cylinders": {"nope": {}}}, "cylinders.nope"),
    ({"cylinders": {"lift_cylinder": {"spool": {}}}}, "cylinders.lift_cylinder.spool"),
    ({"hydraulics": {"p_return": 30e6}}, "hydraulics"),
    ({"sensors": {"seed": 1.5}}, "sensors.seed"),
    ({"payload_body": "anvil"}, "payload_body"),
    ({"scale": {"valve": 0}}, "scale.valve"),
    ({"scale": {"beta": -1}}, "scale.beta"),
    ({"scale": {"stiffness": 2}}, "scale.stiffness"),
    ({"contact": {"normal": [0, 0, 0]}}, "contact.normal"),
    ({"contact": {"point": [0, 1]}}, "contact.point"),
    ({"stops": {"frequency": 0}}, "stops.frequency"),
])
def test_bad_overrides_name_the_key(ov, path):
    with pytest.raises(SpecError) as err:
        reference_plant(ov)
    assert err.value.path == path


def test_scale_multiplies_the_nominal_values_after_the_overrides():
    nominal = reference_plant({})
    p = reference_plant({"friction": {"coulomb": 1000}, "payload_mass": 500,
                         "scale": {"payload_mass": 1.3, "friction": 2.0, "valve": 0.8, "beta": 0.7}})
    for c, c0 in zip(cylinders(p), cylinders(nominal)):
        assert c.friction.coulomb == 2000 and c.friction.static == 2 * c0.friction.static
        assert c.friction.viscous == 2 * c0.friction.viscous
        assert c.friction.stribeck_velocity == c0.friction.stribeck_velocity
        assert (c.valve.cp1, c.valve.cn2) == (0.8 * c0.valve.cp1, 0.8 * c0.valve.cn2)
        assert c.valve.spool_frequency == c0.valve.spool_frequency
        assert c.chambers.beta == 0.7 * c0.chambers.beta
    assert p.payload_mass == pytest.approx(650.0) and p.nominal_payload_mass == 475.0
    assert reference_cylinders({"scale": {}}) == cylinders(nominal)


def test_contact_surface_can_be_removed():
    p = reference_plant({"contact": {"point": None}})
    assert p.contact.point is None and not p.contact.active


def test_ideal_actuators_from_the_spec():
    """serial_6dof: six ideal actuators with their effort limits, 20-bit joint encoders."""
    from pathlib import Path
    from vdcgen.spec import load_spec
    spec = load_spec(Path(__file__).resolve().parents[2] / "specs" / "serial_6dof.yaml")
    p = plant_params_from_spec(spec, {"sensors": {"joint_resolution": 1e-5}})
    assert cylinders(p) == () and [a.name for a in ideals(p)] == ["m1", "m2", "m3", "m4", "m5", "m6"]
    assert [a.effort_limit for a in ideals(p)] == [150.0, 150.0, 80.0, 30.0, 30.0, 10.0]
    assert {a.encoder_step for a in ideals(p)} == {1e-5}
    assert p.actuator("j6").name == "m6" and p.actuator("nope") is None


def test_scale_on_ideal_actuators_is_the_payload_alone():
    """serial_6dof has no cylinders: a friction, valve or oil factor names its key; 1 is allowed."""
    from pathlib import Path
    from vdcgen.spec import load_spec
    spec = load_spec(Path(__file__).resolve().parents[2] / "specs" / "serial_6dof.yaml")
    for key in ("friction", "valve", "beta"):
        with pytest.raises(SpecError) as err:
            plant_params_from_spec(spec, {"scale": {key: 1.2}})
        assert err.value.path == f"scale.{key}" and "no hydraulic cylinder" in err.value.problem
    assert ideals(plant_params_from_spec(spec, {"scale": {"friction": 1.0}})) == ideals(plant_params_from_spec(spec))
