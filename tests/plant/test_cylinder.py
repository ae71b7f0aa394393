"""The plant's cylinder kinematics (vdcgen.plant.linkage, E-38) against independent oracles.

- against the controller's triangle law (vdcgen.dynamics.cylinder, (E-10)-(E-12)): x, J_x and the
  inverse at random angles over every cylinder's joint range of the shipped hydraulic specs. The
  plant measures the rod between two pins, the controller uses the law of cosines: two
  derivations of one machine, which is the point of comparing them;
- J_x against central differences of x; τ against virtual work, τ θ̇ = f ẋ and τ = f dx/dθ;
- the pins' rotation against `pinocchio.exp3`, and the rigid body's (vdcgen.plant.rnea) too.
"""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from vdcgen.dynamics import cylinder as law
from vdcgen.plant import (joint_angle, joint_effort, lever, piston_position, piston_velocity, plant_params_from_spec,
                          prismatic_mounts, stack)
from vdcgen.plant.linkage import rotate
from vdcgen.plant.rnea import axis_rotation
from vdcgen.spec import load_spec

from ..conftest import SPECS
from .helpers import cylinders, reference_cylinders, reference_plant

HYDRAULIC_SPECS = ["hydraulic_2dof", "crane_3dof"]
SAMPLES = 2000


def _cylinders(name):
    """(plant cylinder, the controller's Linkage, joint) of every cylinder of a shipped spec."""
    spec = load_spec(SPECS / f"{name}.yaml")
    out = []
    for c in cylinders(plant_params_from_spec(spec)):
        joint = spec.joint(c.joint)
        g = next(a for a in spec.actuators if a.name == c.name).geometry
        out.append((c, law.Linkage.from_geometry(g) if joint.type == "revolute" else law.Linkage.prismatic(), joint))
    return out


CASES = [pytest.param(c, k, j, id=f"{name}-{c.name}") for name in HYDRAULIC_SPECS for c, k, j in _cylinders(name)]


def _angles(joint, seed):
    return np.random.default_rng(seed).uniform(joint.lower, joint.upper, SAMPLES)


# ------------------------------------------------------------------ two derivations of one machine
@pytest.mark.parametrize("c, k, joint", CASES)
def test_the_pins_give_the_controllers_triangle(c, k, joint):
    """x = |p_B − p_A| − x0 (E-38) is (E-10), J_x = a·(p_B × u) is (E-11), to 1e-12 relative."""
    th = _angles(joint, 1)
    np.testing.assert_allclose(piston_position(c.linkage, th), law.piston_position(k, th), rtol=1e-12, atol=0)
    np.testing.assert_allclose(lever(c.linkage, th), law.lever(k, th), rtol=1e-12, atol=0)
    np.testing.assert_allclose(piston_velocity(c.linkage, th, 0.3), law.piston_velocity(k, th, 0.3), rtol=1e-12)
    np.testing.assert_allclose(joint_effort(c.linkage, th, 4e4), law.joint_effort(k, th, 4e4), rtol=1e-12)


@pytest.mark.parametrize("c, k, joint", CASES)
def test_the_inverses_agree(c, k, joint):
    """The plant's θ(x), Newton on (E-38), and the controller's (E-12), each at the other's x."""
    th = _angles(joint, 2)
    x_plant, x_law = piston_position(c.linkage, th), law.piston_position(k, th)
    mid = 0.5 * (joint.lower + joint.upper)
    branch = float(np.sign(np.sin(k.offset + k.sign * mid))) if k.revolute else 1.0
    scale = max(abs(joint.lower), abs(joint.upper))
    np.testing.assert_allclose(joint_angle(c.linkage, x_law, mid), th, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(law.joint_angle(k, x_plant, branch), th, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("c, k, joint", CASES)
def test_the_compiled_form_is_the_numpy_form(c, k, joint):
    """The same functions over CasADi SX (the compiled plant) give the numpy numbers."""
    s = ca.SX.sym("theta")
    f = ca.Function("f", [s], [piston_position(c.linkage, s), lever(c.linkage, s)])
    th = _angles(joint, 3)[:50]
    x, J = (np.asarray(v, float).ravel() for v in f.map(th.size)(th))
    np.testing.assert_allclose(x, piston_position(c.linkage, th), rtol=1e-15, atol=1e-16)
    np.testing.assert_allclose(J, lever(c.linkage, th), rtol=1e-15, atol=1e-16)


@pytest.mark.parametrize("c, k, joint", [p for p in CASES if p.values[1].revolute])
def test_the_pins_span_the_controllers_reach(c, k, joint):
    """The rod is shortest and longest with the pins in line (q = π and 0): (E-10)'s reach."""
    lo, hi = law.reach(k)
    q = np.array([np.pi, 0.0])
    np.testing.assert_allclose(piston_position(c.linkage, (q - k.offset) / k.sign), [lo, hi], rtol=1e-12)


# ------------------------------------------------------------------ oracles of the plant's own
@pytest.mark.parametrize("c, k, joint", CASES)
def test_lever_is_dx_dtheta(c, k, joint):
    th, h = _angles(joint, 4)[:200], 1e-6
    fd = (piston_position(c.linkage, th + h) - piston_position(c.linkage, th - h)) / (2 * h)
    np.testing.assert_allclose(lever(c.linkage, th), fd, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("c, k, joint", CASES)
def test_torque_by_virtual_work(c, k, joint):
    """τ = f dx/dθ (central differences), and the power balance τ θ̇ = f ẋ."""
    th, h, f, thd = _angles(joint, 5)[:200], 1e-6, 3.0e4, 0.2
    fd = (piston_position(c.linkage, th + h) - piston_position(c.linkage, th - h)) / (2 * h)
    tau = joint_effort(c.linkage, th, f)
    np.testing.assert_allclose(tau, f * fd, rtol=1e-8, atol=1e-6)
    np.testing.assert_allclose(tau * thd, f * piston_velocity(c.linkage, th, thd), rtol=1e-14)


def test_the_torque_is_the_moment_of_the_rod_force_about_the_axis():
    """τ = a·(p_B × f u), with the pins rotated by pinocchio.exp3."""
    c = reference_cylinders()[1]
    m = c.linkage
    a, pA, b = (np.asarray(v) for v in (m.axis, m.A, m.B))
    for th in np.linspace(-2.5, -0.3, 7):
        pB = pin.exp3(th * a) @ b
        u = (pB - pA) / np.linalg.norm(pB - pA)
        assert float(piston_position(m, th)) == pytest.approx(np.linalg.norm(pB - pA) - m.x0, rel=1e-13)
        assert float(joint_effort(m, th, 2e4)) == pytest.approx(a @ np.cross(pB, 2e4 * u), rel=1e-12)


def test_reference_cylinders_extend_when_lifting():
    # both angle maps have sign −1 and dx/dq < 0, so dx/dθ > 0 at the start pose
    p = reference_plant()
    th = np.radians([35.9, -99.8])
    for c, t in zip(cylinders(p), th):
        assert 0.0 < piston_position(c.linkage, t) < c.chambers.stroke
        assert lever(c.linkage, t) > 0.2


def test_prismatic_is_identity():
    link = prismatic_mounts()
    th = np.array([-0.1, 0.0, 0.25])
    np.testing.assert_array_equal(piston_position(link, th), th)
    np.testing.assert_array_equal(lever(link, th), np.ones(3))
    np.testing.assert_array_equal(piston_velocity(link, th, [1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(joint_angle(link, th, 0.0), th)


def test_stacked_linkages_are_elementwise():
    p = reference_plant()
    links = [c.linkage for c in cylinders(p)] + [prismatic_mounts()]
    s = stack(links)
    th = np.array([0.6, -1.7, 0.2])
    np.testing.assert_allclose(piston_position(s, th), [float(piston_position(k, t)) for k, t in zip(links, th)])
    np.testing.assert_allclose(lever(s, th), [float(lever(k, t)) for k, t in zip(links, th)])


# ------------------------------------------------------------------ the plant's rotations
def test_rotations_are_pinocchios_exp3():
    rng = np.random.default_rng(6)
    for _ in range(20):
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        q, p = rng.uniform(-np.pi, np.pi), rng.normal(size=3)
        R = pin.exp3(q * a)
        np.testing.assert_allclose(rotate(tuple(a), q, tuple(p)), R @ p, rtol=0, atol=1e-14)
        np.testing.assert_allclose(np.asarray(axis_rotation(a, ca.DM(q))), R, rtol=0, atol=1e-14)
