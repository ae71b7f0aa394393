"""The verified retune box (issue 20, items 5 and 9):
- the spec's `retune:` section, its one-line errors (exit 2);
- the box in manifest.json and the header equals the spec's ranges worked out by hand from its YAML;
- the compiled `<name>_params_check` sets RETUNE_BOX exactly outside the box, and the compiled step
  faults PARAMS_INVALID with zero commands there (K_d,y x 10, the issue's retune, among them);
- FILTER flags exactly the cutoffs whose α = exp(-2π f_c Ts), computed by numpy, is 1 or 0; OVERFLOW
  flags a D_d near 0 (1e-300 of the issue);
- `vdcgen compile` refuses a box with an unstable point in one line naming the point, k and the mode."""
import json

import numpy as np
import pytest
import yaml

from vdcgen.emit.manifest import c_sources
from vdcgen.controller.params import is_gain
from vdcgen.cli import main
from vdcgen.controller import fault
from vdcgen.controller.params import CHECK, param_layout
from vdcgen.harness import Harness

from ..conftest import SPECS
from .conftest import need_cc

RIG = SPECS / "hydraulic_2dof.yaml"
BOX = CHECK["RETUNE_BOX"][0]


@pytest.fixture(scope="module")
def rig(emitted):
    need_cc()
    model, d = emitted["hydraulic_2dof"]
    lib = Harness.from_sources(c_sources(d))      # the library of test_emitted_c: one build
    return model, d, lib["hydraulic_2dof_params_conditions"], lib["hydraulic_2dof_controller_step"]


def _code(check, P) -> int:
    return int(np.asarray(check(P)[0]).ravel()[0])


def _expected_box(model):
    """lo, hi of every boxed block from the spec's YAML by hand: scale x the spec's value."""
    raw = yaml.safe_load(RIG.read_text())
    values = {"D_d": raw["impedance"]["D_d"], "K_d": raw["impedance"]["K_d"]}
    for a in raw["actuators"]:
        values[f"{a['joint']}.k_x"] = [a["control"]["k_x"]]
        values[f"{a['joint']}.k_f"] = [a["control"]["k_f"]]
    out = {}
    for gain, rng in raw["retune"].items():
        a, b = (np.broadcast_to(np.asarray(e, float), len(values[gain])) for e in rng["scale"])
        v = np.asarray(values[gain], float)
        out[gain] = (a * v, b * v)
    return out


def test_box_in_manifest_and_header_is_the_specs(rig):
    model, d, _, _ = rig
    man = json.loads((d / "manifest.json").read_text())
    entries = {e["name"]: e for e in man["params_layout"]["entries"]}
    expected = _expected_box(model)
    assert set(expected) == {"D_d", "K_d", "lift.k_x", "lift.k_f", "tilt.k_x", "tilt.k_f"}
    for gain, (lo, hi) in expected.items():
        np.testing.assert_array_equal(entries[gain]["lo"], lo)
        np.testing.assert_array_equal(entries[gain]["hi"], hi)
    default = man["params_layout"]["default"]
    for name, e in entries.items():           # every other gain: its spec value only; θ bounds and the
        if name in expected:                   # supervision's parameters unboxed
            continue
        gain = is_gain(name) or name.endswith(".rho") or name == "condition_1"
        if not gain or name.startswith("Lambda_"):
            assert e["lo"] is None and e["hi"] is None, name
        else:
            assert e["lo"] == e["hi"] == default[e["start"]:e["start"] + e["size"]], name
    h = (d / "hydraulic_2dof.h").read_text()
    assert "extern const casadi_real hydraulic_2dof_params_lo[HYDRAULIC_2DOF_PARAMS_SIZE];" in h
    assert f"#define HYDRAULIC_2DOF_PARAMS_RETUNE_BOX {BOX}" in h


def test_params_check_and_step_refuse_exactly_outside_the_box(rig):
    model, d, check, step = rig
    from ..controller.test_step_numeric import operating_point
    man = json.loads((d / "manifest.json").read_text())
    lay = param_layout(model)
    P0 = np.array(man["params_layout"]["default"])
    lo = np.full(len(P0), -np.inf)
    hi = np.full(len(P0), np.inf)
    for e in man["params_layout"]["entries"]:
        if e["lo"] is not None:
            lo[e["start"]:e["start"] + e["size"]], hi[e["start"]:e["start"] + e["size"]] = e["lo"], e["hi"]
    rng = np.random.default_rng(3)
    x, a = operating_point(model, rng)
    args = (x, a["chi_d"], a["dchi_d"], np.zeros(2), a["f_d"], a["q"], a["dq"], a["pa"], a["pb"], a["pa"] * 0)
    names = step.output_names

    def run(P):
        out = dict(zip(names, step(*args, P)))
        return int(np.asarray(out["fault"]).ravel()[0]), np.asarray(out["u"]).ravel()

    varied = np.flatnonzero(np.isfinite(lo) & (lo < hi))
    assert len(varied) == 6
    for _ in range(20):                                     # inside: no bit, no fault
        P = P0.copy()
        P[varied] = rng.uniform(lo[varied], hi[varied])
        assert _code(check, P) == 0
        assert run(P)[0] == 0
    boxed = np.flatnonzero(np.isfinite(lo))
    for i in boxed:                                         # one ulp outside either end: refused
        for end, direction in ((lo[i], -np.inf), (hi[i], np.inf)):
            P = P0.copy()
            P[i] = np.nextafter(end, direction)
            assert _code(check, P) & BOX, (i, P[i])
            code, u = run(P)
            assert code & fault.BIT["PARAMS_INVALID"] and np.all(u == 0.0), i
    P = P0.copy()                                           # the retune: K_d,y x 10
    P[lay["K_d"].start + 1] *= 10
    assert _code(check, P) == BOX and run(P)[0] & fault.BIT["PARAMS_INVALID"]
    P = P0.copy()                                           # the projection bounds are not boxed
    P[lay[f"{lay.objects[0]}.theta_hi"]] *= 1.1
    assert _code(check, P) == 0


def test_filter_and_overflow_bits_follow_the_arithmetic(rig):
    model, _, check, _ = rig
    lay = param_layout(model)
    from vdcgen.controller.params import default_params
    P0 = default_params(model)
    Ts = model.spec.sample_time
    # the box holds filter_cutoff at the spec's value: look only at the FILTER bit
    f1 = np.finfo(float).eps / (8 * np.pi * Ts)             # near α = 1
    f0 = 1075 * np.log(2.0) / (2 * np.pi * Ts)              # near α = 0
    cutoffs = [5e-324, 1e-300, 0.0, -1.0] + list(f1 * np.geomspace(0.5, 2.0, 41)) + list(f0 * np.linspace(0.999, 1.001, 41))
    import casadi as ca
    from vdcgen.controller.filters import lowpass_factor
    c = ca.SX.sym("c")
    step_alpha = ca.Function("alpha", [c], [lowpass_factor(c, Ts)])   # α as the step computes it (E-25)
    seen = set()
    for fc in cutoffs:
        P = P0.copy()
        P[lay["filter_cutoff"]] = fc
        alpha = float(step_alpha(fc))
        bad = not (0.0 < alpha < 1.0)
        assert bool(_code(check, P) & CHECK["FILTER"][0]) == bad, (fc, alpha)
        seen.add(bad)
    assert seen == {True, False}
    for D, bad in ((1e-300, True), (5e-324, True), (1e-200, True), (model.spec.impedance.D_d[1][1], False)):
        P = P0.copy()
        P[lay["D_d"].start + 1] = D
        assert bool(_code(check, P) & CHECK["OVERFLOW"][0]) == bad, D


def _spec_with(tmp_path, retune: str, name="rig_retuned.yaml"):
    text = RIG.read_text()
    text = text[:text.index("\nretune:")] + "\n" + retune
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("retune, where, what", [
    ("retune:\n  K_D: {scale: [0.5, 2]}\n", "retune.K_D", "did you mean 'K_d'"),
    ("retune:\n  Lambda_f: [1.0e-6, 1.0e-3]\n", "retune.Lambda_f", "Condition 1"),
    ("retune:\n  K_d: {scale: [1.5, 2]}\n", "retune.K_d.scale", "does not contain 1"),
    ("retune:\n  K_d: [2.0e4, 1.0e4]\n", "retune.K_d", "not in order"),
    ("retune:\n  D_d: [[0, 1000], [2.0e5, 4000]]\n", "retune.D_d", "must be > 0"),
    ("retune:\n  K_d: [[1, 2, 3], [4, 5, 6]]\n", "retune.K_d", "has 3 entries"),
    ("retune:\n  lift.k_x: [1.0, 2.0]\n", "retune.lift.k_x", "does not contain the spec's value"),
])
def test_bad_retune_sections_are_one_line_exit_2(tmp_path, capsys, retune, where, what):
    p = _spec_with(tmp_path, retune)
    assert main(["compile", str(p), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert str(p) in err and where in err and what in err, err
    assert not (tmp_path / "out").exists()


def test_compile_refuses_an_unstable_box_naming_the_point(tmp_path, capsys):
    """D_d,y down to half Table I's: the stand-in's loop has a 35 Hz mode outside the unit circle there
    (docs/zwidth.md: the Z-width boundary is a lower bound on D_d,y)."""
    p = _spec_with(tmp_path, "retune:\n  D_d: {scale: [[1.0, 0.5], [1.0, 1.0]]}\n")
    assert main(["compile", str(p), "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert "verifying the retune box" in err[0]
    last = err[-1]
    assert "D_d[1]=lo" in last and "unstable" in last and " Hz" in last and "|z| = 1.0" in last, last
    assert not (tmp_path / "out").exists()


def _rig_model(retune: str | None = None):
    from vdcgen.model import Model
    from vdcgen.spec import parse_spec
    text = RIG.read_text()
    if retune is not None:
        text = text[:text.index("\nretune:")] + "\n" + retune
    return Model(parse_spec(text, str(RIG)))


def test_gain_points_are_the_stated_design():
    from vdcgen.analysis.retune import gain_points
    lay = param_layout(_rig_model())                        # 6 varied entries: 2^6 > 16, the design
    box = lay.box
    design, pts = gain_points(lay, box)
    d = len(box.varied)
    assert design == "design" and d == 6 and len(pts) == 1 + 2 * d + 2
    lo, hi, spec = box.lo, box.hi, box.spec_values[box.index]
    singles = 0
    for p in pts:
        x = p.params[box.index]
        assert np.all((x == lo) | (x == hi) | (x == spec)), p.name
        np.testing.assert_array_equal(np.delete(p.params, box.index), np.delete(box.spec_values, box.index))
        off = np.flatnonzero(x != spec)
        singles += len(off) == 1
        if p.name == "all lo":
            np.testing.assert_array_equal(x[box.varied], lo[box.varied])
        if p.name == "all hi":
            np.testing.assert_array_equal(x[box.varied], hi[box.varied])
    assert singles == 2 * d - sum(1 for k in box.varied if lo[k] == spec[k] or hi[k] == spec[k])
    lay2 = param_layout(_rig_model("retune:\n  D_d: {scale: [[1, 0.8], [1, 2]]}\n  K_d: {scale: [[1, 0.5], [1, 2]]}\n"))
    design, pts = gain_points(lay2, lay2.box)               # 2 varied entries: the 4 vertices and the spec
    corners = {tuple(p.params[lay2.box.index][lay2.box.varied]) for p in pts[1:]}
    assert design == "vertices" and len(pts) == 5 and corners == {(1760.0, 5500.0), (1760.0, 22000.0),
                                                                  (4400.0, 5500.0), (4400.0, 22000.0)}


def test_a_cached_verdict_is_believed_only_with_its_hash(tmp_path):
    from vdcgen.analysis.retune import _keep, _verified
    entry = tmp_path / "retune" / "k.json"
    _keep(entry, {"spec": "x", "points": 15})
    warned = []
    assert _verified(entry, warned.append) and not warned
    doc = json.loads(entry.read_text())
    doc["body"]["points"] = 16                              # edited: not believed, one warning line
    entry.write_text(json.dumps(doc))
    assert not _verified(entry, warned.append) and len(warned) == 1 and "does not match" in warned[0]
    entry.write_text(entry.read_text()[:20])               # truncated
    assert not _verified(entry, warned.append) and len(warned) == 2
    assert not _verified(tmp_path / "absent.json", warned.append) and len(warned) == 2
