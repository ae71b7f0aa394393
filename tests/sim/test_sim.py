"""Closed-loop simulation: scenarios, a short collision run, step halving, the two plant backends, no NaN."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from vdcgen.emit.manifest import c_sources
import vdcgen
from vdcgen.errors import SpecError
from vdcgen.sim.loop import run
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
    ("name: a\npath: [{duration: 1}]\ndelay: 0.5\n", "delay"),
    ("name: a\npath: [{duration: 1}]\ndelay: -1\n", "delay"),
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
    assert s["controller_faults"] == 0
    assert s["first_contact_s"] is not None and 0.3 < s["first_contact_s"] < 0.8
    assert -1.5 < s["collision_speed_mps"] < -0.05          # moving down at contact
    assert -30e3 < s["peak_contact_force_N"] < 0            # pressing, but not absurdly
    assert s["max_valve_command"] <= 1.0 + 1e-12
    lo, hi = s["pressure_range_Pa"]
    assert 0.0 <= lo and hi <= 20.0e6 + 1                   # chamber limits [p_R − 1 MPa, p_S + 1 MPa]
    assert s["max_x_error_m"] < 0.05
    assert s["max_normal_error_free_m"] < 0.05
    assert s["limit_violations"] == {} and s["max_limit_excursion"] == 0.0


def test_bad_pressure_samples_are_counted_faults_and_centre_the_valves(gen, monkeypatch):
    """A pressure transmitter that drops out (NaN) for 10 samples: the step holds the first
    hold_samples of them (its status), then reports a fault code and commands 0 on each of the rest,
    the loop stays finite, and the summary counts them."""
    import vdcgen.sim.loop as loop
    good = loop.pressure_noise          # the noise of the whole run, drawn once

    def flaky(sensors, shape, rng):
        noise = good(sensors, shape, rng)
        noise[99:109] = np.nan          # the 100th to the 109th reading
        return noise

    monkeypatch.setattr(loop, "pressure_noise", flaky)
    sc = dataclasses.replace(load_scenario("free-space"), duration=0.6)
    rec, info = run(SPEC, sc, gen, _quiet)
    s = analyse(rec, info, sc)
    from vdcgen.controller.params import default_params, param_layout
    from vdcgen.controller.step import STATUS
    model = vdcgen.load(SPEC)
    N = int(default_params(model)[param_layout(model)["hold_samples"]][0])
    assert s["finite"] and s["controller_faults"] == 10 - N
    bad = rec["fault"] != 0
    assert np.flatnonzero(bad).tolist() == list(range(99 + N, 109))
    assert np.all(rec["u"][bad] == 0.0) and np.all(rec["fault"][bad] == 1)
    held = rec["status"][99:99 + N].astype(np.int64)
    assert np.all(held & (STATUS["pa_held"] | STATUS["pb_held"]))
    assert np.all(rec["fault"][~bad] == 0)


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


def test_step_halving_converges_in_contact(gen):
    """The stiffest phase: impact on the k = 3e5 N/m surface at 0.3 m/s and 0.6 s of pressing."""
    base = dataclasses.replace(load_scenario("collision-3s"), duration=2.1, noise=False)
    recs = [run(SPEC, dataclasses.replace(base, substep=h), gen, _quiet)[0] for h in (2.5e-4, 1.25e-4)]
    assert np.max(recs[0]["F_env"][:, 1]) > 1000.0                       # really in contact
    assert np.max(np.abs(recs[0]["p"] - recs[1]["p"])) < 1e-4            # < 0.1 mm
    assert np.max(np.abs(recs[0]["F_env"][:, 1] - recs[1]["F_env"][:, 1])) < 20.0   # N, of ≈ 2.6 kN


def test_soak_has_no_nan(gen):
    """The whole 60 s soak (7 press/release cycles, pressure noise on): finite, bounded, no chatter."""
    sc = dataclasses.replace(load_scenario("soak"), seed=3)
    assert sc.noise and sc.duration == 60.0
    rec, info = run(SPEC, sc, gen, _quiet)
    assert info["finite"] and len(rec["t"]) == 20001
    for k, v in rec.items():
        assert np.all(np.isfinite(v)), k
    s = analyse(rec, info, sc)
    assert s["contact_episodes"] == 7
    assert s["controller_faults"] == 0
    lo, hi = s["pressure_range_Pa"]
    assert 0.0 <= lo and hi <= 20.0e6 + 1
    assert s["valve_saturated_fraction"] < 0.01


def test_c_and_python_backends_agree_in_closed_loop(gen):
    """An integration test of the wiring, not of the laws: the compiled plant and the Python plant
    build the machine from the same law functions (vdcgen.plant) and differ only in the rigid body
    (Newton–Euler in CasADi against pinocchio.aba) and in who evaluates them (C or numpy). The laws
    themselves are tested against their oracles in tests/plant."""
    sc = dataclasses.replace(load_scenario("collision-1s"), duration=0.75, noise=False)
    rc, _ = run(SPEC, sc, gen, _quiet, backend="c")
    rp, _ = run(SPEC, sc, gen, _quiet, backend="python")
    assert np.max(np.abs(rc["F_env"][:, 1])) > 0            # the run reaches the surface
    assert np.max(np.abs(rc["p"] - rp["p"])) < 1e-9
    assert np.max(np.abs(rc["u"] - rp["u"])) < 1e-6


def test_computation_delay_shifts_the_command(gen):
    base = parse_scenario("name: d\npath: [{duration: 0.3, delta: [0.0, -0.05]}]\nduration: 0.3\n"
                          "surface: null\nnoise: false\nforce: measured\ndelay: 1\n")
    rec, info = run(SPEC, base, gen, _quiet)
    assert info["delay_samples"] == 1
    assert np.allclose(rec["u_applied"][1:], rec["u"][:-1]) and np.allclose(rec["u_applied"][0], 0)
    rec0, _ = run(SPEC, dataclasses.replace(base, delay=0), gen, _quiet)
    assert np.allclose(rec0["u_applied"], rec0["u"])


def test_collision_meets_the_issue_bounds(gen):
    """collision-3s: the force settles within 10 % of K_d,y·(desired penetration) and overshoots it by
    less than 50 % (issue 5); no valve chatter in contact."""
    sc = load_scenario("collision-3s")
    rec, info = run(SPEC, sc, gen, _quiet)
    s = analyse(rec, info, sc)
    k = sc.contact["k"]
    assert s["target_contact_force_N"] == pytest.approx(-1.1e4 * k / (1.1e4 + k) * 0.25)
    assert abs(s["settle_error_frac"]) < 0.10
    assert s["overshoot_frac"] < 0.50
    assert s["valve_saturated_fraction"] < 0.01
    assert s["max_x_error_m"] < 4e-3


def test_contact_force_estimate_in_quasi_static_contact(gen):
    """The generated pressure-based estimate J⁻ᵀ(τ(pa, pb) − g(q)) against the true contact force,
    at the end of collision-5s (pressing still, noise off): within 2 %."""
    from vdcgen.harness import Harness
    sc = dataclasses.replace(load_scenario("collision-5s"), noise=False)
    rec, _ = run(SPEC, sc, gen, _quiet)
    est = Harness.from_sources(c_sources(gen / "hydraulic_2dof", diagnostics=False))["hydraulic_2dof_contact_force_estimate"]
    t = rec["t"]
    idx = np.flatnonzero(t > t[-1] - 1.0)
    assert np.max(np.abs(rec["v"][idx, 1])) < 1e-3                   # quasi-static
    for i in idx[::50]:
        f = np.asarray(est(rec["q"][i], rec["pa"][i], rec["pb"][i])[0], float).ravel()
        true = -rec["F_env"][i]
        assert true[1] < -2000.0
        assert abs(f[1] - true[1]) < 0.02 * abs(true[1])


def test_force_window_per_contact_episode():
    from vdcgen.sim.summary import contact_episodes, force_window
    t = np.arange(0, 4.0, 0.01)
    c = ((t > 0.5) & (t < 1.5)) | ((t > 1.52) & (t < 2.0)) | (t > 3.0)   # a 20 ms bounce, then a new touch
    assert len(contact_episodes(t, c)) == 2
    w = force_window(t, c, 0.5)
    assert not np.any(w[(t < 1.01)]) and np.all(w[(t > 1.02) & (t < 1.5)])
    assert not np.any(w[(t > 3.0) & (t < 3.5)]) and np.all(w[t > 3.52])


def test_cli_simulate_bad_scenario_exits_2(tmp_path, capsys):
    from vdcgen.cli import main
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\npath: [{duration: 1}]\nsurfce: -0.7\n")
    assert main(["simulate", str(SPEC), "--scenario", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "surfce" in err and "bad.yaml" in err
    assert main(["simulate", str(SPEC), "--scenario", "no-such-scenario"]) == 2


def test_piston_sensors_give_the_same_loop(gen):
    """control.joint_sensors: pistons — the loop feeds piston x, ẋ instead of joint angles."""
    base = parse_scenario("name: ps\npath: [{duration: 0.6, delta: [0.05, -0.1]}]\nduration: 0.6\n"
                          "surface: null\nnoise: false\nforce: measured\n")
    ra, _ = run(SPEC, base, gen, _quiet)
    rp, _ = run(SPEC, dataclasses.replace(base, spec_overrides={"control": {"joint_sensors": "pistons"}}),
                gen, _quiet)
    assert np.max(np.abs(ra["p"] - rp["p"])) < 1e-4
    assert np.max(np.abs(rp["chi_d"] - rp["p"][:, :2])) < 5e-3


def test_crane_closed_loop_with_the_telescope_in_the_null_space(tmp_path):
    """crane_3dof: three hydraulic joints, a 2-D task; collision in contact stays bounded and the
    telescope (pulling against the payload at the start pose) moves towards its null-space posture."""
    crane = ROOT / "specs" / "crane_3dof.yaml"
    sc = dataclasses.replace(load_scenario("collision-3s"), duration=2.0)
    rec, info = run(crane, sc, tmp_path, _quiet)
    s = analyse(rec, info, sc)
    assert s["finite"] and s["first_contact_s"] is not None
    assert s["max_x_error_m"] < 0.01 and s["max_valve_command"] <= 1.0 + 1e-12
    assert -30e3 < s["peak_contact_force_N"] < 0
    q = np.asarray(rec["q"])
    posture = vdcgen.load(crane).spec.control.redundancy.posture
    e = np.abs(q[:, 2] - posture[2])                          # m: the null-space term pulls the
    assert e[-1] < 0.8 * e[0] and np.all(np.diff(e[::50]) < 1e-3)   # telescope towards its posture
