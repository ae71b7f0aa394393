"""bench/agreement.py's cases and variants (its run is a benchmark, not a test): which scenarios
it takes, and that a variant's gains and delay reach the controller's spec and the loop as
simulate's preflight builds them (nothing compiled)."""
import json
import subprocess

import numpy as np
import pytest

from bench import agreement as A
from vdcgen.resources import SPECS_DIR
from vdcgen.sim.preflight import prepare
from vdcgen.sim.scenario import load_scenario
from vdcgen.spec import load_spec


def test_cases_cover_the_shipped_specs_without_faults_or_soak():
    todo = A.cases()
    assert {c.spec for c in todo} == {p.stem for p in SPECS_DIR.glob("*.yaml")}
    assert not [c for c in todo if "/" in c.scenario or c.scenario == "soak"]
    assert {c.variant for c in todo} == set(A.VARIANTS)
    rig = {c.scenario for c in todo if c.spec == "hydraulic_2dof"}
    assert {"free-space", "impedance-2", "impedance-2-estimated", "collision-1s"} <= rig
    assert "press-table" not in rig                       # serial_6dof's own, a 6-D start
    with_machines = A.cases(with_bench_machines=True)
    assert {c.scenario for c in with_machines if c.spec == "excavator_3dof"} == {"free-move", "ground-press"}


def _setup(spec, scenario, variant, tmp_path):
    spec_file = SPECS_DIR / f"{spec}.yaml"
    case = next(c for c in A.cases([spec], [scenario], [variant]))
    return prepare(spec_file, load_scenario(A.variant_scenario(case, tmp_path)), tmp_path / "specs"), load_spec(spec_file)


def _k(spec, name):
    return next(a for a in spec.actuators if a.name == name).control


@pytest.mark.parametrize("variant,f", list(A.GAIN_FACTORS.items()))
def test_gain_variant_scales_K_and_the_force_loop_on_the_rig(variant, f, tmp_path):
    setup, spec = _setup("hydraulic_2dof", "impedance-2", variant, tmp_path)
    c = setup.controller_spec
    assert np.allclose(c.control.default.K, f * np.asarray(spec.control.default.K))
    for name in ("lift_cylinder", "tilt_cylinder"):
        assert _k(c, name).k_x == pytest.approx(f * _k(spec, name).k_x)
        assert _k(c, name).k_f == pytest.approx(f * _k(spec, name).k_f)
        assert _k(c, name).rho_friction == _k(spec, name).rho_friction     # the rest as the spec's
    assert c.contact.force_filter.type == "ramp"          # the scenario's own override kept
    assert setup.scenario.delay == 1


def test_gain_variant_scales_a_bandwidth_and_a_motor(tmp_path):
    setup, spec = _setup("timber_crane_4dof", "free-move", "gains×0.3", tmp_path)
    c = setup.controller_spec
    assert c.control.default.bandwidth == pytest.approx(0.3 * spec.control.default.bandwidth)
    assert _k(c, "slew_motor").k_x == pytest.approx(0.3 * _k(spec, "slew_motor").k_x)
    assert _k(c, "telescope_cylinder").k_f == pytest.approx(0.3 * _k(spec, "telescope_cylinder").k_f)


@pytest.mark.parametrize("variant,d", list(A.DELAYS.items()))
def test_delay_variant(variant, d, tmp_path):
    setup, spec = _setup("crane_3dof", "free-space", variant, tmp_path)
    assert setup.scenario.delay == d
    assert np.allclose(setup.controller_spec.control.default.K, spec.control.default.K)


def _done(stdout, code=0):
    return subprocess.CompletedProcess([], code, stdout=stdout, stderr="")


def test_check_verdict_never_approves_what_was_not_evaluated():
    report = {"ok": False, "items": [{"name": "closed_loop", "holds": True, "evaluated": False}]}
    assert A.check_verdict(_done(json.dumps(report), 1))["verdict"] == "not checked"
    report["items"][0]["evaluated"] = True
    assert A.check_verdict(_done(json.dumps(report)))["verdict"] == "holds"
    assert A.check_verdict(_done("Traceback ...", 2))["verdict"] == "error"
