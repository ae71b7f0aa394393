"""`vdcgen zwidth`: bad input exits 2 in one line; a small map writes its JSON and figures."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from vdcgen.cli import main

ROOT = Path(__file__).resolve().parents[2]
RIG = str(ROOT / "specs" / "hydraulic_2dof.yaml")


@pytest.mark.parametrize("args, key", [
    (["--k", "1e3"], "--k"), (["--k", "1e4:1e3"], "--k"), (["--k", "a:b"], "--k"), (["--k", "0:1e3"], "--k"),
    (["--points", "0"], "--points"), (["--points", "x"], "--points"), (["--plane-k", "-1"], "--plane-k"),
    (["--plane-points", "99"], "--plane-points"), (["--scenario", "free-space"], "surface"),
    (["--scenario", "no-such-scenario"], "no scenario named"),
])
def test_bad_input_exits_2_in_one_line(tmp_path, capsys, args, key):
    assert main(["zwidth", RIG, "--out", str(tmp_path / "out"), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and key in err


def test_a_spec_the_plant_cannot_run_exits_2(tmp_path, capsys):
    text = (ROOT / "specs" / "serial_6dof.yaml").read_text()
    spec = tmp_path / "no_impedance.yaml"
    spec.write_text(text[:text.index("impedance:")] + text[text.index("control:"):])
    assert main(["zwidth", str(spec), "--out", str(tmp_path / "o")]) == 2
    assert "impedance" in capsys.readouterr().err


def test_a_torque_arm_has_a_map(tmp_path, capsys):
    """serial_6dof (ideal actuators, a 6-D task) at its own pressing scenario, press-table: stable
    from 1e4 to 1e7 N/m as tuned (issue 22: its 30 Hz force filter; without it 1e7 is unstable)."""
    out = tmp_path / "o"
    assert main(["zwidth", str(ROOT / "specs" / "serial_6dof.yaml"), "--k", "1e4:1e7", "--points", "2",
                 "--plane-points", "0", "--out", str(out)]) == 0
    doc = json.loads((out / "zwidth.json").read_text())
    assert doc["scenario"] == "press-table" and doc["free_space"]["stable"]
    assert [p["stable"] for p in doc["points"]] == [True, True]
    assert doc["k_max_stable_N_per_m"] == pytest.approx(1e7)


def test_an_output_directory_with_foreign_files_exits_2(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    assert main(["zwidth", RIG, "--scenario", "impedance-2", "--out", str(out), "--points", "2"]) == 2
    assert (out / "mine.txt").read_text() == "keep"


def test_small_map_writes_json_and_figures(tmp_path, capsys):
    out, extra = tmp_path / "out", tmp_path / "map.json"
    assert main(["zwidth", RIG, "--scenario", "impedance-2", "--k", "1e5:3e6", "--points", "3",
                 "--plane-points", "2", "--out", str(out), "--json", str(extra)]) == 0
    doc = json.loads((out / "zwidth.json").read_text())
    assert json.loads(extra.read_text()) == doc
    assert [p["k_N_per_m"] for p in doc["points"]] == pytest.approx([1e5, 5.477e5, 3e6], rel=1e-3)
    for p in doc["points"] + [doc["free_space"]]:
        assert {"k_N_per_m", "stable", "spectral_radius", "worst_mode_hz", "worst_mode_damping"} <= set(p)
    assert [p["stable"] for p in doc["points"]] == [True, False, False]      # the ramp filter: k_max ≈ 3.8e5
    assert 1e5 < doc["k_max_stable_N_per_m"] < 5.477e5 and doc["free_space"]["stable"]
    assert len(doc["plane"]["stable"]) == 2 and len(doc["plane"]["stable"][0]) == 2
    assert (out / "spectral_radius.png").stat().st_size > 0 and (out / "plane.png").stat().st_size > 0
    assert "k_max_stable" in capsys.readouterr().out
