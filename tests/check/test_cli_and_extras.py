"""`vdcgen check` from the CLI: exit codes, the redundancy item and the force-filter warning."""
import json

from vdcgen.cli import main
from vdcgen.spec import load_spec

from ..conftest import SPECS


def test_check_bad_spec_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SPECS / "hydraulic_2dof.yaml").read_text().replace("D_d: [1.0e5, 2.2e3]", "D_d: [1.0e5]"))
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "impedance.D_d" in err and "Traceback" not in err


def test_check_json_reference_rig(capsys):
    assert main(["check", str(SPECS / "hydraulic_2dof.yaml"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    items = {i["name"]: i for i in doc["items"]}
    assert items["theorem_2"]["holds"] and items["lemma_5"]["holds"]
    ff = items["force_filter"]                      # beyond the paper: flagged, not hidden
    cutoff = load_spec(SPECS / "hydraulic_2dof.yaml").contact.force_filter.cutoff
    assert ff["holds"] is False and ff["required"] is False and abs(ff["details"]["cutoff_hz"] - cutoff) < 1e-12


def test_check_crane_redundancy_item(capsys, tmp_path):
    report = tmp_path / "crane.md"
    assert main(["check", str(SPECS / "crane_3dof.yaml"), "--report", str(report)]) == 0
    capsys.readouterr()
    text = report.read_text()
    assert "## redundancy: holds" in text and "J(I − J_W⁺J) ≡ 0" in text


def test_validate_and_compile_speak_json(capsys, tmp_path):
    assert main(["validate", "--json", str(SPECS / "hydraulic_2dof.yaml")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["name"] == "hydraulic_2dof" and doc["valid"] and doc["n_dof"] == 2
    assert [j["name"] for j in doc["joints"]] == ["lift", "tilt"] and doc["contact"]["axes"] == ["x", "y"]
    out = tmp_path / "fw"
    assert main(["compile", str(SPECS / "hydraulic_2dof.yaml"), "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["output"] == str(out) and sorted(doc["files"]) == sorted(p.name for p in out.iterdir())
    assert "CMakeLists.txt" in doc["files"] and "hydraulic_2dof.pc.in" in doc["files"]


def test_every_help_ends_with_examples(capsys):
    from vdcgen.cli import EXAMPLES
    for command in [c for c in EXAMPLES if c] + [None]:
        assert main([command, "--help"] if command else ["--help"]) == 0
        text = capsys.readouterr().out
        assert "examples:" in text and EXAMPLES[command].split("\n")[0] in text
