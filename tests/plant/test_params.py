import json

import pytest

from vdcgen.errors import SpecError
from vdcgen.plant import PlantFriction, plant_params_from_spec

from .helpers import reference_plant, reference_spec


def test_from_spec_collects_both_cylinders():
    spec = reference_spec()
    p = plant_params_from_spec(spec)
    assert [c.name for c in p.cylinders] == ["lift_cylinder", "tilt_cylinder"]
    lift = p.cylinder("lift")
    h = spec.actuators[0].hydraulics
    assert lift.chambers.Aa == pytest.approx(5.027e-3, rel=1e-3)
    assert lift.chambers.Ab == pytest.approx(3.436e-3, rel=1e-3)
    assert (lift.chambers.Va0, lift.chambers.beta, lift.chambers.p_supply) == (h.Va0, h.beta, h.p_supply)
    assert p.cylinder("tilt_cylinder").chambers.Va0 == 4e-3
    assert lift.valve.cp1 == 8.9e-7 and lift.valve.spool_frequency == 40.0
    assert lift.friction == PlantFriction()
    assert lift.linkage.sign == -1.0 and lift.linkage.offset == 2.05
    assert p.payload_body == "payload" and p.payload_mass == 475.0 == p.nominal_payload_mass
    assert p.contact.y_surface is None and p.contact.k == 3e5
    assert p.ideal_joints == ()


def test_overrides_make_the_plant_differ_from_the_nominal_model():
    ov = {"payload_mass": 617.5, "friction": {"coulomb": 2000}, "contact": {"k": 1e6, "y_surface": -0.75},
          "valve": {"c": 1e-6, "spool_frequency": 30}, "hydraulics": {"beta": 1e9},
          "sensors": {"seed": 11},
          "cylinders": {"tilt_cylinder": {"friction": {"coulomb": 2500, "viscous": 8000}}}}
    p = reference_plant(ov)
    lift, tilt = p.cylinders
    assert p.payload_mass == 617.5 and p.nominal_payload_mass == 475.0
    assert lift.friction.coulomb == 2000 and lift.friction.viscous == 5000
    assert tilt.friction.coulomb == 2500 and tilt.friction.viscous == 8000     # per cylinder wins
    assert p.contact.k == 1e6 and p.contact.y_surface == -0.75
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
])
def test_bad_overrides_name_the_key(ov, path):
    with pytest.raises(SpecError) as err:
        reference_plant(ov)
    assert err.value.path == path


def test_scale_multiplies_the_nominal_values_after_the_overrides():
    nominal = reference_plant({})
    p = reference_plant({"friction": {"coulomb": 1000}, "payload_mass": 500,
                         "scale": {"payload_mass": 1.3, "friction": 2.0, "valve": 0.8, "beta": 0.7}})
    for c, c0 in zip(p.cylinders, nominal.cylinders):
        assert c.friction.coulomb == 2000 and c.friction.static == 2 * c0.friction.static
        assert c.friction.viscous == 2 * c0.friction.viscous
        assert c.friction.stribeck_velocity == c0.friction.stribeck_velocity
        assert (c.valve.cp1, c.valve.cn2) == (0.8 * c0.valve.cp1, 0.8 * c0.valve.cn2)
        assert c.valve.spool_frequency == c0.valve.spool_frequency
        assert c.chambers.beta == 0.7 * c0.chambers.beta
    assert p.payload_mass == pytest.approx(650.0) and p.nominal_payload_mass == 475.0
    assert reference_plant({"scale": {}}).cylinders == nominal.cylinders


def test_contact_surface_can_be_removed():
    p = reference_plant({"contact": {"y_surface": None}})
    assert p.contact.y_surface is None
