"""A spec that gives no controller is refused in one line, exit 2, with nothing written (issue 21):
a moving joint without an actuator above {G} by every command (the parser: spec/parse/tree.py,
check_passive), no contact or impedance section by `compile` and `export-fmu`, which would emit
no step (spec/parse/controllable.py)."""
from __future__ import annotations

import pytest

from vdcgen.cli import main

from ..conftest import SPECS

SIX = (SPECS / "serial_6dof.yaml").read_text()


def _one_line(capsys) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in cap.err + cap.out, cap.err
    return lines[0]


@pytest.mark.parametrize("command", ["validate", "compile", "check", "graph", "zwidth"])
def test_an_unactuated_moving_joint_is_refused(tmp_path, capsys, command):
    spec = tmp_path / "bare.yaml"
    spec.write_text(SIX.replace("  - {name: m6, joint: j6, type: ideal, effort_limit: 10.0}\n", ""))
    out = tmp_path / "out"
    extra = {"compile": ["-o", str(out)], "graph": ["-o", str(tmp_path / "g.dot")], "zwidth": ["--out", str(out)]}
    assert main([command, str(spec), *extra.get(command, [])]) == 2
    line = _one_line(capsys)
    assert line.startswith(f"error: {spec}:") and ": joints[5]: joint 'j6' has no actuator" in line
    assert not out.exists() and not (tmp_path / "g.dot").exists()


@pytest.mark.parametrize("cut, key", [("contact:", "contact"), ("impedance:", "impedance")])
def test_compile_refuses_a_spec_without_a_controller(tmp_path, capsys, cut, key):
    """Without contact (and so impedance), or without impedance, the spec is valid (its dynamics and
    graph), but compile would emit no step: exit 2 naming the section, nothing written."""
    spec = tmp_path / "dynamics_only.yaml"
    text = SIX[:SIX.index(cut)] + (SIX[SIX.index("control:"):] if key == "impedance" else "")
    spec.write_text(text)
    assert main(["validate", str(spec)]) == 0
    capsys.readouterr()
    out = tmp_path / "out"
    assert main(["compile", str(spec), "-o", str(out)]) == 2
    line = _one_line(capsys)
    assert f": {key}: the spec has no {key} section, so vdcgen compile has no controller step to emit" in line
    assert line.startswith(f"error: {spec}") and not out.exists()
    assert main(["export-fmu", str(spec), "-o", str(tmp_path / "x.fmu")]) == 2
    assert "vdcgen export-fmu has no controller step" in _one_line(capsys) and not (tmp_path / "x.fmu").exists()
