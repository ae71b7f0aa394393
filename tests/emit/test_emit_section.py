"""The spec's `emit:` section (vdcgen/spec/parse/emit.py, vdcgen.emit.config.resolve): the
command's options win, then the section, then the defaults; a board or type vdcgen does not know,
and a value a float build cannot hold, exit 2 with the spec's line before anything is written."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from vdcgen.emit.config import resolve
from vdcgen.spec import parse_spec

RIG = (Path(__file__).resolve().parents[2] / "specs" / "hydraulic_2dof.yaml").read_text()


def _spec(extra: str):
    return parse_spec(RIG + "\n" + extra, "rig.yaml")


@pytest.mark.parametrize("section, options, expected", [
    ("", {}, ("double", "host", False)),
    ("emit: {real: float}", {}, ("float", "host", False)),
    ("emit: {target: cortex-m4f}", {}, ("float", "cortex-m4f", True)),          # the board's type and footprint
    ("emit: {target: cortex-m4f, real: double, footprint: false}", {}, ("double", "cortex-m4f", False)),
    ("emit: {real: float, target: armhf}", {"real": "double", "target": "host"}, ("double", "host", False)),
    ("emit: {footprint: true}", {"footprint": False}, ("double", "host", False)),
])
def test_the_commands_options_win_then_the_section_then_the_defaults(section, options, expected):
    cfg = resolve(_spec(section), **options)
    assert (cfg.real, cfg.target, cfg.measures_footprint) == expected


def _compile(tmp_path, text: str, *args):
    spec = tmp_path / "rig.yaml"
    spec.write_text(text)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "vdcgen.cli", "compile", str(spec), "-o", str(out), *args],
                       capture_output=True, text=True)
    return r, out


@pytest.mark.parametrize("extra, message", [
    ("emit: {target: cortex-m7}", "emit.target: 'cortex-m7' is not a board vdcgen knows; expected one of host"),
    ("emit: {real: half}", "emit.real: 'half' is not allowed; expected one of: double, float"),
    ("emit: {footprint: 1}", "emit.footprint: is"),
    ("emit: {precision: float}", "emit.precision"),
])
def test_a_bad_emit_section_is_one_line_with_its_line_and_exit_2(tmp_path, extra, message):
    r, out = _compile(tmp_path, RIG + "\n" + extra + "\n")
    line = RIG.count("\n") + 2
    assert r.returncode == 2 and not out.exists(), r.stderr
    assert r.stderr.count("\n") == 1 and f"rig.yaml:{line}: {message}" in r.stderr, r.stderr


def test_double_on_a_single_precision_fpu_with_a_footprint_is_refused_before_any_work(tmp_path):
    """libgcc's software doubles are not bounded by the footprint: the option or the key, named."""
    r, out = _compile(tmp_path, RIG, "--target", "cortex-m4f", "--real", "double")
    assert r.returncode == 2 and not out.exists() and r.stderr.count("\n") == 1, r.stderr
    assert "vdcgen compile: --real: double on cortex-m4f" in r.stderr and "--no-footprint" in r.stderr
    r, out = _compile(tmp_path, RIG + "\nemit: {target: cortex-m4f, real: double}\n")
    assert r.returncode == 2 and f"rig.yaml:{RIG.count(chr(10)) + 2}: emit.real: double on cortex-m4f" in r.stderr, r.stderr
    cfg = resolve(_spec("emit: {target: cortex-m4f, real: double, footprint: false}"))
    assert (cfg.real, cfg.measures_footprint) == ("double", False)


def test_export_fmu_reads_the_section_and_refuses_an_unknown_board(tmp_path):
    spec = tmp_path / "rig.yaml"
    spec.write_text(RIG + "\nemit: {target: bogus}\n")
    r = subprocess.run([sys.executable, "-m", "vdcgen.cli", "export-fmu", str(spec), "-o", str(tmp_path / "x.fmu")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "emit.target: 'bogus' is not a board" in r.stderr and not (tmp_path / "x.fmu").exists()


def test_a_float_build_refuses_a_value_below_floats_smallest_normal_at_its_line(tmp_path):
    text = RIG.replace("friction_smoothing: 1.0e-2}", "friction_smoothing: 1.0e-40}", 1)
    line = text[:text.index("1.0e-40")].count("\n") + 1
    r, out = _compile(tmp_path, text, "--real", "float")
    assert r.returncode == 2 and not out.exists(), r.stderr
    assert f"rig.yaml:{line}: actuators[0].control.friction_smoothing: 1e-40 is below float's smallest normal" \
        in r.stderr, r.stderr
    r, _ = _compile(tmp_path, text + "\nemit: {real: float}\n")           # the same through the section
    assert r.returncode == 2 and "below float's smallest normal" in r.stderr


def test_compile_follows_the_section_end_to_end(tmp_path):
    r, out = _compile(tmp_path, RIG + "\nemit: {real: float}\n")
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "manifest.json").read_text())
    assert doc["real"]["type"] == "float" and doc["target"] == "host"
    assert "#define casadi_real float\n" in (out / "hydraulic_2dof.h").read_text()
