"""The loop analysis on a 3-D task (issue 21): `check`'s closed-loop item and `zwidth`'s plane press
along the contact plane's normal whatever the task axes; what cannot be evaluated is "not
checked" and fails (docs/check.md, docs/zwidth.md).

The oracle of the verdicts is the nonlinear simulation (`vdcgen simulate`: the compiled C
controller against the plant, contact friction on), read through its own sustained-oscillation
detector (vdcgen.sim.oscillation), never the linearisation itself.
"""
from __future__ import annotations

import json

import pytest

from vdcgen.cli import main

from .three_d import arm_spec, press


def _check(capsys, *args):
    code = main(["check", *args, "--json"])
    doc = json.loads(capsys.readouterr().out)
    return code, doc, {i["name"]: i for i in doc["items"]}


@pytest.mark.parametrize("D_z, stable", [(None, True), (40.0, False)])
def test_check_presses_along_z_and_agrees_with_the_simulation(tmp_path, capsys, D_z, stable):
    """The spec's D_d,z = 400 N s/m holds the 100 N press; a tenth of it (the plane's first column,
    below) has a 141 Hz mode outside the unit circle, and the simulation oscillates."""
    spec, sc = arm_spec(tmp_path), press(tmp_path, D_z=D_z)
    code, doc, items = _check(capsys, str(spec), "--scenario", str(sc))
    item = items["closed_loop"]
    assert item["evaluated"] and item["required"] and doc["not_checked"] == []
    d = item["details"]
    assert d["compliant_axis"] == {"axis": "z", "axis_index": 2, "normal": [0.0, 0.0, 1.0], "alignment": 1.0}
    contact = d["in contact at k = 1e+05 N/m"]
    assert d["free space"]["stable"] and contact["stable"] is stable and item["holds"] is stable
    assert code == (0 if stable else 1)
    out = tmp_path / "sim"
    main(["simulate", str(spec), "--scenario", str(sc), "--out", str(out)])
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finite"] and summary["oscillating"] is (not stable), summary["oscillation_hz"]


def test_zwidth_plane_varies_the_z_axis(tmp_path, capsys):
    """The plane is over (D_d,z, K_d,z) around the spec's (400, 2000), not y's (400, 1e4); its row
    at the spec's K_d,z is stable at D_d,z = 400 and unstable at 40, as simulated above."""
    out = tmp_path / "zw"
    assert main(["zwidth", str(arm_spec(tmp_path)), "--scenario", str(press(tmp_path)), "--k", "1e5:1e6",
                 "--points", "1", "--plane-points", "3", "--out", str(out)]) == 0
    assert "K_d,z" in capsys.readouterr().out
    p = json.loads((out / "zwidth.json").read_text())["plane"]
    assert (p["axis"], p["axis_index"], p["alignment"]) == ("z", 2, 1.0)
    assert p["spec_point"] == {"D_d_N_s_per_m": 400.0, "K_d_N_per_m": 2000.0}
    assert p["D_d_N_s_per_m"] == pytest.approx([40.0, 400.0, 4000.0])
    assert p["K_d_N_per_m"] == pytest.approx([200.0, 2000.0, 20000.0])
    assert p["stable"][1][:2] == [False, True]


def test_a_tilted_plane_presses_along_the_most_aligned_task_axis(tmp_path, capsys):
    """A plane with the normal (0, 0.6, 0.8): the compliant axis is z, and the item says cos = 0.8."""
    sc = press(tmp_path, "press-tilted", plane="{point: [0.5136, -0.1392, 0.1998], normal: [0.0, 0.6, 0.8]}",
               delta="[0.0, -0.0186, -0.0248]", f_d="[0.0, 30.0, -40.0]")
    code, doc, items = _check(capsys, str(arm_spec(tmp_path)), "--scenario", str(sc))
    item = items["closed_loop"]
    assert item["evaluated"] and item["details"]["compliant_axis"]["axis"] == "z"
    assert item["details"]["compliant_axis"]["alignment"] == pytest.approx(0.8)
    assert "the task axis most nearly along the normal (0, 0.6, 0.8): cos = 0.800" in item["statement"]
    assert "in contact at k = 1e+05 N/m" in item["details"]


def test_the_stand_in_of_a_3d_task_presses_along_z(tmp_path, capsys):
    """Without --scenario (the spec has no scenario folder): the stand-in presses 0.25 m along z into
    a table through the tool; K_d,z 0.25 m deep asks 500 N, beyond m2's 150 N m, and the item
    fails naming it (evaluated, not skipped)."""
    code, doc, items = _check(capsys, str(arm_spec(tmp_path)))
    item = items["closed_loop"]
    assert code == 1 and item["evaluated"] and not item["holds"]
    assert item["details"]["scenario"] == "spec-default" and item["details"]["compliant_axis"]["axis"] == "z"
    assert "m2 cannot hold" in item["headline"]


def test_a_required_item_that_cannot_be_evaluated_fails_as_not_checked(tmp_path, capsys):
    """A position task on x, y of an arm whose gravity is −z: no task axis presses a horizontal
    table, so there is no stand-in, and a scenario's table cannot be pressed; exit 1, never
    "all required conditions hold"."""
    spec = arm_spec(tmp_path, "torque_arm_xy", "[x, y]")
    code, doc, items = _check(capsys, str(spec))
    item = items["closed_loop"]
    assert code == 1 and doc["not_checked"] == ["closed_loop"] and doc["failures"] == ["closed_loop"]
    assert not item["evaluated"] and not item["holds"] and "no stand-in" in item["details"]["not_checked"]
    assert main(["check", str(spec)]) == 1
    out = capsys.readouterr().out
    assert "all required conditions hold" not in out and "FAILED: closed_loop (not checked: no default case:" in out
    assert "| closed_loop | **not checked** | yes |" in out

    table = tmp_path / "table-xy.yaml"
    table.write_text("name: table-xy\nstart: [0.5136, -0.1392]\npath: [{duration: 1.0}]\nsurface: 0.1998\n"
                     "noise: false\n")
    code, doc, items = _check(capsys, str(spec), "--scenario", str(table))
    item = items["closed_loop"]
    assert code == 1 and doc["not_checked"] == ["closed_loop"] and item["details"]["free space"]["stable"]
    assert "has no component along the task's linear axes ['x', 'y']" in item["headline"]


def test_the_shipped_timber_crane_is_never_approved_unevaluated(capsys):
    """The 4-DOF timber crane (a 3-D task, gravity −z): whatever the simulator can run of it today
    (its passive grapple), check exits 0 only with the closed loop evaluated and holding; an item
    it cannot evaluate is "not checked" with why, and exit 1, with or without a scenario."""
    from ..conftest import SPECS
    for extra in ([], ["--scenario", "log-press"]):
        code, doc, items = _check(capsys, str(SPECS / "timber_crane_4dof.yaml"), *extra)
        item = items["closed_loop"]
        assert (code == 0) == (doc["ok"] and item["evaluated"] and item["holds"])
        if not item["evaluated"]:
            assert code == 1 and doc["not_checked"] == ["closed_loop"] and item["details"]["not_checked"]
