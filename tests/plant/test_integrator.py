"""RK4 with projection (E-28) against its defining identities: on ẏ = A y one step is the
fourth-order Taylor polynomial of exp(hA); the global error falls as h⁴ against scipy's expm."""
import numpy as np
import pytest
from scipy.linalg import expm

from vdcgen.plant.integrator import rk4, rk4_step

A = np.array([[0.0, 1.0, 0.0], [-400.0, -8.0, 2.0], [0.0, -3.0, -50.0]])
Y0 = np.array([0.3, -1.0, 2.0])


def test_one_step_is_the_taylor_polynomial_of_the_exponential():
    h = 1e-3
    hA = h * A
    taylor = np.eye(3) + hA + hA @ hA / 2 + hA @ hA @ hA / 6 + hA @ hA @ hA @ hA / 24
    np.testing.assert_allclose(rk4_step(lambda y: A @ y, Y0, h), taylor @ Y0, rtol=1e-14, atol=1e-15)


def test_global_error_is_fourth_order():
    T = 0.2
    exact = expm(T * A) @ Y0
    errors = [np.max(np.abs(rk4(lambda y: A @ y, Y0, T / n, n) - exact)) for n in (100, 200, 400)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx([4.0, 4.0], abs=0.1)


def test_projection_follows_every_substep():
    seen = []

    def project(y):
        seen.append(y.copy())
        return np.minimum(y, 1.0)
    y = rk4(lambda y: np.ones_like(y), np.zeros(2), 0.3, 5, project)
    assert len(seen) == 5 and np.all(y == 1.0)
    assert seen[3][0] == pytest.approx(1.2) and seen[4][0] == pytest.approx(1.3)   # the fifth starts at 1.0
