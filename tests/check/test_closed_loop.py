"""The closed-loop item of `vdcgen check`: required where a plant and an environment are given,
and never "all hold" for a loop that oscillates (docs/check.md, docs/zwidth.md)."""
import json

from vdcgen.cli import main

from ..conftest import SPECS

RIG, CRANE = str(SPECS / "hydraulic_2dof.yaml"), str(SPECS / "crane_3dof.yaml")


def _check(capsys, *args):
    code = main(["check", *args, "--json"])
    doc = json.loads(capsys.readouterr().out)
    return code, doc, {i["name"]: i for i in doc["items"]}


def test_rig_loop_is_stable_at_the_spec_default_and_at_impedance_2(capsys):
    """Both hold, the nonlinear evidence included (the rig's friction_smoothing 1e-2; with 1e-3 the
    default case limit-cycles: tests/check/test_evidence.py)."""
    for extra in ([], ["--scenario", "impedance-2"]):
        code, doc, items = _check(capsys, RIG, *extra)
        item = items["closed_loop"]
        assert code == 0 and item["required"] and item["holds"]
        assert item["details"]["free space"]["stable"] and any(k.startswith("in contact") for k in item["details"])


def test_crane_with_its_old_gains_fails_and_names_the_mode(capsys, tmp_path):
    """The crane as first shipped (K = 2e4, a 10 Hz filter on the estimated force) has a 42 Hz mode
    outside the unit circle, in free space too; check names it. The shipped crane holds."""
    text = (SPECS / "crane_3dof.yaml").read_text()
    old = text.replace("K: [5.0e3, 5.0e3, 5.0e3, 5.0e3, 5.0e3, 5.0e3]", "K: [2.0e4, 2.0e4, 2.0e4, 2.0e4, 2.0e4, 2.0e4]")
    old = old.replace("force_filter: 0.4 ", "force_filter: 10.0 ")
    assert old != text
    (tmp_path / "crane_old.yaml").write_text(old)
    code, doc, items = _check(capsys, str(tmp_path / "crane_old.yaml"))
    assert code == 1 and doc["failures"] == ["closed_loop"]
    assert "Hz mode" in items["closed_loop"]["headline"] and "free space" in items["closed_loop"]["headline"]
    main(["check", str(tmp_path / "crane_old.yaml")])
    out = capsys.readouterr().out
    assert "all required conditions hold" not in out and "FAILED: closed_loop (free space:" in out
    assert _check(capsys, CRANE)[0] == 0


def test_an_oscillating_contact_fails_check(tmp_path, capsys):
    """The rig with a 2 Hz force filter on a 1e6 N/m surface limit-cycles (test_agreement)."""
    sc = tmp_path / "stiff.yaml"
    sc.write_text("name: stiff\nstart: [2.0, -0.5]\npath: [{duration: 2.0, to: [2.0, -1.0]}]\nsurface: -0.75\n"
                  "contact: {k: 1.0e+6}\nforce: measured\nspec_overrides: {contact: {force_filter: 2.0}}\n")
    code, doc, items = _check(capsys, RIG, "--scenario", str(sc))
    d = items["closed_loop"]["details"]
    assert code == 1 and d["free space"]["stable"] and not d["in contact at k = 1e+06 N/m"]["stable"]
    assert 10 < d["in contact at k = 1e+06 N/m"]["worst_mode_hz"] < 25


def test_free_space_scenario_checks_free_space_only(capsys):
    code, doc, items = _check(capsys, RIG, "--scenario", "free-space")
    assert code == 0 and list(items["closed_loop"]["details"]) == ["scenario", "k_N_per_m", "delay_samples", "free space",
                                                                       "nonlinear_evidence"]


def test_no_plant_is_not_checked_and_fails(capsys, tmp_path):
    """A spec without contact and impedance sections (its dynamics only): the closed loop and the
    impedance layer cannot be evaluated, so check fails (exit 1) and says "not checked"."""
    text = (SPECS / "serial_6dof.yaml").read_text()
    spec = tmp_path / "bare.yaml"
    spec.write_text(text[:text.index("contact:")])
    code, doc, items = _check(capsys, str(spec))
    assert code == 1 and doc["not_checked"] == doc["failures"] == ["impedance_layer", "closed_loop"]
    assert "no contact section" in items["closed_loop"]["details"]["not_checked"]
    assert all(i["holds"] for i in doc["items"] if i["evaluated"])


def test_torque_arm_loop_is_stable_at_its_own_pressing_scenario(capsys):
    """serial_6dof (ideal actuators, a 6-D task): without --scenario, its press-table."""
    code, doc, items = _check(capsys, str(SPECS / "serial_6dof.yaml"))
    d = items["closed_loop"]["details"]
    assert code == 0 and items["closed_loop"]["holds"] and d["scenario"] == "press-table"
    assert d["free space"]["stable"] and d["in contact at k = 1e+05 N/m"]["stable"]


OLD_SIX_DOF = """
contact: {frame: tool, axes: [x, y, z], force: measured}
impedance: {D_d: [400.0, 400.0, 400.0], K_d: [4000.0, 4000.0, 4000.0], gains: condition_1}
control:
  default: {K: [200.0, 200.0, 200.0, 20.0, 20.0, 20.0], rho: 1.0e-3}
  redundancy: {null_space_gain: 0.0, posture: [-0.16, 0.69, -1.61, -2.07, 0.91, 1.4]}
"""


def test_six_dof_with_its_first_gains_fails_at_the_wrist(capsys, tmp_path):
    """serial_6dof as first shipped (K_A = diag(200 I, 20 I) on every link, Ts·M⁻¹K up to 49 at
    the wrist, issue 12): check passed it; its sampled loop is unstable in free space."""
    text = (SPECS / "serial_6dof.yaml").read_text()
    (tmp_path / "six_old.yaml").write_text(text[:text.index("contact:")] + OLD_SIX_DOF)
    sc = tmp_path / "hold.yaml"
    sc.write_text("name: hold\nstart: [0.5136, -0.1392, 0.2298]\npath: [{duration: 1.0}]\nsurface: null\n")
    code, doc, items = _check(capsys, str(tmp_path / "six_old.yaml"), "--scenario", str(sc))
    assert code == 1 and doc["failures"] == ["closed_loop"]
    assert "free space" in items["closed_loop"]["headline"]


def test_a_bad_scenario_exits_2(capsys):
    assert main(["check", RIG, "--scenario", "no-such-scenario"]) == 2
    assert "no scenario named" in capsys.readouterr().err
