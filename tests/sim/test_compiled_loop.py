"""The compiled closed loop (vdcgen.sim.compiled_loop, closed_loop.c) records the same series as the
Python loop, to the last bit, on every shipped spec and through every path of a sample: contact,
pressure noise, the transmitters' lag, no delay and a longer one, fault injections and retunes
between the sensors and the step, progress chunks, a run stopped by a non-finite state."""
from __future__ import annotations

import ctypes
import dataclasses

import numpy as np
import pytest

from tests.conftest import REFERENCE_SPECS, SPECS
from vdcgen.sim import compiled_loop
from vdcgen.sim.loop import run
from vdcgen.sim.scenario import load_scenario, parse_scenario


def _both(spec, scenario, gen, progress_every=5.0):
    """(python record, compiled record, their infos, the compiled run's progress lines)."""
    lines: list[str] = []
    rec_py, info_py = run(spec, scenario, gen, lambda *_: None, progress_every=progress_every, loop="python")
    rec_c, info_c = run(spec, scenario, gen, lines.append, progress_every=progress_every, loop="c")
    assert info_py["loop"] == "python" and info_c["loop"].startswith("compiled")
    return rec_py, rec_c, info_py, info_c, lines


def _same(rec_py, rec_c):
    assert rec_py.keys() == rec_c.keys()
    differ = [k for k in rec_py if rec_py[k].shape != rec_c[k].shape
              or rec_py[k].tobytes() != rec_c[k].tobytes()]            # bit for bit: −0.0 and NaNs too
    assert not differ, f"series that differ: {differ}"


# a scenario per shipped spec that touches its environment (contact, its force path), shortened
CASES = {"hydraulic_2dof": ("collision-1s", 1.6), "crane_3dof": ("impedance-2-estimated-friction", 2.0),
         "serial_6dof": ("press-table", 2.2), "panda": ("press-table", 2.2),
         "timber_crane_4dof": ("log-press-estimated", 5.8)}


@pytest.mark.parametrize("spec", sorted(REFERENCE_SPECS), ids=lambda p: p.stem)
def test_every_shipped_spec_records_the_same_series(spec, tmp_path):
    assert set(CASES) == {p.stem for p in REFERENCE_SPECS}
    scen, duration = CASES[spec.stem]
    sc = dataclasses.replace(load_scenario(scen, spec), duration=duration)
    rec_py, rec_c, _, info, _ = _both(spec, sc, tmp_path, progress_every=0.4)
    _same(rec_py, rec_c)
    assert info["finite"] and len(rec_c["t"]) == round(duration / info["Ts"]) + 1
    assert np.abs(rec_c["F_env"]).max() > 0.0, "the case should touch its environment"


RIG = SPECS / "hydraulic_2dof.yaml"
LAG = """name: lag
path: [{duration: 0.3, delta: [0.0, -0.05]}]
duration: 0.4
surface: null
noise: true
force: estimated
plant: {sensors: {pressure_bandwidth: 30.0}}
"""


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_the_delay_queue_and_the_lag_are_the_python_loops(delay, tmp_path):
    sc = dataclasses.replace(parse_scenario(LAG), delay=delay)
    rec_py, rec_c, *_ = _both(RIG, sc, tmp_path)
    _same(rec_py, rec_c)
    assert not np.array_equal(rec_c["sensed_pa"], rec_c["pa"])          # the lag and the noise acted


@pytest.mark.parametrize("scen", ["faults/glitch-pa", "faults/dropout-q-5", "faults/retune-moderate"])
def test_injections_act_between_the_sensors_and_the_step(scen, tmp_path):
    sc = dataclasses.replace(load_scenario(scen, RIG), duration=5.2)
    rec_py, rec_c, _, info, lines = _both(RIG, sc, tmp_path, progress_every=1.0)
    _same(rec_py, rec_c)
    assert info["injections"], "the scenario injects something"
    assert len([ln for ln in lines if "real time" in ln]) == 5        # t = 1, 2, 3, 4, 5 s


def test_a_blown_up_plant_stops_both_loops_at_the_same_sample(tmp_path):
    """A contact far too stiff for the plant's step: the state becomes non-finite; both loops stop
    at the same sample and record the same series up to it."""
    sc = parse_scenario("name: blow\npath: [{duration: 0.5, delta: [0.0, -0.3]}]\nduration: 0.5\n"
                        "surface: -0.55\ncontact: {k: 1.0e+12, n: 1.0, damping: 0.0, mu: 0.0}\n"
                        "substep: 1.0e-3\nnoise: false\n")
    rec_py, rec_c, info_py, info_c, lines = _both(RIG, sc, tmp_path)
    _same(rec_py, rec_c)
    assert not info_py["finite"] and not info_c["finite"]
    assert any("non-finite state" in ln for ln in lines)


def test_report_sample_is_the_python_loops_test():
    for Ts in (0.003, 0.001, 0.002):
        for next_report in (5.0, 10.0, 0.4, 1.0):
            k = compiled_loop.report_sample(0, next_report, Ts, 10**6)
            assert k * Ts >= next_report and (k - 1) * Ts < next_report


def test_a_failed_call_names_the_function_and_the_sample(tmp_path, monkeypatch):
    """A nonzero flag of a generated function stops the compiled loop with an error naming the
    function and the sample (here plant_sample's pointer is libc's getpid: its result, the process
    id, is a nonzero flag; the extra arguments are ignored under the C calling convention)."""
    from vdcgen.harness.errors import CallError
    getpid = ctypes.cast(ctypes.CDLL(None).getpid, ctypes.c_void_p).value
    init = compiled_loop.ClosedLoop.__init__

    def failing(self, *a, **k):
        init(self, *a, **k)
        self.loop.sample.f = getpid
    monkeypatch.setattr(compiled_loop.ClosedLoop, "__init__", failing)
    with pytest.raises(CallError, match=r"^plant_sample returned error flag \d+ at sample 0 "):
        run(RIG, dataclasses.replace(parse_scenario(LAG), duration=0.1), tmp_path, lambda *_: None)


def test_a_report_time_that_is_not_finite_means_no_report():
    assert compiled_loop.report_sample(3, float("inf"), 0.003, 100) == 100
    assert compiled_loop.report_sample(3, float("nan"), 0.003, 100) == 100
