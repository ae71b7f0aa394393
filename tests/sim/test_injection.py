"""Fault injection in scenarios and truthful exits (issue 20, items 6 and 9):

- every mistake in `sensor_faults` and `retune` is one line through the CLI, exit 2, before
  anything is compiled: the signal, entry and parameter block the controller's step has;
- `sample_time`, `duration` and `substep` have physical bounds (exit 2, one line);
- in the closed loop, the injection alters what the step reads (timeseries.npz sensed_*), exactly
  at the injected samples (a fault-free twin run is the oracle), and a retune changes `params`;
- summary.json's per-event fields equal what the time series gives when computed here;
- a run whose controller faults where nothing was injected exits 1 with one line;
- the shipped fault scenarios parse, bind to the rig, are found by name and are package data.
"""
from __future__ import annotations

import dataclasses
import fnmatch
import json
import re
from pathlib import Path

import numpy as np
import pytest

from vdcgen import cli
from vdcgen.controller.fault import BIT
from vdcgen.controller.step import STATUS
from vdcgen.errors import SpecError
from vdcgen.resources import FAULT_SCENARIOS_DIR, SCENARIOS_DIR
from vdcgen.sim import preflight
from vdcgen.sim.api import _simulate
from vdcgen.sim.response import bit_counts, injection_keys, unexplained_message
from vdcgen.sim.scenario import load_scenario, named_file, parse_scenario
from vdcgen.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "specs" / "hydraulic_2dof.yaml"
ARM = ROOT / "specs" / "serial_6dof.yaml"
FAULT_SET = ROOT / "specs" / "scenarios" / "faults"
assert FAULT_SCENARIOS_DIR.resolve() == FAULT_SET.resolve()
BASE = ("name: f\nstart: [2.0, -0.5]\nduration: 0.3\npath:\n  - {duration: 0.3, delta: [0.0, -0.02]}\n"
        "surface: null\nforce: measured\nnoise: true\n")


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def cli_run(tmp_path, text, capsys, spec=RIG, name="sc.yaml"):
    sc = tmp_path / name
    sc.write_text(text)
    out = tmp_path / "out"
    rc = cli.main(["simulate", str(spec), "--scenario", str(sc), "--out", str(out), "--force"])
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    return rc, cap, sc, out


# ---------------------------------------------------------------- bad input: exit 2, one line
BAD = {
    "unknown-signal": ("sensor_faults:\n  - {at: 0.1, signal: x_q, index: 0, value: 1.0}\n",
                       r":10: sensor_faults\[0\]\.signal: .*one of: q, dq, pa, pb, f_contact, x_p"),
    "samples-0": ("sensor_faults:\n  - {at: 0.1, samples: 0, signal: q, index: 0, value: 1.0}\n",
                  r":10: sensor_faults\[0\]\.samples: must be >= 1"),
    "samples-fraction": ("sensor_faults:\n  - {at: 0.1, samples: 2.5, signal: q, index: 0, value: 1.0}\n",
                         r"sensor_faults\[0\]\.samples: is 2\.5.*whole number"),
    "at-beyond-duration": ("sensor_faults:\n  - {at: 0.5, signal: q, index: 0, value: 1.0}\n",
                           r":10: sensor_faults\[0\]\.at: must be <= 0\.3"),
    "at-negative": ("sensor_faults:\n  - {at: -0.1, signal: q, index: 0, value: 1.0}\n",
                    r"sensor_faults\[0\]\.at: must be >= 0"),
    "value-and-add": ("sensor_faults:\n  - {at: 0.1, signal: q, index: 0, value: 1.0, add: 1.0}\n",
                      r"sensor_faults\[0\]: has both 'value' and 'add'.*exactly one of"),
    "neither": ("sensor_faults:\n  - {at: 0.1, signal: q, index: 0}\n",
                r"sensor_faults\[0\]: has neither 'value' nor 'add'"),
    "add-nan": ("sensor_faults:\n  - {at: 0.1, signal: q, index: 0, add: .nan}\n",
                r"sensor_faults\[0\]\.add: is nan"),
    "unknown-key": ("sensor_faults:\n  - {at: 0.1, signal: q, index: 0, value: 1.0, size: 3}\n",
                    r"sensor_faults\[0\]\.size: unknown key"),
    "index-out-of-range": ("sensor_faults:\n  - {at: 0.1, signal: f_contact, index: 2, value: 1.0}\n",
                           r":10: sensor_faults\[0\]\.index: 2 is out of range for f_contact of hydraulic_2dof "
                           r"\(2 entries: x, y\).*from 0 to 1"),
    "x_p-with-angles": ("sensor_faults:\n  - {at: 0.1, signal: x_p, index: 0, value: 0.3}\n",
                        r"sensor_faults\[0\]\.signal: x_p: .*joint angles \(control\.joint_sensors: angles\).*"
                        r"q\[0\.\.1\], dq\[0\.\.1\], f_contact\[0\.\.1\], pa\[0\.\.1\], pb\[0\.\.1\]"),
    "past-the-end": ("sensor_faults:\n  - {at: 0.29, samples: 10, signal: q, index: 0, value: 1.0}\n",
                     r"sensor_faults\[0\]\.samples: 10 samples from t = 0\.291 s .* last sample 100"),
    "retune-unknown-block": ("retune:\n  - {at: 0.1, params: {K_dd: 1.0}}\n",
                             r":10: retune\[0\]\.params\.K_dd: 'K_dd' is not a parameter block.*one of: D_d, K_d, "
                             r"Lambda_f"),
    "retune-length": ("retune:\n  - {at: 0.1, params: {K_d: {scale: [1, 2, 3]}}}\n",
                      r"retune\[0\]\.params\.K_d\.scale: has 3 entries, but the block K_d has 2"),
    "retune-empty": ("retune:\n  - {at: 0.1, params: {}}\n", r"retune\[0\]\.params: is empty"),
    "retune-nan": ("retune:\n  - {at: 0.1, params: {K_d: .nan}}\n", r"retune\[0\]\.params\.K_d: is nan"),
    "duration-1e-300": ("", r"duration: 1e-300 s is shorter than one sample \(Ts = 0\.003 s\)"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_injections_and_bounds_exit_2_with_one_line(case, tmp_path, capsys):
    extra, says = BAD[case]
    text = BASE + extra
    if case == "duration-1e-300":
        text = text.replace("duration: 0.3\n", "duration: 1.0e-300\n")
    rc, cap, sc, out = cli_run(tmp_path, text, capsys)
    assert rc == 2
    line = one_line(cap.err)
    assert line.startswith(f"error: {sc}:") and re.search(says, line), line
    assert not (out / "summary.json").exists()


def test_pressures_on_a_torque_arm_are_refused_naming_what_it_has(tmp_path, capsys):
    text = ("name: f\nstart: [0.45, 0.0, 0.45, 3.14159, 0.0, 0.0]\nduration: 0.1\npath:\n  - {duration: 0.1}\n"
            "sensor_faults:\n  - {at: 0.05, signal: pa, index: 0, value: 1.0e+6}\n")
    rc, cap, sc, out = cli_run(tmp_path, text, capsys, spec=ARM)
    line = one_line(cap.err)
    assert rc == 2 and "sensor_faults[0].signal: pa: the controller of serial_6dof has no such input" in line
    assert "no hydraulic cylinders" in line and "q[0..5], dq[0..5], f_contact[0..5]" in line


def test_a_substep_longer_than_the_sample_time_exits_2(tmp_path, capsys):
    spec = tmp_path / "fast.yaml"
    spec.write_text(RIG.read_text().replace("sample_time: 0.003", "sample_time: 0.0005", 1))
    rc, cap, sc, out = cli_run(tmp_path, BASE + "substep: 1.0e-3\n", capsys, spec=spec)
    line = one_line(cap.err)
    assert rc == 2 and re.search(r"sc\.yaml:\d+: substep: 0\.001 s is longer than the sample time 0\.0005 s", line)


@pytest.mark.parametrize("ts, says", [("10", "must be <= 0.1"), ("1.0e-9", "must be >= 1e-06")])
def test_sample_time_is_bounded_at_the_spec(ts, says, tmp_path, capsys):
    spec = tmp_path / "slow.yaml"
    spec.write_text(RIG.read_text().replace("sample_time: 0.003", f"sample_time: {ts}", 1))
    for args in (["validate", str(spec)], ["simulate", str(spec), "--scenario", "impedance-2", "--out",
                                            str(tmp_path / "o")]):
        rc = cli.main(args)
        line = one_line(capsys.readouterr().err)
        assert rc == 2 and line.startswith(f"error: {spec}:7: sample_time: {says}"), line


def test_the_oscillation_band_must_lie_below_nyquist():
    spec = dataclasses.replace(load_spec(RIG), sample_time=0.3)      # past the parser's bound, as a check
    sc = parse_scenario(BASE.replace("0.3", "3.0"), "sc.yaml")
    with pytest.raises(SpecError) as err:
        preflight.run_size(spec, sc)
    assert err.value.path == "sample_time" and "Nyquist frequency 1.66667 Hz below" in str(err.value)


# ---------------------------------------------------------------- the summary on hand-made records
@dataclasses.dataclass
class _Ev:
    kind: str
    first: int
    samples: int

    def record(self):
        return {"kind": self.kind, "first_sample": self.first, "samples": self.samples}


def test_explained_and_unexplained_faults_on_a_made_record():
    N, Ts = 1000, 0.01                                # 1 s = 100 samples
    fault = np.zeros(N + 1, int)
    fault[100:103] = BIT["SENSOR_NONFINITE"]          # the injected dropout ...
    fault[103:110] = BIT["SENSOR_RANGE"]              # ... and what the step keeps after it: explained
    fault[300] = BIT["PRESSURE_RANGE"] | BIT["PISTON_RANGE"]    # nothing injected: unexplained
    fault[500:] = BIT["PARAMS_INVALID"]               # the refused retune: explained
    fault[700] = BIT["PARAMS_INVALID"] | 4096         # not PARAMS_INVALID alone: unexplained, bit 4096 named
    u = np.zeros((N + 1, 2))
    u[101, 0], u[103, 1], u[150, 0] = 0.5, -0.25, 0.1
    cart = np.full(N + 1, 1e-3)
    cart[180] = 0.05
    info = {"Ts": Ts, "injections": [_Ev("fault", 100, 3), _Ev("retune", 500, 0)]}
    s = injection_keys({"fault": fault}, info, u, cart)
    f, r = s["injections"]
    assert f["du_during"] == {"each": [0.5, 0.0], "max": 0.5}          # |u101 - u100|, Δu at 102 = 0.5 too
    assert f["du_sample_after"] == {"each": [0.0, 0.25], "max": 0.25}  # sample 103
    assert f["du_second_after"]["each"] == [0.1, 0.25]                 # samples 103 ... 203
    assert f["max_cartesian_error_m"] == 0.05 and f["faulted_after"] == 7
    assert f["faulted_samples"] == 10 and f["fault_bits"] == {"SENSOR_NONFINITE": 3, "SENSOR_RANGE": 7}
    assert r["du_during"] is None and r["faulted_samples"] == 101
    assert s["unexplained_faults"] == {"samples": 2, "bits": {"PRESSURE_RANGE": 1, "PISTON_RANGE": 1,
                                                              "PARAMS_INVALID": 1, "bit 4096": 1}, "first_s": 3.0}
    assert s["max_injection_du"] == 0.5
    assert bit_counts([0, 3, 1]) == {"SENSOR_NONFINITE": 2, "PRESSURE_RANGE": 1}


# ---------------------------------------------------------------- the closed loop
FAULTS = ("sensor_faults:\n"
          "  - {at: 0.09, samples: 1, signal: f_contact, index: 1, value: -1.0e+4}\n"
          "  - {at: 0.12, samples: 2, signal: q, index: 0, add: 0.01}\n"
          "  - {at: 0.15, samples: 3, signal: pa, index: 1, value: .nan}\n"
          "retune:\n  - {at: 0.21, params: {K_d: {scale: [1, 1.5]}}}\n")      # inside the rig's retune box


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same 0.3 s run without and with the injections (the twin is the oracle)."""
    tmp = tmp_path_factory.mktemp("inj")
    out = {}
    for name, text in (("twin", BASE), ("faulted", BASE + FAULTS)):
        sc = tmp / f"{name}.yaml"
        sc.write_text(text)
        _simulate(RIG, str(sc), tmp / name, lambda *a: None, plots=False)    # simulate without its figures
        with np.load(tmp / name / "timeseries.npz") as z:
            rec = dict(z)
        s = json.loads((tmp / name / "summary.json").read_text())
        out[name] = (0 if s["finite"] and not unexplained_message(s, tmp) else 1, rec, s)
    return out


def test_injection_alters_exactly_what_the_step_reads(runs):
    (_, twin, _), (rc, rec, s) = runs["twin"], runs["faulted"]
    assert rc == 0 and s["finite"] and s["unexplained_fault_samples"] == 0
    k_f, k_q, k_p = 30, 40, 50                                         # the first samples at or after 0.09, 0.12, 0.15
    for port, k in (("f_contact", k_f), ("q", k_q), ("pa", k_p)):      # identical before the first fault
        assert np.array_equal(rec[f"sensed_{port}"][:k_f], twin[f"sensed_{port}"][:k_f])
    assert np.array_equal(rec["u"][:k_f], twin["u"][:k_f])
    # f_contact[1] at sample 30 only: the twin read the ideal sensor's 0 N in free space
    assert rec["sensed_f_contact"][k_f, 1] == -1e4 and twin["sensed_f_contact"][k_f, 1] == 0.0
    assert np.array_equal(rec["sensed_f_contact"][k_f + 1:, 1], 0.0 * rec["sensed_f_contact"][k_f + 1:, 1])
    # q[0] + 0.01 on samples 40, 41: the plant's angle read by the encoder (within a 20-bit step), plus 0.01
    reading = rec["sensed_q"][:, 0] - rec["q"][:, 0]
    assert np.all(np.abs(reading[k_q:k_q + 2] - 0.01) < 1e-5)
    assert np.all(np.abs(np.delete(reading, [k_q, k_q + 1])) < 1e-5)
    # pa[1] NaN on samples 50-52: the step read NaN, held it on the first hold_samples = 2 of them
    # (status pa_held) and faulted SENSOR_NONFINITE on the third, commanding exactly 0
    assert np.isnan(rec["sensed_pa"][k_p:k_p + 3, 1]).all() and np.isfinite(rec["sensed_pa"][k_p + 3:]).all()
    assert np.isfinite(rec["sensed_pa"][:k_p]).all() and np.isfinite(rec["sensed_pa"][:, 0]).all()
    assert np.flatnonzero(rec["fault"]).tolist() == [k_p + 2]
    assert int(rec["fault"][k_p + 2]) & BIT["SENSOR_NONFINITE"]
    assert all(int(s) & STATUS["pa_held"] for s in rec["status"][k_p:k_p + 2])
    assert np.all(rec["u"][k_p + 2] == 0.0)                            # the fail-safe command
    # nothing is held where nothing was injected (the plausibility bounds pass the real sensors);
    # -1e4 N and +0.01 rad are within this rig's rate bounds at that pose, so they pass too
    held = sum(b for k, b in STATUS.items() if k.endswith("_held"))
    holds = np.flatnonzero(rec["status"].astype(np.int64) & held).tolist()
    assert holds == [k_p, k_p + 1], holds
    assert np.all(twin["status"].astype(np.int64) & held == 0)


def test_a_retune_changes_the_params_input_from_its_sample(runs):
    (_, twin, _), (_, rec, s) = runs["twin"], runs["faulted"]
    before, after = rec["retune_params"]
    assert np.array_equal(before, twin["retune_params"][0])
    changed = np.flatnonzero(before != after)
    # K_d = [1e6, 1.1e4] is block 2 (entries 2, 3) after D_d; only its y entry changes
    assert after[3] == pytest.approx(1.5 * before[3]) and before[3] == 1.1e4 and after[2] == before[2]
    assert changed.tolist() == [3]
    ev = s["injections"][-1]
    assert ev["kind"] == "retune" and ev["first_sample"] == 70 and ev["samples"] == 0


def test_summary_fields_match_the_time_series(runs):
    _, rec, s = runs["faulted"]
    Ts, K = s["Ts_s"], len(rec["t"]) - 1
    du = np.abs(np.diff(rec["u"], axis=0))                             # du[k - 1] = |u_k - u_{k-1}|
    e = np.linalg.norm(rec["chi_d"] - rec["p"][:, :2], axis=1)          # the rig's task axes are x, y
    assert [ev["first_sample"] for ev in s["injections"]] == [30, 40, 50, 70]
    for ev in s["injections"]:
        k0, k1 = ev["first_sample"], ev["first_sample"] + ev["samples"]
        end = min(k1 + int(round(1 / Ts)), K)
        assert ev["du_sample_after"]["each"] == pytest.approx(du[k1 - 1].tolist(), abs=1e-15)
        assert ev["du_second_after"]["max"] == pytest.approx(du[k1 - 1:end].max(), abs=1e-15)
        if ev["samples"]:
            assert ev["du_during"]["max"] == pytest.approx(du[k0 - 1:k1 - 1].max(), abs=1e-15)
        assert ev["max_cartesian_error_m"] == pytest.approx(e[k0:end + 1].max(), rel=1e-12)
        assert ev["faulted_samples"] == np.count_nonzero(rec["fault"][k0:end + 1])
    assert s["injections"][2]["fault_bits"] == {"SENSOR_NONFINITE": 1}
    held = sum(b for k, b in STATUS.items() if k.endswith("_held"))
    window = rec["status"][50:50 + 3 + int(round(1 / Ts)) + 1].astype(np.int64)
    assert s["injections"][2]["held_samples"] == np.count_nonzero(window & held) >= 2
    assert s["max_injection_du"] == pytest.approx(max(
        max(ev["du_during"]["max"] if ev["du_during"] else 0, ev["du_sample_after"]["max"]) for ev in s["injections"]))


def test_faults_nothing_injected_explains_exit_1_with_one_line(tmp_path, capsys, monkeypatch):
    import vdcgen.sim                  # `vdcgen simulate` as it is, without drawing its figures (seconds)
    monkeypatch.setattr(vdcgen.sim, "simulate", lambda spec, sc, out, force=False, **_: _simulate(
        spec, sc, out, print, plots=False, force=force)[1])
    # a 0.5 m step of the path in 50 ms: |dchi_d| peaks at 18.75 m/s, beyond the step's 10 m/s bound
    text = BASE.replace("{duration: 0.3, delta: [0.0, -0.02]}", "{duration: 0.05, delta: [0.0, -0.5]}")
    text += "sensor_faults:\n  - {at: 0.2, samples: 2, signal: pa, index: 0, value: .nan}\n"
    rc, cap, sc, out = cli_run(tmp_path, text, capsys)
    s = json.loads((out / "summary.json").read_text())
    with np.load(out / "timeseries.npz") as z:
        fault = z["fault"].astype(int)
    alone = np.flatnonzero(fault)
    alone = alone[(alone < 67) | (alone > 68)]                        # not the injected samples 67, 68
    assert rc == 1 and len(alone) > 0 and s["unexplained_fault_samples"] == len(alone)
    line = one_line(cap.err)
    assert line.startswith(f"error: f: the controller faulted on {len(alone)} samples where no fault was injected")
    assert "REFERENCE_RANGE (" in line and '"unexplained_faults"' in line
    assert s["unexplained_faults"]["bits"]["REFERENCE_RANGE"] == np.count_nonzero(fault[alone] & BIT["REFERENCE_RANGE"])


# ---------------------------------------------------------------- the shipped set
def test_the_shipped_fault_scenarios_bind_to_the_rig_and_say_what_they_inject():
    files = sorted(FAULT_SET.glob("*.yaml"))
    assert len(files) >= 16
    pspec = load_spec(RIG)
    kinds = set()
    for f in files:
        sc = load_scenario(f"faults/{f.stem}", RIG)                    # found by name
        assert Path(sc.file).resolve() == f.resolve() and sc.name == f.stem
        events = preflight.injections(preflight.bind(sc, pspec), preflight.merged_spec(RIG, sc)[0],
                                      preflight.run_size(pspec, sc)[0])
        assert len(events) == 1
        ev = events[0]
        kinds.add(ev.port if ev.kind == "fault" else "params")
        word = {"f_contact": "f_contact", "q": "q[0]", "dq": "dq[0]", "pa": "pa[0]", "pb": "pb[0]",
                "params": "K_d"}[ev.port if ev.kind == "fault" else "params"]
        assert word in sc.description, (f.name, sc.description)
    assert kinds == {"f_contact", "q", "dq", "pa", "pb", "params"}


def test_fault_scenarios_are_found_by_name_and_names_cannot_leave_the_folder(tmp_path):
    assert named_file("faults/glitch-force", RIG) == SCENARIOS_DIR / "faults" / "glitch-force.yaml"
    assert named_file("faults/glitch-force", ARM) == SCENARIOS_DIR / "faults" / "glitch-force.yaml"
    for bad in ("../hydraulic_2dof", "faults/../impedance-2", "/etc/passwd", "faults/x/y", ""):
        assert named_file(bad, RIG) is None
    with pytest.raises(SpecError) as err:
        load_scenario("faults/nope", RIG)
    n = len(list((SCENARIOS_DIR / "faults").glob("*.yaml")))
    assert f"faults/<name> ({n} in faults/)" in str(err.value) and "impedance-2, " in str(err.value)
    assert "serial_6dof/" not in str(err.value)                        # a spec's own folder is not a set


def test_the_fault_set_is_package_data():
    import tomllib
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    patterns = data["vdcgen._specs.scenarios"]
    for f in FAULT_SET.glob("*.yaml"):
        rel = f.relative_to(ROOT / "specs" / "scenarios").as_posix()
        assert any(fnmatch.fnmatch(rel, p) and rel.count("/") == p.count("/") for p in patterns), rel


# ---------------------------------------------------------------- vdcgen sweep
def test_a_sweep_finds_a_fault_scenario_by_name_and_checks_its_injections(tmp_path, capsys):
    f = tmp_path / "sweep.yaml"
    f.write_text("scenario: faults/dropout-pa-5\ngrid:\n  duration: [10.0, 3.0]\n")
    assert cli.main(["sweep", str(RIG), str(f), "--out", str(tmp_path / "out")]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith(f"error: {f}:1: scenario: faults/dropout-pa-5 with duration = 3.0 (point "), line
    assert "sensor_faults[0].at: must be <= 3, got 3.4" in line


def test_a_sweep_point_applies_the_injections(tmp_path):
    from vdcgen.sweep.points import check, expand
    from vdcgen.sweep.run import PointTask, run_point
    from vdcgen.sweep.spec import parse_sweep
    (tmp_path / "f.yaml").write_text(BASE + FAULTS)
    f = tmp_path / "sweep.yaml"
    f.write_text("scenario: f.yaml\ngrid:\n  seed: [3]\n")
    sweep = parse_sweep(f.read_text(), str(f))
    points = expand(sweep)
    check(points, RIG, sweep)
    p = points[0]
    res = run_point(PointTask(p.id, RIG.name, RIG.read_text(), p.scenario_file, p.scenario_text, False))
    s = res["summary"]
    assert res["status"] == "ok" and [e["first_sample"] for e in s["injections"]] == [30, 40, 50, 70]
    assert s["injections"][2]["fault_bits"] == {"SENSOR_NONFINITE": 1} and s["unexplained_fault_samples"] == 0


def test_x_p_is_the_q_entry_of_the_cylinder_joint_when_the_step_reads_pistons():
    """With control.joint_sensors: pistons the step's q input carries x_p of the cylinder joints
    (controller/step.py: joint_readings), so x_p[i] addresses q at cylinder i's joint."""
    pspec = load_spec(RIG)
    text = BASE + ("spec_overrides: {control: {joint_sensors: pistons}}\n"
                   "sensor_faults:\n  - {at: 0.1, signal: x_p, index: 1, add: 0.001}\n")
    sc = preflight.bind(parse_scenario(text, "sc.yaml"), pspec)
    cspec = preflight.merged_spec(RIG, sc)[0]
    assert cspec.control.joint_sensors == "pistons"
    ev, = preflight.injections(sc, cspec, 100)
    tilt = [j.name for j in cspec.joints if j.type != "fixed"].index("tilt")
    assert (ev.port, ev.entry, ev.add) == ("q", tilt, 0.001) and cspec.actuator_of("tilt").name == "tilt_cylinder"
