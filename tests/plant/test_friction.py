import numpy as np
import pytest

from vdcgen.plant import LuGreFriction, PlantFriction, friction_force
from vdcgen.plant.friction import lugre_force, lugre_state_derivative, stribeck_curve

from .helpers import rk4


def test_defaults_are_the_reference_rig():
    f = PlantFriction()
    assert (f.coulomb, f.viscous) == (1500.0, 5000.0)
    assert f.static > f.coulomb


def test_odd_and_zero_at_rest():
    f = PlantFriction()
    v = np.linspace(-0.5, 0.5, 2001)
    np.testing.assert_allclose(friction_force(f, -v), -friction_force(f, v), atol=1e-9)
    assert friction_force(f, 0.0) == 0.0


def test_approaches_coulomb_plus_viscous_at_speed():
    f = PlantFriction()
    for v in (0.1, 0.3, 1.0):
        assert friction_force(f, v) == pytest.approx(f.coulomb + f.viscous * v, rel=1e-9)
        assert friction_force(f, -v) == pytest.approx(-(f.coulomb + f.viscous * v), rel=1e-9)


def test_stribeck_peak_at_low_speed_and_smooth_through_zero():
    f = PlantFriction()
    v = np.linspace(0.0, 0.1, 10001)
    force = friction_force(f, v)
    assert force.max() > f.coulomb + 0.25 * (f.static - f.coulomb)   # a real Stribeck hump
    assert force.max() < f.static + f.viscous * 0.1
    # smooth: the slope at 0 is finite, Fs/v_eps + Fv
    h = 1e-7
    slope = (friction_force(f, h) - friction_force(f, -h)) / (2 * h)
    assert slope == pytest.approx(f.static / f.smoothing_velocity + f.viscous, rel=1e-6)


def test_lugre_steady_state_follows_the_stribeck_curve():
    f = LuGreFriction()
    for v in (0.002, 0.02, 0.2, -0.05):
        z = np.sign(v) * stribeck_curve(f, v) / f.sigma0            # steady bristle deflection
        assert lugre_state_derivative(f, z, v) == pytest.approx(0.0, abs=1e-12)
        assert lugre_force(f, z, v) == pytest.approx(np.sign(v) * stribeck_curve(f, v) + f.viscous * v, rel=1e-6)
    # and it is reached from rest (time constant g/(σ0 |v|) = 0.75 ms at 0.2 m/s)
    z = rk4(lambda z: lugre_state_derivative(f, z, 0.2), np.array(0.0), 1e-5, 1500)[-1]
    assert lugre_force(f, z, 0.2) == pytest.approx(f.coulomb + f.viscous * 0.2, rel=1e-6)


def test_friction_only_dissipates():
    """v F(v) ≥ 0 for every velocity: the piston friction never feeds power into the machine."""
    f = PlantFriction()
    v = np.concatenate([-np.logspace(-8, 1, 400), [0.0], np.logspace(-8, 1, 400)])
    assert np.all(v * friction_force(f, v) >= 0.0)
    g = stribeck_curve(f, np.array([0.0, 10.0]))
    assert g == pytest.approx([f.static, f.coulomb])            # Fs at rest, Fc at speed (E-18)
