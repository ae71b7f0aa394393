"""The compiled plant's runtime parameters θ_p (vdcgen.plant.runtime): which numbers they are, that
a study's scale moves exactly those, and that the build with them as inputs is the machine with
them as constants (the folded build, and Pinocchio's composite inertia for the payload)."""
import numpy as np
import pytest

from vdcgen.model import Model
from vdcgen.plant import Plant, plant_params_from_spec
from vdcgen.plant import runtime
from vdcgen.plant.compiled import plant_functions
from vdcgen.spec import load_spec

from ..conftest import SPECS

SCALE = {"payload_mass": 1.3, "valve": 0.8, "friction": 2.0, "beta": 0.7}


def _plant(spec, overrides):
    s = load_spec(SPECS / spec)
    return Plant(Model(s, whole=True), plant_params_from_spec(s, overrides))


def test_a_study_scale_moves_the_valves_friction_oil_and_payload_of_theta():
    """plant.scale (the robustness study's draw) against the spec: valve edges ×0.8, the three
    friction forces ×2, β ×0.7; the payload's joint body +0.3 of the spec's payload mass (its
    composite inertia, Pinocchio's); the stops' gains follow the heavier joint; nothing else moves."""
    nominal, scaled = _plant("hydraulic_2dof.yaml", {}), _plant("hydraulic_2dof.yaml", {"scale": SCALE})
    names, v0, v1 = runtime.names(nominal), runtime.values(nominal), runtime.values(scaled)
    assert len(set(names)) == len(names) == len(v0) == runtime.symbolic(nominal)[1].shape[0]
    payload = next(b.mass for b in nominal.model.spec.bodies if b.name == "payload")
    for name, a, b in zip(names, v0, v1):
        field = name.split(".")[-1]
        if field in ("cp1", "cn1", "cp2", "cn2"):
            assert b == pytest.approx(0.8 * a, rel=1e-15), name
        elif field in ("coulomb", "viscous", "static"):
            assert b == pytest.approx(2.0 * a, rel=1e-15), name
        elif field == "beta":
            assert b == pytest.approx(0.7 * a, rel=1e-15), name
        elif name == "bodies[tilt].m":
            assert b - a == pytest.approx(0.3 * payload, rel=1e-12), name
        elif name.startswith(("bodies[tilt]", "stops[")) or ".stop[" in name:
            continue                  # the payload's lever and inertia, and the stops tuned against the joints' M_jj
        else:
            assert a == b, name


def _state(plant, rng):
    """A state near rest inside the joint limits: the actuators holding no effort, then joint rates
    and every actuator state moved by up to 10 %."""
    lo = np.array([j.lower if j.lower is not None else -1.0 for j in plant.model.joints])
    hi = np.array([j.upper if j.upper is not None else 1.0 for j in plant.model.joints])
    y = plant.rest_state(0.5 * (lo + hi) + 0.3 * (hi - lo) * rng.uniform(-1.0, 1.0, plant.n), np.zeros(plant.n))
    n = plant.n
    y[n:2 * n] = rng.uniform(-0.2, 0.2, n)
    y[2 * n:] *= 1.0 + 0.1 * rng.uniform(-1.0, 1.0, len(y) - 2 * n)
    return y


@pytest.mark.parametrize("spec, overrides", [
    ("hydraulic_2dof.yaml", {"scale": SCALE, "contact": {"point": [0.0, -0.6, 0.0], "k": 1e6}}),
    ("timber_crane_4dof.yaml", {"scale": {"valve": 0.8, "friction": 2.0, "beta": 0.7},     # a motor, a four-bar,
                                "contact": {"k": 1.0e5, "point": [0.0, 0.0, -1.5], "normal": [0.0, 0.0, 1.0]}}),
                                                                              # passive joints, a touch point
    ("panda.yaml", {"contact": {"point": [0.4, 0.0, 0.3], "normal": [0.0, 0.0, 1.0]}}),    # ideal actuators
])
def test_the_build_with_theta_as_inputs_is_the_build_with_them_as_constants(spec, overrides):
    """plant_functions(runtime=True) at θ_p = values(plant) against the same plant built with every
    number a constant of the expression (runtime=False): derivative, sample and outputs agree to
    rounding at random states in and out of contact."""
    plant = _plant(spec, overrides)
    theta = runtime.values(plant)
    names, point = runtime.names(plant), plant.contact.point
    assert {f"contact.point[{a}]" for a, x in zip("xyz", point) if x != 0.0} | {"contact.k", "contact.mu"} <= set(names)
    assert not {f"contact.point[{a}]" for a, x in zip("xyz", point) if x == 0.0} & set(names)   # a 0 stays a constant
    folded = plant_functions(plant, 2.5e-4, 2)
    inputs = plant_functions(plant, 2.5e-4, 2, runtime=True)
    rng = np.random.default_rng(4)
    for _ in range(5):
        y = _state(plant, rng)
        u = rng.uniform(-1.0, 1.0, plant.n)
        for f, g in zip(folded, inputs):
            a = [np.asarray(x, float) for x in f(y, u)] if f.n_out() > 1 else [np.asarray(f(y, u), float)]
            b = [np.asarray(x, float) for x in g(y, u, theta)] if g.n_out() > 1 else [np.asarray(g(y, u, theta), float)]
            for x, z in zip(a, b):
                scale = np.maximum(np.abs(x), 1.0)
                assert np.all(np.abs(x - z) <= 1e-9 * scale), f.name()


def test_a_zero_is_a_constant_of_the_build_and_part_of_its_key():
    """A runtime number that is 0 is folded into the build (not an entry of θ_p), so a plant where
    it is not 0 is another build; scaling what is not 0 is the same build."""
    from vdcgen.plant.compiled import inputs_key
    nominal = _plant("hydraulic_2dof.yaml", {})
    no_static = _plant("hydraulic_2dof.yaml", {"friction": {"static": 0.0}})
    scaled = _plant("hydraulic_2dof.yaml", {"scale": SCALE})
    key = lambda p: inputs_key(p, 2.5e-4, 12, "rk4")          # noqa: E731
    assert key(scaled) == key(nominal) != key(no_static)
    assert len(runtime.values(no_static)) == len(runtime.values(nominal)) - 2     # one per cylinder
    assert not any(n.endswith("friction.static") for n in runtime.names(no_static))
