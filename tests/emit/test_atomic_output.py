"""vdcgen compile: a failure never leaves a half-written directory, and the old output survives."""
import pytest

from vdcgen.cli import main
from vdcgen.emit import writer

from ..conftest import SPECS


def _snapshot(d):
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


def test_bad_spec_keeps_previous_output(tmp_path, capsys):
    out = tmp_path / "rig"
    assert main(["compile", str(SPECS / "hydraulic_2dof.yaml"), "-o", str(out)]) == 0
    before = _snapshot(out)
    bad = tmp_path / "bad.yaml"
    bad.write_text((SPECS / "hydraulic_2dof.yaml").read_text().replace("mass: 80.0", "mass: -80.0"))
    assert main(["compile", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bodies[0].mass" in err and "Traceback" not in err
    assert _snapshot(out) == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_internal_failure_exits_1_and_keeps_previous_output(tmp_path, capsys, monkeypatch):
    out = tmp_path / "rig"
    assert main(["compile", str(SPECS / "hydraulic_2dof.yaml"), "-o", str(out)]) == 0
    before = _snapshot(out)

    def broken(*a, **k):
        raise RuntimeError("simulated backend crash")
    monkeypatch.setattr(writer, "generate_c", broken)
    assert main(["compile", str(SPECS / "hydraulic_2dof.yaml"), "-o", str(out)]) == 1
    assert "simulated backend crash" in capsys.readouterr().err
    assert _snapshot(out) == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
