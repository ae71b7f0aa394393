"""Closed-loop simulation: scenarios, a short collision run, step halving, plant passivity, no NaN."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import vdcgen
from vdcgen.errors import SpecError
from vdcgen.plant import plant_params_from_spec
from vdcgen.sim.loop import run
from vdcgen.sim.plant_model import Plant
from vdcgen.sim.scenario import list_scenarios, load_scenario, parse_scenario
from vdcgen.sim.summary import analyse

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "hydraulic_2dof.yaml"
EXPECTED = {"free-space", "collision-1s", "collision-3s", "collision-5s", "impedance-1",
            "impedance-2", "impedance-3", "soak"}


def test_all_scenarios_parse():
    assert EXPECTED <= set(list_scenarios())
    for name in EXPECTED:
        sc = load_scenario(name)
        chi, dchi, _ = sc.desired(0.0)
        assert np.allclose(chi, [2.0, -0.5]) and np.allclose(dchi, 0)
    c1 = load_scenario("collision-1s")
    assert np.allclose(c1.desired(1.0)[0], [2.0, -1.0]) and c1.surface == -0.75
    imp = load_scenario("impedance-3")
    assert np.allclose(imp.desired(9.0)[0], [2.5, -0.5]) and imp.surface == -0.894


@pytest.mark.parametrize("text, path", [
    ("name: a\npath: [{duration: 1}]\nsurfce: 1\n", "surfce"),
    ("name: a\npath: [{duration: -1}]\n", "path[0].duration"),
    ("name: a\npath: [{duration: 1, to: [1]}]\n", "path[0].to"),
    ("name: a\n", "path"),
    ("name: a\npath: [{duration: 1}]\nforce: psychic\n", "force"),
])
def test_bad_scenario_is_a_clear_error(text, path):
    with pytest.raises(SpecError) as e:
        parse_scenario(text, "bad.yaml")
    assert e.value.path == path and e.value.file == "bad.yaml"


@pytest.fixture(scope="module")
def gen(tmp_path_factory):
    return tmp_path_factory.mktemp("gen")


def _quiet(*_):
    pass


def test_short_collision_is_finite_and_sensible(gen):
    sc = dataclasses.replace(load_scenario("collision-1s"), duration=1.0)
    rec, info = run(SPEC, sc, gen, _quiet)
    s = analyse(rec, info, sc)
    assert s["finite"]
    assert s["first_contact_s"] is not None and 0.3 < s["first_contact_s"] < 0.8
    assert -1.5 < s["collision_speed_mps"] < -0.05          # moving down at contact
    assert -30e3 < s["peak_contact_force_N"] < 0            # pressing, but not absurdly
    assert s["max_valve_command"] <= 1.0 + 1e-12
    lo, hi = s["pressure_range_Pa"]
    assert 0.0 <= lo and hi <= 20.0e6 + 1                   # chamber limits [p_R − 1 MPa, p_S + 1 MPa]
    assert s["max_x_error_m"] < 0.05
    assert s["max_y_error_free_m"] < 0.05


def test_step_halving_converges(gen):
    base = parse_scenario("name: halving\npath: [{duration: 0.6, delta: [0.0, -0.1]}]\n"
                          "duration: 0.6\nsurface: null\nnoise: false\nforce: measured\n")
    recs = []
    for h in (2.5e-4, 1.25e-4):
        recs.append(run(SPEC, dataclasses.replace(base, substep=h), gen, _quiet)[0])
    dp = np.max(np.abs(recs[0]["p"] - recs[1]["p"]))
    dpa = np.max(np.abs(recs[0]["pa"] - recs[1]["pa"]))
    assert dp < 1e-4          # < 0.1 mm of tool path over 0.6 s closed loop
    assert dpa < 5e4          # < 50 kPa


def test_plant_alone_is_passive():
    model = vdcgen.load(SPEC)
    plant = Plant(model, plant_params_from_spec(model.spec, {}))
    y = plant.rest_state(np.radians([35.9, -99.8]))
    y[2:4] = [0.05, -0.08]                      # a kick: joint velocities, valves closed
    u = np.zeros(2)
    e0 = plant.energy(y)["total"]
    es = [e0]
    for _ in range(100):                        # 0.3 s
        y = plant.rk4(y, u, 2.5e-4, 12)
        es.append(plant.energy(y)["total"])
    es = np.array(es)
    assert np.all(np.isfinite(es))
    assert np.max(np.diff(es)) <= 1e-6 * abs(e0) + 1e-3   # never grows (up to integration error)
    assert es[-1] < es[0]                                   # friction and leakage dissipate


def test_noisy_run_has_no_nan(gen):
    sc = dataclasses.replace(load_scenario("soak"), duration=0.9, seed=3)
    assert sc.noise
    rec, info = run(SPEC, sc, gen, _quiet)
    assert info["finite"] and len(rec["t"]) == 301
    for k, v in rec.items():
        assert np.all(np.isfinite(v)), k
