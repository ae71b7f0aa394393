import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vdcgen.plant import project_state
from vdcgen.plant.chambers import hydraulic_stiffness
from vdcgen.plant.stiffness import LumpedLoad, cylinder_mass_derivative, eigenvalues, steady_state

from .helpers import reference_cylinders, rk4

# Equivalent piston masses and loads of the reference boom at the start pose (θ ≈ 35.9°, −99.8°):
# joint inertia M_ii / J_x² and gravity torque / J_x (see docs/plant.md).
TILT = LumpedLoad(mass=14320.0, force=11497.0)


def test_closed_valve_pair_is_the_hydraulic_spring():
    cyl = reference_cylinders({"friction": {"coulomb": 0, "static": 0, "viscous": 0},
                               "hydraulics": {"leakage": 0}})[1]
    load = LumpedLoad(mass=800.0, force=1e4)
    ev, z = eigenvalues(cyl, load, 0.3)
    w = np.sqrt(hydraulic_stiffness(cyl.chambers, 0.3) / load.mass)
    osc = ev[np.abs(ev.imag) > 1.0]
    wn = 2 * np.pi * cyl.valve.spool_frequency
    mech = osc[np.abs(np.abs(osc) - wn) > 1.0]
    assert mech.real == pytest.approx([0.0, 0.0], abs=1e-3)
    np.testing.assert_allclose(np.sort(np.abs(mech.imag)), [w, w], rtol=1e-5)
    spool = osc[np.abs(np.abs(osc) - wn) <= 1.0]
    np.testing.assert_allclose(np.abs(spool), [wn, wn], rtol=1e-6)


def test_reference_stiffness_is_moderate():
    cyl = reference_cylinders()[1]
    worst = 0.0
    for u in (0.0, 0.3, 1.0, -1.0):
        ev, z = eigenvalues(cyl, TILT, 0.33, u)
        assert np.all(ev.real < 1e-2)        # two zero modes (closed chambers) up to round-off
        worst = max(worst, np.abs(ev).max())
    assert 250.0 < worst < 2000.0


def test_open_valve_steady_state_moves_at_constant_speed():
    cyl = reference_cylinders()[1]
    z = steady_state(cyl, TILT, 0.33, 0.5)
    assert z[5] > 0.1
    np.testing.assert_allclose(cylinder_mass_derivative(cyl, TILT, z, 0.5)[1:], [0, 0, 0, z[5], 0], atol=1e-3)


def test_rk4_at_0p2_ms_matches_a_tight_implicit_solution():
    # the recommended integrator (fixed-step RK4, 0.2 ms, projection after each step) against a
    # tight Radau solution, over a valve step 0 → 0.6 → −0.3 of the tilt cylinder on its load
    cyl = reference_cylinders()[1]
    z0 = steady_state(cyl, TILT, 0.33, 0.0)
    h, per = 2e-4, 750                                    # two segments of 0.15 s
    z, rk, ref = z0.copy(), [z0], [z0]
    zr = z0.copy()
    for u in (0.6, -0.3):
        f = lambda y: cylinder_mass_derivative(cyl, TILT, y, u)  # noqa: E731
        seg = rk4(f, z, h, per, lambda y: np.concatenate([project_state(cyl, y[:4]), y[4:]]))
        rk.extend(seg[1:])
        z = seg[-1]
        sol = solve_ivp(lambda t, y: f(y), (0, per * h), zr, method="Radau", rtol=1e-9,
                        atol=[1e-9, 1e-7, 1e-2, 1e-2, 1e-10, 1e-10], t_eval=np.arange(1, per + 1) * h)
        ref.extend(sol.y.T)
        zr = sol.y[:, -1]
    rk, ref = np.array(rk), np.array(ref)
    assert np.ptp(ref[:, 4]) > 0.02                               # the piston really moves
    assert np.max(np.abs(rk[:, 2:4] - ref[:, 2:4])) < 2e3         # Pa (of ~10 MPa)
    assert np.max(np.abs(rk[:, 4] - ref[:, 4])) < 1e-6            # m
