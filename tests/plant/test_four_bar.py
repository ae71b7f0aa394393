"""The cylinder mounts beyond the triangle (E-53): two pins and a four-bar. The controller's
derivation (vdcgen.dynamics) against the plant's own (vdcgen.plant), finite differences, CasADi,
and the spec's checks."""
import copy
from types import SimpleNamespace as NS

import casadi as ca
import numpy as np
import pytest

from vdcgen.dynamics import cylinder, four_bar
from vdcgen.errors import SpecError
from vdcgen.plant import four_bar as plant_four_bar
from vdcgen.plant.linkage import CylinderMounts
from vdcgen.plant.linkage import lever as plant_lever
from vdcgen.plant.linkage import piston_position as plant_position

from ..controller.variants import variant

# a tilt-cylinder four-bar for the rig's tilt joint (range [-2.79, -0.52] rad), found by a search
# for one that closes with margin and keeps its lever above 15 % of its largest
TILT_FOUR_BAR = {"four_bar": {"cylinder_pin": [-0.9588, 0.2814, 0.0], "rocker_pivot": [-0.1055, -0.1361, 0.0],
                              "link_pin": [-0.0563, 0.1959, 0.0], "rocker": 0.4904, "coupler": 0.3838, "branch": 1},
                 "x0": 0.635}


def _random_axis(rng):
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


def _random_four_bar(rng):
    """A four-bar about a random axis that closes over θ ∈ [-0.5, 0.5]: the planar one of
    TILT_FOUR_BAR's kind, turned into the plane of a random axis, with random axial offsets."""
    a = _random_axis(rng)
    e1 = np.cross(a, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    def pt(u, v):
        return tuple(u * e1 + v * e2 + rng.uniform(-0.1, 0.1) * a)
    g = NS(cylinder_pin=pt(-0.96, 0.28), rocker_pivot=pt(-0.11, -0.14), link_pin=pt(-0.06, 0.20), rocker=0.49,
           coupler=0.38, x0=0.6, branch=float(rng.choice([-1.0, 1.0])))
    return g, a


def test_four_bar_controller_and_plant_agree():
    """The circle intersection (controller) and the rocker angle with the implicit function
    theorem (plant) give the same x(θ) and J_x(θ) ≤ 1e-10, and J_x is dx/dθ (central differences)."""
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(20):
        g, a = _random_four_bar(rng)
        fb, pm = four_bar.FourBar.from_geometry(g, a), plant_four_bar.mounts_from_four_bar(g, a)
        th = rng.uniform(-2.6, -0.7, 50)
        if not np.all(four_bar.closes(fb, th, 0.02 * 0.38)):
            continue
        x_c, x_p = four_bar.piston_position(fb, th), plant_four_bar.piston_position(pm, th)
        J_c, J_p = four_bar.lever(fb, th), plant_four_bar.lever(pm, th)
        assert np.max(np.abs(x_c - x_p)) < 1e-10
        assert np.max(np.abs(J_c - J_p)) < 1e-10 * (1 + np.max(np.abs(J_p)))
        h = 1e-6
        fd = (four_bar.piston_position(fb, th + h) - four_bar.piston_position(fb, th - h)) / (2 * h)
        assert np.max(np.abs(fd - J_c)) < 1e-7
        checked += 1
    assert checked >= 10


def test_four_bar_in_casadi_is_the_numpy_law():
    g, a = _random_four_bar(np.random.default_rng(1))
    fb = four_bar.FourBar.from_geometry(g, a)
    t = ca.SX.sym("t")
    f = ca.Function("fb", [t], [four_bar.piston_position(fb, t), four_bar.lever(fb, t)])
    for th in (-2.5, -1.6, -0.8):
        x, J = (float(v) for v in f(th))
        assert x == pytest.approx(float(four_bar.piston_position(fb, np.array(th))), abs=1e-14)
        assert J == pytest.approx(float(four_bar.lever(fb, np.array(th))), abs=1e-14)


def test_pins_are_the_plants_pins():
    """Linkage.from_pins (the triangle of the pins' distances from the axis and their axial offset)
    against the plant's rod between the same pins (E-38), about random axes: ≤ 1e-12."""
    rng = np.random.default_rng(2)
    for _ in range(30):
        a = _random_axis(rng)
        p, b = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        x0 = 0.5 * np.linalg.norm(b - p)
        k = cylinder.Linkage.from_pins(p, b, x0, a)
        m = CylinderMounts(True, tuple(a), tuple(p), tuple(b), x0)
        th = rng.uniform(-3, 3, 40)
        assert np.max(np.abs(cylinder.piston_position(k, th) - plant_position(m, th))) < 1e-12
        assert np.max(np.abs(cylinder.lever(k, th) - plant_lever(m, th))) < 1e-12


def test_a_four_bar_tilt_cylinder_is_a_valid_spec():
    model = variant("hydraulic_2dof", {"actuators.1.geometry": copy.deepcopy(TILT_FOUR_BAR)})
    g = model.spec.actuator_of("tilt").geometry
    assert g.rocker == pytest.approx(0.4904) and g.branch == 1.0


@pytest.mark.parametrize("change, path, says", [
    ({"actuators.1.geometry.four_bar.coupler": 0.05}, "four_bar", "do not meet"),
    ({"actuators.1.geometry.four_bar.branch": 0}, "branch", "+1 or -1"),
    ({"actuators.1.geometry.x0": 0.3}, "stroke", "outside the stroke"),
    ({"control.joint_sensors": "pistons"}, "joint_sensors", "four-bar"),
])
def test_bad_four_bar_is_one_clear_error(change, path, says):
    with pytest.raises(SpecError) as e:
        variant("hydraulic_2dof", {"actuators.1.geometry": copy.deepcopy(TILT_FOUR_BAR), **change})
    assert path in e.value.path and says in str(e.value)
