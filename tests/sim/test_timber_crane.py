"""The shipped timber crane (issue 21): a slew motor, a lift cylinder on pins, a jib cylinder
through a four-bar, a telescope and a passive two-axis grapple below {G}, in its own scenarios.
The targets: free-move tracks within 10 mm without oscillating; log-press reaches its force; in
slew-stop the grapple swings and the controller stays fault-free. And the compiled plant of this
machine is the Python plant (pinocchio.aba) at random states."""
from __future__ import annotations

import json

import numpy as np
import pytest

from vdcgen.sim.api import simulate

from ..conftest import SPECS

CRANE = SPECS / "timber_crane_4dof.yaml"
SWING = slice(4, 6)          # swing_x, swing_y: the passive joints, after the four controlled ones


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("crane")
    summaries = {}
    for sc in ("free-move", "log-press", "slew-stop"):
        simulate(CRANE, sc, out / sc, progress=lambda *_: None)
        summaries[sc] = (json.loads((out / sc / "summary.json").read_text()), np.load(out / sc / "timeseries.npz"))
    return summaries


def test_free_move_tracks_within_10_mm(runs):
    s, rec = runs["free-move"]
    assert s["controller_faults"] == 0 and s["unexplained_fault_samples"] == 0
    assert s["max_cartesian_error_m"] < 0.010
    assert not s["oscillating"]
    assert np.max(np.abs(rec["q"][:, SWING])) > 0.02                 # the grapple swings with the slew


def test_log_press_reaches_its_force(runs):
    s, rec = runs["log-press"]
    assert s["controller_faults"] == 0 and not s["oscillating"]
    assert s["contact_episodes"] == 1
    want = s["plateau_prediction_N"]                                 # the hold's (P-30) force
    assert want < -1900.0                                            # about Gf_d = -2000 N
    assert abs(s["steady_contact_force_N"] - want) < 0.05 * abs(want)


def test_slew_stop_swings_the_grapple_fault_free(runs):
    s, rec = runs["slew-stop"]
    assert s["controller_faults"] == 0 and s["unexplained_fault_samples"] == 0
    assert not s["oscillating"]
    swing = np.max(np.abs(rec["q"][:, SWING]), axis=0)
    assert swing[0] > 0.2                                            # swung about the boom's axis
    t = rec["t"]
    late = t > t[-1] - 2.0
    assert np.max(np.abs(rec["q"][late, 4])) < 0.2 * swing[0]       # and damped by the rotator's brake


def test_compiled_plant_is_the_python_plant(tmp_path):
    """The crane's compiled plant (motor, pins, four-bar, passive joints, the grapple's touch
    point) against the Python plant (pinocchio.aba + the numpy laws) at random states: ≤ 1e-8."""
    import casadi as ca

    from vdcgen.model import Model
    from vdcgen.plant import Plant, plant_params_from_spec
    from vdcgen.plant.compiled import plant_functions
    from vdcgen.spec import load_spec
    spec = load_spec(CRANE)
    params = plant_params_from_spec(spec, {"contact": {"k": 1.0e5, "point": [0.0, 0.0, -1.5],
                                                       "normal": [0.0, 0.0, 1.0]}})
    plant = Plant(Model(spec, whole=True), params)
    f, _, out = plant_functions(plant, 1e-4, 1)
    rng = np.random.default_rng(0)
    y0 = plant.rest_state(np.array([0.3, 0.5, -1.2, 0.6, 0.1, -0.9]))
    for _ in range(5):
        y = y0 + rng.normal(scale=1e-2, size=y0.size) * np.maximum(np.abs(y0), 1.0)
        u = rng.uniform(-1, 1, plant.n)
        want = plant.derivative(y, u)
        got = np.array(f(y, u)).ravel()
        assert np.allclose(got, want, rtol=1e-8, atol=1e-8 * np.max(np.abs(want)))
        F_c = np.array(out(y, u)[2]).ravel()
        assert np.allclose(F_c, plant.outputs(y, u)[2], rtol=1e-9, atol=1e-9)
