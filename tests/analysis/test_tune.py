"""vdcgen tune and what it stands on: the tunables written to a spec and read back, the damping
margin (E-60), the tracking bandwidth (E-61) against scipy.signal, the sensitivities (E-62) against
loops built from written specs, and the command end to end."""
from __future__ import annotations

import cmath
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from vdcgen.analysis.margin import damping_margin, tracking_bandwidth
from vdcgen.analysis.modes import mode, Spectrum
from vdcgen.cli import main

from ..conftest import REFERENCE_SPECS

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "specs" / "hydraulic_2dof.yaml"


def _spectrum(zs, Ts):
    return Spectrum(tuple(mode(z, Ts) for z in zs), ())


@pytest.mark.parametrize("zeta", [0.05, 0.3, 0.7])
def test_the_margin_of_a_ringing_mode_is_its_decay_per_radian(zeta):
    """(E-60) of z = exp(s Ts), s = −ζω_n ± jω_n√(1−ζ²): ζ/√(1−ζ²), whatever the slow real modes."""
    Ts, wn = 0.003, 2 * math.pi * 20.0
    s = complex(-zeta * wn, wn * math.sqrt(1 - zeta ** 2))
    zs = [cmath.exp(s * Ts), cmath.exp(s.conjugate() * Ts), math.exp(-0.2 * Ts), math.exp(-3.0 * Ts)]
    m, md = damping_margin(_spectrum(zs, Ts), Ts)
    assert m == pytest.approx(zeta / math.sqrt(1 - zeta ** 2), rel=1e-9)
    assert md.hz == pytest.approx(wn * math.sqrt(1 - zeta ** 2) / (2 * math.pi), rel=1e-9)


def test_an_unstable_real_mode_has_a_negative_margin():
    Ts = 0.003
    m, _ = damping_margin(_spectrum([math.exp(0.5 * Ts), 0.5], Ts), Ts)
    assert m == pytest.approx(-0.5 / (2 * math.pi), rel=1e-9)


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
def test_the_tracking_bandwidth_agrees_with_scipy_signal():
    """(E-61) on a random stable system: at the reported frequency |1 − T_ii| crosses 1 − 1/√2, and
    below it stays under, T from scipy.signal.dfreqresp of the three input matrices."""
    rng = np.random.default_rng(3)
    n, m, Ts = 4, 2, 0.003
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A = Q @ np.diag(rng.uniform(0.6, 0.995, n)) @ Q.T
    Bx, Bv, Ba = (rng.normal(size=(n, m)) * s for s in (1.0, 0.01, 1e-4))
    C = rng.normal(size=(m, n))
    Bx = Bx @ np.linalg.inv(C @ np.linalg.solve(np.eye(n) - A, Bx))      # T(0) = I
    b = tracking_bandwidth(A, np.hstack([Bx, Bv, Ba]), C, Ts)

    def T(f):
        w = 2 * math.pi * np.atleast_1d(f)
        out = 0
        for B, factor in ((Bx, 1.0), (Bv, 1j * w), (Ba, -w ** 2)):
            cols = [signal.dfreqresp((A, B[:, [i]], C[[i]], np.zeros((1, 1)), Ts), w * Ts)[1] for i in range(m)]
            out = out + np.array(cols).reshape(m, -1) * factor
        return out                                   # T_ii over f, row i
    tol = 1 - 1 / math.sqrt(2)
    for i in range(m):
        assert abs(abs(1 - T(b[i])[i, 0]) - tol) < 0.02
        f = np.geomspace(0.01, b[i] * 0.98, 60)
        assert np.all(np.abs(1 - T(f)[i]) <= tol + 1e-9)


@pytest.fixture(scope="module")
def rig_problem():
    from vdcgen.analysis.case import load_case
    from vdcgen.analysis.margin import MarginProblem
    return MarginProblem([load_case(RIG, "impedance-2")])


@pytest.mark.parametrize("spec", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_a_tuned_spec_reads_back_the_factors(tmp_path, spec):
    """The written spec (the overlay merged into the YAML, parsed again) gives params_at's vector:
    the spec writer and the parser are an independent path from the factor on the params."""
    from vdcgen.analysis.tunables import params_at, tunables
    from vdcgen.controller.params import default_params
    from vdcgen.model import Model
    from vdcgen.spec import load_spec
    from vdcgen.analysis.tunables import tuned_spec_text
    model = Model(load_spec(spec))
    tun = tunables(model)
    assert tun, "every reference spec has tunables"
    rng = np.random.default_rng(len(tun))
    f = {t.name: t.factor_of(float(np.exp(rng.uniform(-1, 1)))) for t in tun}
    changes, text = tuned_spec_text(tun, spec, f)
    assert len([c for c in changes if not c[0].startswith("retune.")]) == len(tun)
    out = tmp_path / "tuned.yaml"
    out.write_text(text)
    P = default_params(Model(load_spec(out)))
    P0 = default_params(model)
    want = params_at(P0, tun, [f[t.name] for t in tun])
    idx = [i for t in tun for i in t.entries]
    np.testing.assert_allclose(P[idx], want[idx], rtol=1e-12)


def test_sensitivities_agree_with_loops_built_from_written_specs(tmp_path, rig_problem):
    """(E-62) of the rig's weakest condition against the margin of LoopAnalysis (the loop built again
    from a spec file with K_A of object_2 written ×1.25 and ×0.8, not bind_params)."""
    from vdcgen.analysis.case import load_case
    from vdcgen.analysis.margin import damping_margin, worst
    from vdcgen.analysis.point import LoopAnalysis
    from vdcgen.analysis.sensitivity import STEP, sensitivities
    from vdcgen.analysis.tunables import tuned_spec_text
    weak, sens = sensitivities(rig_problem)
    s = next(x for x in sens if x.name == "object_2.K")
    ms = []
    for f in (math.exp(STEP), math.exp(-STEP)):
        _, text = tuned_spec_text(rig_problem.tunables, RIG, {"object_2.K": f})
        p = tmp_path / f"k{f:.3f}.yaml"
        p.write_text(text)
        la = LoopAnalysis(load_case(p, "impedance-2"))
        pt = la.free_space() if weak.condition.k is None else la.contact(weak.condition.k, impedance=False)
        ms.append(min(damping_margin(side.spectrum, la.ctrl.Ts)[0] for side in pt.sides))
    assert s.slope == pytest.approx((ms[0] - ms[1]) / (2 * STEP), rel=0.02, abs=1e-4)
    assert worst(rig_problem.evaluate({})).margin == pytest.approx(weak.margin)


@pytest.mark.parametrize("args, key", [
    (["--k", "1e4"], "--k"), (["--points", "0"], "--points"), (["--span", "0.5"], "--span"),
    (["--target", "2"], "--target"), (["--tunables", "lift.k_q"], "--tunables"),
    (["--scenario", "no-such"], "no scenario named"), (["--max-evals", "x"], "--max-evals"),
])
def test_bad_input_exits_2_in_one_line(tmp_path, capsys, args, key):
    assert main(["tune", str(RIG), "-o", str(tmp_path / "t.yaml"), "--report", str(tmp_path / "r"), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and key in err[-1]
    assert not (tmp_path / "t.yaml").exists() and not (tmp_path / "r").exists(), "nothing written"


@pytest.mark.parametrize("output, report, key", [
    ("/dev/null", "r", "not a regular file"), ("d/", "r", "ends with '/'"), ("r/t.yaml", "r", "--report"),
    ("t.yaml", "t.yaml", "--report")])
def test_bad_paths_exit_2_before_any_work(tmp_path, capsys, monkeypatch, output, report, key):
    """-o a device (tune reads the tuned spec back), a directory, or where the report goes: exit 2, nothing made."""
    monkeypatch.chdir(tmp_path)
    assert main(["tune", str(RIG), "-o", output, "--report", report]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and key in err[0]
    assert not list(tmp_path.iterdir()), "nothing written"


def test_tune_never_writes_over_its_spec(tmp_path, capsys):
    spec = tmp_path / "rig.yaml"
    spec.write_text(RIG.read_text())
    before = spec.read_text()
    assert main(["tune", str(spec), "-o", str(spec), "--report", str(tmp_path / "r")]) == 2
    assert "tune never writes over the spec" in capsys.readouterr().err
    assert spec.read_text() == before


def test_tune_makes_the_estimated_force_scenario_stop_ringing(tmp_path, capsys):
    """The rig as it shipped before issue 22 (the compensation's tanh 1 mm/s wide) with the paper's
    force from pressures (impedance-2-estimated) rings at ≈ 26 Hz in the simulation; tune raises its
    margin, and the tuned spec's simulation does not ring."""
    text = RIG.read_text()
    old = tmp_path / "hydraulic_2dof.yaml"
    old.write_text(text.replace("friction_smoothing: 1.0e-2", "friction_smoothing: 1.0e-3"))
    out, rep = tmp_path / "tuned.yaml", tmp_path / "rep"
    code = main(["tune", str(old), "--scenario", "impedance-2-estimated", "--points", "1", "--max-evals", "40",
                 "-o", str(out), "--report", str(rep)])
    doc = json.loads((rep / "tune.json").read_text())
    assert code == (0 if doc["ok"] else 1)
    before = min(r["margin"] for r in doc["before"])
    after = min(r["margin"] for r in doc["after"])
    assert after > before + 0.03, (before, after)
    assert doc["changes"] and all(r["stable"] for r in doc["after"])
    assert (rep / "margins.png").stat().st_size > 0 and "## Changes" in (rep / "tune.md").read_text()
    sim = tmp_path / "sim"
    assert main(["simulate", str(out), "--scenario", "impedance-2-estimated", "--out", str(sim)]) in (0, 1)
    assert json.loads((sim / "summary.json").read_text())["oscillating"] is False


def test_the_tracking_stage_searches_a_group_and_keeps_the_margin(monkeypatch, rig_problem):
    """tune/tracking.track with the simulation replaced by a known excess, lowest where every k_f is
    ×0.3; the margin floor refuses the moves that drop the margin (K_A ×2, k_x ×2 on the rig)."""
    from vdcgen.analysis.margin import worst
    from vdcgen.tune import tracking

    def fake_excess(path, scenarios):
        from vdcgen.analysis.tunables import tunables
        from vdcgen.model import Model
        from vdcgen.spec import load_spec
        t = {x.name: x for x in tunables(Model(load_spec(path)))}
        s = t["lift.k_f"].base[0] / 5.0e-10                # the rig's k_f is 5e-10
        e = 0.5 + abs(math.log(s / 0.3))                   # met (< 1) within ×1.65 of ×0.3
        return e, [("free-space", "Cartesian < 5 mm", e * 5e-3, 5e-3)]
    monkeypatch.setattr(tracking, "excess", fake_excess)
    m0 = worst(rig_problem.evaluate({})).margin
    f, e, rows, trials = tracking.track(rig_problem, RIG, {}, [], m0 - 0.01, 10.0, None, lambda *a: None)
    assert e < 1.0 and 0.3 / 1.65 < f["lift.k_f"] < 0.3 * 1.65 and f["lift.k_f"] == f["tilt.k_f"]
    assert worst(rig_problem.evaluate(f)).margin >= m0 - 0.01
    # K_A ×2 and k_x ×2 lower the rig's margin from 0.148 to −0.07 and 0.06: never run
    assert not any(w.startswith(("local gains K_A ×2", "force-loop k_x ×2")) for w, _ in trials)


def test_the_span_ends_are_the_laws_loop_and_beyond_them_refused(rig_problem):
    """At e^{±ln span} (the optimiser's bounds, in floating point a hair outside ×span) the loop is the
    law's, as at ×span exactly; a gain beyond the opened box would make the step fault (PARAMS_INVALID)
    and run its fail-safe, so it is refused (margin UNSOLVED), never the fail-safe's loop counted."""
    from vdcgen.analysis.margin import UNSOLVED
    lim = math.log(rig_problem.span)
    for end in (1.0 / rig_problem.span, rig_problem.span):
        exact = rig_problem.evaluate({"object_2.K": end})
        bound = rig_problem.evaluate({"object_2.K": math.exp(math.copysign(lim, math.log(end)))})
        assert [r.margin for r in bound] == pytest.approx([r.margin for r in exact], abs=1e-9)
        assert all(r.error is None for r in bound)
        beyond = rig_problem.evaluate({"object_2.K": end * (1.001 if end > 1 else 0.999)})
        assert all(r.margin == UNSOLVED and "RETUNE_BOX" in r.error for r in beyond)
