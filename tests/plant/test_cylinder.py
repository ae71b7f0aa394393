import numpy as np
import pytest

from vdcgen.dynamics.cylinder import joint_angle, reach
from vdcgen.plant import Linkage, joint_effort, lever, piston_position, piston_velocity, stack

from .helpers import reference_plant, reference_spec


@pytest.mark.parametrize("index", [0, 1])
def test_position_is_the_distance_between_the_pins(index):
    """Oracle: the pins at L1 along one side and at L11 along the other, the sides at angle q apart;
    x + x0 is the length of the sum of the two side vectors. And θ(x) inverts it (E-12)."""
    spec = reference_spec()
    act = spec.actuators[index]
    joint = spec.joint(act.joint)
    g = act.geometry
    link = Linkage.from_geometry(g)
    for th in np.linspace(joint.lower, joint.upper, 13):
        q = g.offset + g.sign * th
        span = np.linalg.norm(g.L1 * np.array([1.0, 0.0]) + g.L11 * np.array([np.cos(q), np.sin(q)]))
        assert piston_position(link, th) == pytest.approx(span - g.x0, abs=1e-12)
        branch = np.sign(np.sin(q))
        assert joint_angle(link, piston_position(link, th), branch) == pytest.approx(th, abs=1e-9)
    lo, hi = reach(link)
    assert (lo, hi) == pytest.approx((abs(g.L1 - g.L11) - g.x0, g.L1 + g.L11 - g.x0))


@pytest.mark.parametrize("index", [0, 1])
def test_lever_is_dx_dtheta_including_angle_map(index):
    spec = reference_spec()
    act = spec.actuators[index]
    g = act.geometry
    link = Linkage.from_geometry(g)
    th = np.linspace(spec.joint(act.joint).lower, spec.joint(act.joint).upper, 9)
    h = 1e-6
    fd = (piston_position(link, th + h) - piston_position(link, th - h)) / (2 * h)
    np.testing.assert_allclose(lever(link, th), fd, rtol=1e-7, atol=1e-10)
    q = g.offset + g.sign * th
    analytic = g.sign * (-g.L1 * g.L11 * np.sin(q) / (piston_position(link, th) + g.x0))   # (E-11)
    np.testing.assert_allclose(lever(link, th), analytic, rtol=1e-12)


def test_reference_cylinders_extend_when_lifting():
    # both q maps have sign −1 and dx/dq < 0, so dx/dθ > 0 at the start pose
    p = reference_plant()
    th = np.radians([35.9, -99.8])
    for c, t in zip(p.cylinders, th):
        assert 0.0 < piston_position(c.linkage, t) < c.chambers.stroke
        assert lever(c.linkage, t) > 0.2


def test_prismatic_is_identity():
    link = Linkage.prismatic()
    th = np.array([-0.1, 0.0, 0.25])
    np.testing.assert_array_equal(piston_position(link, th), th)
    np.testing.assert_array_equal(lever(link, th), np.ones(3))
    np.testing.assert_array_equal(piston_velocity(link, th, [1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])


def test_velocity_and_effort_by_virtual_work():
    p = reference_plant()
    c = p.cylinders[0]
    th, thd, f = 0.6, 0.2, 3.0e4
    J = lever(c.linkage, th)
    assert piston_velocity(c.linkage, th, thd) == pytest.approx(J * thd)
    tau = joint_effort(c.linkage, th, f)
    # power balance: τ θ̇ = f ẋ
    assert tau * thd == pytest.approx(f * piston_velocity(c.linkage, th, thd))


def test_stacked_linkages_are_elementwise():
    p = reference_plant()
    links = [c.linkage for c in p.cylinders] + [Linkage.prismatic()]
    s = stack(links)
    th = np.array([0.6, -1.7, 0.2])
    np.testing.assert_allclose(piston_position(s, th), [float(piston_position(k, t)) for k, t in zip(links, th)])
    np.testing.assert_allclose(lever(s, th), [float(lever(k, t)) for k, t in zip(links, th)])
