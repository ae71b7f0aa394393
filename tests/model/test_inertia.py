"""vdcgen.dynamics.inertia against Pinocchio's spatial inertia algebra (an independent oracle)."""
import numpy as np
import pinocchio as pin
import pytest

from vdcgen.dynamics.inertia import combine, inertia_problem, moved


def random_body(rng):
    A = rng.normal(size=(3, 3))
    Q = np.linalg.qr(A)[0]
    a, b = rng.uniform(0.1, 1.0, size=2)
    c = rng.uniform(abs(a - b) + 0.01, a + b)
    return rng.uniform(0.5, 5.0), rng.normal(size=3), Q @ np.diag([a, b, c]) @ Q.T


@pytest.mark.parametrize("seed", range(5))
def test_moved_and_combined_equal_pinocchio(seed):
    rng = np.random.default_rng(seed)
    bodies, pin_sum = [], pin.Inertia.Zero()
    for _ in range(4):
        m, c, I = random_body(rng)
        placement = pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-3, 3, size=3)), rng.normal(size=3))
        bodies.append(moved((m, c, I), placement.rotation, placement.translation))
        pin_sum += placement.act(pin.Inertia(m, c, I))
    m, c, I = combine(bodies)
    assert m == pytest.approx(pin_sum.mass, rel=1e-14)
    np.testing.assert_allclose(c, pin_sum.lever, rtol=0, atol=1e-12)
    np.testing.assert_allclose(I, pin_sum.inertia, rtol=0, atol=1e-12)
    assert inertia_problem(I) is None


def test_combine_of_massless_bodies_is_zero():
    m, c, I = combine([(0.0, np.ones(3), np.zeros((3, 3)))])
    assert m == 0 and not c.any() and not I.any()


@pytest.mark.parametrize("diag, word", [((1.0, 1.0, 0.0), "positive-definite"),
                                        ((1.0, -1.0, 2.0), "positive-definite"),
                                        ((1.0, 1.0, 2.5), "triangle inequality")])
def test_inertia_problem_names_what_is_wrong(diag, word):
    problem, expected = inertia_problem(np.diag(diag))
    assert word in problem and expected


def test_inertia_problem_accepts_a_flat_plate_at_the_triangle_limit():
    assert inertia_problem(np.diag([1.0, 1.0, 2.0])) is None       # I1 + I2 = I3
