"""The closed loop with a hydraulic motor on the rig's lift (tests/plant/helpers.py: motor_spec_text):
the compiled controller with the plant's motor (E-54). At rest the command it asks of the motor
is what the plant's motor delivers; the compiled and the Python plant give the same loop; the
records and figures carry the motor among the hydraulic actuators."""
from __future__ import annotations

import dataclasses

import numpy as np

from vdcgen.sim.loop import run
from vdcgen.sim.plots import plot_hydraulics
from vdcgen.sim.scenario import load_scenario

from ..plant.helpers import motor_spec_text


def _quiet(*_):
    pass


def test_the_loop_with_a_motor(tmp_path):
    spec = tmp_path / "motor_2dof.yaml"
    spec.write_text(motor_spec_text().replace("name: hydraulic_2dof", "name: motor_2dof"))
    sc = dataclasses.replace(load_scenario("free-space"), duration=0.3, noise=False)
    rc, info = run(spec, sc, tmp_path / "gen", _quiet, backend="c")
    rp, _ = run(spec, sc, tmp_path / "gen", _quiet, backend="python")
    assert info["hydraulic"] == ["lift_motor", "tilt_cylinder"] and info["efforts"][0] == ["τ_m", "N m"]
    assert info["effort_limits"] == [None, None]
    # at rest: the motor holds gravity, τ_m = τ_g / r, and the controller asks for what it delivers
    assert rc["f_p"][0, 0] == rc["effort"][0, 0] == rc["pa"][0, 0] * 1e-5 - rc["pb"][0, 0] * 1e-5
    np.testing.assert_allclose(rc["f_pr"][0], rc["f_p"][0], rtol=1e-4)
    np.testing.assert_array_equal(rc["sensed_pa"][0], rc["pa"][0])
    assert np.max(np.abs(rc["p"] - rp["p"])) < 1e-9
    assert np.max(np.abs(rc["u"] - rp["u"])) < 1e-6
    assert plot_hydraulics(rc, info, tmp_path).stat().st_size > 10_000
