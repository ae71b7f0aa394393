"""Oscillation in the summary (issue 11, item 2): the detector on signals of known content, and on a
real pair of short runs, one stable and one with the force filter off on a stiff surface."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from vdcgen import cli
from vdcgen.sim import oscillation as osc
from vdcgen.sim.tables import oscillation_cell as _oscillation_cell
from vdcgen.sim.loop import run
from vdcgen.sim.scenario import Segment, parse_scenario
from vdcgen.sim.summary import analyse

SPEC = Path(__file__).resolve().parents[2] / "specs" / "hydraulic_2dof.yaml"
TS = 3e-3
T = np.arange(0.0, 4.0, TS)
ALL = np.ones(len(T), bool)


def valves(*columns) -> np.ndarray:
    return np.column_stack(columns)


def detect(u, force=None, valve_ok=ALL, force_ok=None):
    force = np.zeros(len(T)) if force is None else force
    return osc.detect(TS, u, force, valve_ok, ALL if force_ok is None else force_ok)


def sine(amplitude, hz, t=T):
    return amplitude * np.sin(2 * np.pi * hz * t + 0.3)


@pytest.mark.parametrize("hz, lo, hi", [(2.4, 0.70, 0.85), (5.0, 0.92, 1.0), (12.0, 0.92, 1.0),
                                         (30.0, 0.92, 1.0), (120.0, 0.92, 1.0)])
def test_a_sinusoid_in_the_band_sustains_its_rms(hz, lo, hi):
    """A/√2 within the 0.25 s window's ripple above 4 Hz; at the boom's 2.4 Hz mode the zero-phase
    high-pass passes 0.81 of the amplitude."""
    amplitude = 0.2
    s = detect(valves(sine(amplitude, hz)))
    assert lo < s["valve_hf_rms"] / (amplitude / np.sqrt(2)) < hi
    assert s["oscillating"] and s["oscillation_hz"] == pytest.approx(hz, abs=0.5)


def test_a_sinusoid_below_the_threshold_or_below_the_band_is_not_oscillation():
    small = detect(valves(sine(0.6 * osc.VALVE_THRESHOLD * np.sqrt(2), 30.0)))
    assert not small["oscillating"] and small["valve_hf_rms"] == pytest.approx(0.6 * osc.VALVE_THRESHOLD, rel=0.08)
    slow = detect(valves(sine(0.8, 0.5)))                     # motion, not oscillation
    assert not slow["oscillating"] and slow["valve_hf_rms"] < 0.01 and slow["oscillation_hz"] is None


def test_a_steady_30_hz_oscillation_in_all_three_valves_is_flagged():
    """The issue's 3-DOF case: check says all hold, simulate shows 30 Hz in every valve."""
    s = detect(valves(*(sine(a, 30.0) + 0.1 for a in (0.3, 0.2, 0.1))))
    assert s["oscillating"] and s["oscillation_hz"] == pytest.approx(30.0, abs=0.5)
    assert all(lv > osc.VALVE_THRESHOLD for lv in s["valve_hf_rms_each"]) and len(s["valve_hf_rms_each"]) == 3


def test_a_decaying_transient_is_not_sustained():
    """An impact ring: 15 Hz, full command, 0.1 s decay, at t = 1 s."""
    tt = np.clip(T - 1.0, 0.0, None)
    ring = np.where(T >= 1.0, np.exp(-tt / 0.1) * np.sin(2 * np.pi * 15 * tt), 0.0)
    s = detect(valves(ring))
    assert np.max(np.abs(osc.high_pass(ring, TS))) > 0.8                 # the peak is in the band
    assert not s["oscillating"] and s["valve_hf_rms"] < 0.2 * osc.VALVE_THRESHOLD


@pytest.mark.parametrize("sigma, flagged", [(0.005, False), (0.2, True)])
def test_noise_sustains_its_rms_in_the_band(sigma, flagged):
    x = np.random.default_rng(0).normal(0.0, sigma, len(T))
    s = detect(valves(x))
    in_band = 1.0 - 2 * osc.F_LO * TS                          # white noise: share of 0 ... Nyquist above F_LO
    assert 0.85 * sigma * np.sqrt(in_band) < s["valve_hf_rms"] < 1.01 * sigma
    assert s["oscillating"] is flagged


def test_a_one_second_full_stroke_move_is_not_oscillation():
    tau = np.clip(T - 1.0, 0.0, 1.0)
    u = 30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4 / 1.0          # the quintic's velocity, peak 1.875
    s = detect(valves(u / u.max()))
    assert not s["oscillating"] and s["valve_hf_rms"] < 0.01


def test_force_oscillation_in_contact():
    press = -2700.0 + np.zeros(len(T))
    loud = detect(valves(np.zeros(len(T))), press + sine(1.5 * osc.FORCE_THRESHOLD_N * np.sqrt(2), 12.0))
    quiet = detect(valves(np.zeros(len(T))), press + sine(0.5 * osc.FORCE_THRESHOLD_N * np.sqrt(2), 12.0))
    assert loud["oscillating"] and loud["oscillation_hz"] == pytest.approx(12.0, abs=0.5)
    assert loud["force_hf_rms_N"] == pytest.approx(1.5 * osc.FORCE_THRESHOLD_N, rel=0.08)
    assert not quiet["oscillating"] and quiet["valve_hf_rms"] == 0.0


def test_touch_down_and_lift_off_are_not_force_oscillation():
    """A force step at touch-down (1 s) and back at lift-off (3 s): the filter rings on both sides of
    each step, and settled_contact leaves both out."""
    contact = (T >= 1.0) & (T < 3.0)
    force = np.where(contact, -2700.0, 0.0)
    eps = [(int(np.argmax(contact)), int(len(T) - 1 - np.argmax(contact[::-1])))]
    ok = osc.settled_contact(T, eps)
    assert not ok[T < 1.5].any() and not ok[T > 3.0 - osc.PRE].any() and ok[(T > 1.6) & (T < 2.7)].all()
    s = detect(valves(np.zeros(len(T))), force, force_ok=ok)
    assert not s["oscillating"] and s["force_hf_rms_N"] < 0.1 * osc.FORCE_THRESHOLD_N
    unmasked = detect(valves(np.zeros(len(T))), force, force_ok=contact)
    assert unmasked["force_hf_rms_N"] > 2 * s["force_hf_rms_N"]           # what the mask removes


def test_only_measured_samples_count():
    u = valves(np.where(T < 1.5, sine(0.5, 30.0), 0.0))
    assert detect(u)["oscillating"]
    assert not detect(u, valve_ok=T >= 1.6)["oscillating"]
    gaps = detect(valves(sine(0.5, 30.0)), valve_ok=(T % 0.8) < 0.7)  # never 1 s unbroken
    assert gaps["valve_hf_rms"] is None and not gaps["oscillating"]


def test_fast_path_segments_are_left_out():
    segs = [Segment(1.0, np.zeros(2), np.zeros(2), 0.0), Segment(0.3, np.zeros(2), np.ones(2), 1.0),
            Segment(2.0, np.ones(2), np.ones(2), 1.3)]
    ok = osc.steady_reference(T, segs)
    assert ok[T < 1.0].all() and not ok[(T >= 1.0) & (T < 1.3 + osc.SETTLE)].any() and ok[T >= 1.8].all()


def test_short_or_non_finite_runs():
    short = osc.detect(TS, np.zeros((100, 2)), np.zeros(100), np.ones(100, bool), np.ones(100, bool))
    assert short["oscillating"] is False and short["valve_hf_rms"] is None
    assert short["valve_hf_rms_each"] == [None, None] and short["force_hf_rms_N"] is None
    u = sine(0.3, 30.0)
    u[-10:] = np.nan                                           # a run that went non-finite at its end
    s = detect(valves(u))
    assert s["oscillating"] and np.isfinite(s["valve_hf_rms"])
    assert s["oscillation_band_hz"] == [2.0, pytest.approx(1 / (2 * TS))]


# ---------------------------------------------------------------- a real pair of short runs
PRESS = """name: {name}
start: [2.0, -0.7]
duration: 3.0
path:
  - {{duration: 1.0, to: [2.0, -0.8]}}
  - {{duration: 2.0}}
surface: -0.75
contact: {{k: 3.0e+5, n: 1.0, damping: 1.5, mu: 0.3}}
force: measured
spec_overrides: {{contact: {{force_filter: {cutoff}}}}}
"""


@pytest.fixture(scope="module")
def press_runs(tmp_path_factory):
    """Press 5 cm into a 3e5 N/m surface and hold 2 s: with the shipped 0.8 Hz filter, and without."""
    gen = tmp_path_factory.mktemp("gen")
    out = {}
    for name, cutoff in (("stable", "0.8"), ("unfiltered", "none")):
        sc = parse_scenario(PRESS.format(name=name, cutoff=cutoff))
        rec, info = run(SPEC, sc, gen, lambda *_: None)
        out[name] = analyse(rec, info, sc)
    return out


def test_a_stable_press_is_not_oscillating(press_runs):
    s = press_runs["stable"]
    assert s["force_filter_hz"] == 0.8 and s["first_contact_s"] is not None
    assert not s["oscillating"] and s["oscillation_hz"] is None
    # the valve is quiet; the force keeps a ripple from the piston's stick-slip that the rig's wider
    # compensation tanh (friction_smoothing 1e-2, issue 22: 1e-3 limit-cycles in a long press) no
    # longer smooths: force HF rms 32 N at 1e-2, 23 N at 5e-3, 3.5 N at 1e-3 (valve 0.006 in each)
    assert s["valve_hf_rms"] < 0.2 * osc.VALVE_THRESHOLD and s["force_hf_rms_N"] < 0.8 * osc.FORCE_THRESHOLD_N


def test_the_unfiltered_press_limit_cycles(press_runs):
    """The contact loop of docs/simulation.md (Tuning, item 1) without its force filter."""
    s = press_runs["unfiltered"]
    assert s["force_filter_hz"] is None and s["finite"]
    assert s["oscillating"] and 10.0 < s["oscillation_hz"] < 40.0
    assert s["valve_hf_rms"] > 10 * osc.VALVE_THRESHOLD and s["force_hf_rms_N"] > 2 * osc.FORCE_THRESHOLD_N


def test_simulate_warns_and_the_demo_table_says_so(tmp_path, capsys):
    """`vdcgen simulate` of the unfiltered press: exit 0 (a valid run), one warning line on stderr;
    the demo report's cell."""
    sc = tmp_path / "press.yaml"
    sc.write_text(PRESS.format(name="unfiltered", cutoff="none"))
    assert cli.main(["simulate", str(SPEC), "--scenario", str(sc), "--out", str(tmp_path / "out")]) == 0
    warning = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("warning:")]
    assert len(warning) == 1 and "Hz oscillation" in warning[0] and '"oscillating": true' in warning[0]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["oscillating"] is True and s["force_filter_hz"] is None
    assert _oscillation_cell(s).startswith(f"**yes, {s['oscillation_hz']:.1f} Hz** ({s['valve_hf_rms']:.3f} / ")
    assert _oscillation_cell({"oscillating": False, "valve_hf_rms": 0.0049, "force_hf_rms_N": None}) == "no (0.005 / —)"


def test_the_sensed_deviation_and_the_true_one(press_runs):
    """The paper's metric (the force fed into (P-31), after its 0.8 Hz filter, against (P-40)) and the
    true force's: their gap is bounded by the largest difference of the two forces in the window
    (max_force_estimate_error_N: here the filter's lag), and the filtered force deviates less."""
    s = press_runs["stable"]
    true, sensed = s["max_force_deviation_N"], s["max_force_deviation_sensed_N"]
    assert true is not None and sensed is not None and s["rms_force_deviation_sensed_N"] <= sensed
    assert abs(sensed - true) <= s["max_force_estimate_error_N"] + 1e-9
    assert sensed < true
