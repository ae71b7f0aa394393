"""Issue 20 in the closed loop: shipped fault scenarios (specs/scenarios/faults/) on the rig against
their fault-free twins (the same scenario without `sensor_faults`), compiled plant and emitted step.

- a glitch of one sample is held (status), never faulted, and moves no valve by more than 0.1;
- a 50-sample dropout while pressing faults, the command is exactly 0 meanwhile, then ramps in from
  0 (docs/c-api.md, Recovery) and the run ends within 5 mm and 10 % of peak force of its twin;
- the slew limit holds on every fault-free pair of samples of every run.
"""
import json

import numpy as np
import pytest
import yaml

from vdcgen.controller.fault import BIT
from vdcgen.controller.params import default_params, param_layout
from vdcgen.controller.step import STATUS
from vdcgen.resources import FAULT_SCENARIOS_DIR, SPECS_DIR
from vdcgen.sim.api import _simulate
from vdcgen.spec import load_spec
from vdcgen.model import Model

RIG = SPECS_DIR / "hydraulic_2dof.yaml"
CASES = ("glitch-force-free", "glitch-pa", "dropout-q-50")
HELD = sum(b for k, b in STATUS.items() if k.endswith("_held"))


def _run(text: str, out):
    sc = out.parent / f"{out.name}.yaml"
    sc.write_text(text)
    _simulate(RIG, str(sc), out, lambda *a: None, plots=False)
    with np.load(out / "timeseries.npz") as z:
        rec = dict(z)
    return rec, json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("faults")
    out = {}
    for name in CASES:
        text = (FAULT_SCENARIOS_DIR / f"{name}.yaml").read_text()
        twin = yaml.safe_load(text)
        twin.pop("sensor_faults")
        out[name] = (_run(text, tmp / name), _run(yaml.safe_dump(twin), tmp / f"{name}-twin"))
    return out


def _model(s):
    return Model(load_spec(s["controller_spec"]))


@pytest.mark.parametrize("name", ["glitch-force-free", "glitch-pa"])
def test_one_glitch_is_held_and_moves_no_valve(runs, name):
    (rec, s), _ = runs[name]
    ev = s["injections"][0]
    k0 = ev["first_sample"]
    assert s["controller_faults"] == 0 and ev["faulted_samples"] == 0
    assert int(rec["status"][k0]) & HELD
    du = np.abs(np.diff(rec["u"], axis=0))
    assert du[k0 - 1:k0 + 1].max() <= 0.1, du[k0 - 1:k0 + 1]       # the glitch's sample and the one after
    assert ev["du_sample_after"]["max"] <= 0.1


def test_a_dropout_while_pressing_recovers_bumplessly(runs):
    (rec, s), (twin, ts) = runs["dropout-q-50"]
    ev = s["injections"][0]
    k0, k1 = ev["first_sample"], ev["first_sample"] + ev["samples"]
    model = _model(s)
    lay, P = param_layout(model), default_params(model)
    N, T_r = int(P[lay["hold_samples"]][0]), float(P[lay["recovery_time"]][0])
    Ts = model.spec.sample_time
    fault = rec["fault"].astype(np.int64)
    assert np.all(fault[k0 + N:k1] & BIT["SENSOR_NONFINITE"]) and np.all(fault[:k0 + N] == 0)
    assert np.all(fault[k1:] == 0)
    assert np.all(rec["u"][k0 + N:k1] == 0.0)                     # the fail-safe command
    ramp = int(np.ceil(T_r / Ts))
    level = np.minimum(1.0, np.arange(ramp + 5) * Ts / T_r)      # λ of the first good samples (E-45)
    assert np.all(np.abs(rec["u"][k1:k1 + ramp + 5]) <= level[:, None] + 1e-12)
    assert np.all(rec["status"][k1:k1 + ramp - 1].astype(np.int64) & STATUS["recovering"])
    diff = np.linalg.norm(rec["e"][:, :2] - twin["e"][:, :2], axis=1).max()
    assert diff <= 5e-3, diff
    assert abs(s["peak_contact_force_N"] / ts["peak_contact_force_N"] - 1) <= 0.10


def test_the_slew_limit_holds_in_every_run(runs):
    for name, ((rec, s), (twin, _)) in runs.items():
        model = _model(s)
        lay, P = param_layout(model), default_params(model)
        limit = np.array([P[lay[f"{j.name}.slew"]][0] for j in model.joints]) * model.spec.sample_time
        for r in (rec, twin):
            ok = (r["fault"][1:] == 0) & (r["fault"][:-1] == 0)
            du = np.abs(np.diff(r["u"], axis=0))[ok]
            assert np.all(du <= limit + 1e-12), (name, du.max(axis=0), limit)
        assert not np.any(twin["status"].astype(np.int64) & HELD), name    # no false holds in a fault-free run
