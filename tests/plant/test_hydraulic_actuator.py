import numpy as np
import pytest

from vdcgen.plant import actuator_derivative, forces, friction_force, holding_state, project_state, stack
from vdcgen.plant.chambers import piston_force, pressure_derivatives
from vdcgen.plant.valve import flows, spool_derivative

from .helpers import cylinders, reference_cylinders, reference_plant


def test_composition_matches_the_components():
    cyl = reference_cylinders()[0]
    z = np.array([0.3, 2.0, 9e6, 4e6])
    u, x, xd = 0.8, 0.31, 0.05
    dz, f = actuator_derivative(cyl, z, u, x, xd)
    ds, dsv = spool_derivative(cyl.valve, z[0], z[1], u)
    qa, qb = flows(cyl.valve, z[0], z[2], z[3], cyl.chambers.p_supply, cyl.chambers.p_return)
    dpa, dpb = pressure_derivatives(cyl.chambers, z[2], z[3], qa, qb, x, xd)
    np.testing.assert_allclose(dz, [ds, dsv, dpa, dpb])
    assert f == pytest.approx(piston_force(cyl.chambers, 9e6, 4e6) - friction_force(cyl.friction, xd))
    fp, ff = forces(cyl, z, xd)
    assert fp - ff == pytest.approx(f)


def test_stacked_cylinders_match_one_by_one():
    p = reference_plant({"cylinders": {"tilt_cylinder": {"friction": {"coulomb": 2500}}}})
    s = stack(cylinders(p))
    assert s.name == ("lift_cylinder", "tilt_cylinder")
    z = np.array([[0.3, 2.0, 9e6, 4e6], [-0.6, -1.0, 5e6, 12e6]])
    u, x, xd = np.array([0.8, -0.4]), np.array([0.31, 0.2]), np.array([0.05, -0.1])
    dz, f = actuator_derivative(s, z, u, x, xd)
    assert dz.shape == (2, 4) and f.shape == (2,)
    for i, c in enumerate(cylinders(p)):
        dzi, fi = actuator_derivative(c, z[i], u[i], x[i], xd[i])
        np.testing.assert_allclose(dz[i], dzi)
        assert f[i] == pytest.approx(fi)


def test_holding_state_is_a_rest_point():
    cyl = reference_cylinders({"hydraulics": {"leakage": 0.0}})[1]
    z = holding_state(cyl, 1.2e4)
    dz, f = actuator_derivative(cyl, z, 0.0, 0.3, 0.0)
    np.testing.assert_array_equal(dz, np.zeros(4))
    assert f == pytest.approx(1.2e4)
    with pytest.raises(ValueError):
        holding_state(cyl, 5e5)


def test_project_state_applies_both_limits():
    cyl = reference_cylinders()[0]
    z = project_state(cyl, np.array([1.2, 3.0, -5e5, 30e6]))
    np.testing.assert_array_equal(z, [1.0, 0.0, 0.0, cyl.chambers.p_max])
    z = project_state(cyl, np.array([1.0, -3.0, 5e6, 5e6]))    # inward velocity is kept
    assert z[1] == -3.0


def test_valve_open_extends_a_held_cylinder():
    cyl = reference_cylinders()[0]
    z = holding_state(cyl, 3e4, pb=5e6)
    z[0] = 0.5                                              # spool open, piston held still
    dz, _ = actuator_derivative(cyl, z, 0.5, 0.3, 0.0)
    assert dz[2] > 0 and dz[3] < 0                          # A pressurises, B drains
