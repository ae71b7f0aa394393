"""The loop's pre-sampled reference (Scenario.desired_series, desired_force_series) equals the
per-sample evaluation (Scenario.desired, desired_force: the oracle) to the last bit, on every
shipped scenario bound to the shipped specs its task fits: translations, holds, repeats, SO(3)
geodesic segments (E-35), force paths."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vdcgen.errors import SpecError
from vdcgen.sim import preflight
from vdcgen.sim.scenario import load_scenario, scenario_dirs, scenario_names
from vdcgen.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted((ROOT / "specs").glob("*.yaml"))


def _bound(spec_file):
    spec = load_spec(spec_file)
    for name in scenario_names(scenario_dirs(spec_file)):
        sc = load_scenario(name, spec_file)
        try:
            yield name, preflight.bind(sc, spec), spec
        except SpecError:                 # written for another task (its start has other axes)
            continue


@pytest.mark.parametrize("spec_file", SPECS, ids=[p.stem for p in SPECS])
def test_pre_sampled_reference_equals_the_per_sample_one_exactly(spec_file):
    kinds, n = set(), 0
    for name, sc, spec in _bound(spec_file):
        Ts = spec.sample_time
        times = np.arange(int(round(sc.duration / Ts)) + 1) * Ts
        chi, dchi, ddchi = sc.desired_series(times)
        f_d = np.asarray(spec.impedance.f_d, float)
        fd = sc.desired_force_series(times, f_d)
        per = [sc.desired(t) for t in times.tolist()]
        for k, got in enumerate((chi, dchi, ddchi)):
            assert np.array_equal(got, np.array([p[k] for p in per])), (name, k)
        assert np.array_equal(fd, np.array([sc.desired_force(t, f_d) for t in times.tolist()])), name
        n += 1
        kinds |= {"hold" if np.array_equal(s.start, s.end) else "move" for s in sc.segments}
        kinds |= {"orientation"} if sc.segments and sc.segments[0].R0 is not None else set()
        kinds |= {"force path"} if sc.segments and sc.segments[0].f0 is not None else set()
        kinds |= {"repeat"} if name == "soak" and len(sc.segments) == 7 * 4 else set()   # `repeat: 7` of 4
        kinds |= {"after the path"} if times[-1] >= sc.path_length else set()
    assert n, f"no shipped scenario binds to {spec_file.name}"
    if spec_file.stem in ("serial_6dof", "panda"):
        assert {"orientation", "hold", "move"} <= kinds
    if spec_file.stem == "serial_6dof":
        assert "force path" in kinds
    if spec_file.stem == "hydraulic_2dof":
        assert {"repeat", "hold", "move", "after the path"} <= kinds
