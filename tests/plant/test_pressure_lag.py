"""The pressure transmitters' bandwidth (`sensors.pressure_bandwidth`): the first-order lag against
scipy's lsim of 1/(τ s + 1) (which interpolates its input linearly between samples, as the lag
assumes), in the closed loop against the run's own true pressures, and its bad values."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from vdcgen.errors import SpecError
from vdcgen.plant.params import plant_params_from_spec
from vdcgen.plant.sensors import SensorParams, pressure_lag
from vdcgen.sim.loop import run
from vdcgen.sim.scenario import parse_scenario

from .helpers import reference_spec

SPEC = Path(__file__).resolve().parents[2] / "specs" / "hydraulic_2dof.yaml"
TS = 3e-3


def lsim_lag(p: np.ndarray, bandwidth: float, Ts: float = TS) -> np.ndarray:
    """The oracle: scipy's continuous first-order lag driven by p (samples × channels), from rest at p[0]."""
    tau = 1.0 / (2 * np.pi * bandwidth)
    t = np.arange(len(p)) * Ts
    sys = signal.lti([1.0], [tau, 1.0])
    return np.stack([signal.lsim(sys, p[:, i], t, X0=[p[0, i] * tau])[1] for i in range(p.shape[1])], axis=1)


@pytest.mark.parametrize("bandwidth", [0.5, 20.0, 50.0, 300.0])
def test_lag_is_the_continuous_first_order_lag(bandwidth):
    rng = np.random.default_rng(3)
    t = np.arange(400) * TS
    p = np.stack([10e6 + 3e6 * np.sin(2 * np.pi * 7 * t), 2e6 + rng.normal(0, 1e5, t.size)], axis=1)
    lag = pressure_lag(SensorParams(pressure_bandwidth=bandwidth), TS)
    out = np.zeros(2)
    got = np.array([lag(pk, out).copy() for pk in p])
    np.testing.assert_allclose(got, lsim_lag(p, bandwidth), rtol=1e-9, atol=1e-3)


def test_no_bandwidth_is_no_lag_and_a_slow_one_barely_moves():
    assert pressure_lag(SensorParams(), TS) is None
    lag = pressure_lag(SensorParams(pressure_bandwidth=1e-9), TS)
    out = np.zeros(1)
    lag(np.array([1e6]), out)
    lag(np.array([2e6]), out)
    assert out[0] == pytest.approx(1e6, abs=1e-3)          # c ≈ r/2, not 1 (expm1)
    fast = pressure_lag(SensorParams(pressure_bandwidth=1e9), TS)
    fast(np.array([1e6]), out)
    assert fast(np.array([2e6]), out)[0] == pytest.approx(2e6, rel=1e-6)


def test_bad_bandwidth_is_an_override_error():
    with pytest.raises(SpecError) as e:
        plant_params_from_spec(reference_spec(), {"sensors": {"pressure_bandwidth": -5.0}})
    assert e.value.path == "sensors.pressure_bandwidth" and "non-negative" in e.value.expected


SCENARIO = """name: lag
path: [{duration: 0.3, delta: [0.0, -0.05]}]
duration: 0.3
surface: null
noise: false
force: estimated
plant: {sensors: {pressure_bandwidth: 30.0}}
"""


def test_the_loop_reads_the_lagged_pressures(tmp_path):
    rec, _ = run(SPEC, parse_scenario(SCENARIO), tmp_path, lambda *_: None)
    for side in ("pa", "pb"):
        true, read = rec[side], rec[f"sensed_{side}"]
        np.testing.assert_allclose(read, lsim_lag(true, 30.0), rtol=1e-9, atol=1.0)
        assert np.max(np.abs(read - true)) > 1e3            # the lag shows while the boom moves


@pytest.mark.parametrize("plant, path", [
    ("{sensors: {pressure_bandwidth: -5.0}}", "plant.sensors.pressure_bandwidth"),
    ("{sensors: {pressure_bandwidth: .inf}}", "plant.sensors.pressure_bandwidth"),
    ("{sensors: {seed: 3}}", "plant.sensors.seed"),
    ("{sensors: {pressure_noise: 0.0}}", "plant.sensors.pressure_noise"),
    ("{contact: {k: 1.0}}", "plant.contact"),
])
def test_cli_rejects_bad_sensor_overrides_with_exit_2(tmp_path, capsys, plant, path):
    from vdcgen.cli import main
    bad = tmp_path / "bad.yaml"
    bad.write_text(SCENARIO.replace("{sensors: {pressure_bandwidth: 30.0}}", plant))
    assert main(["simulate", str(SPEC), "--scenario", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.yaml" in err[0] and path in err[0] and "Traceback" not in err[0]
