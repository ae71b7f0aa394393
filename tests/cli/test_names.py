"""Specs by name (issue 21, item 5): `vdcgen list` shows every file in specs/, and every command's
SPEC is a path or a shipped spec's name (vdcgen.resources.shipped_file): an existing path wins,
an unknown name exits 2 with one line and the shipped names.

What is expected is computed from the specs/ folder and read with PyYAML, not with vdcgen's
loader; which specs a scenario is for is checked against simulate's own preflight."""
import json
import tempfile
from pathlib import Path

import pytest
import yaml

from vdcgen.cli import _spec, build_parser, main
from vdcgen.errors import SpecError
from vdcgen.resources import SPECS_DIR, SWEEPS_DIR, shipped_file

from ..conftest import ROOT, SPECS
from .test_output_paths import one_error_line

NAMES = sorted(p.stem for p in SPECS.glob("*.yaml"))        # the shipped specs, from the folder


def listed(capsys, *argv) -> str:
    assert main(["list", *argv]) == 0
    return capsys.readouterr().out


def test_the_package_folder_is_the_repositorys_specs():
    assert SPECS_DIR.resolve() == SPECS.resolve() and len(NAMES) >= 4


def sections(text: str) -> dict:
    """The text listing as {(section, group): [names]}: each block's first word is its section,
    a scenario group is a line indented by two."""
    out = {}
    for block in text.strip().split("\n\n"):
        head, *lines = block.splitlines()
        section, group = head.split()[0], ""
        for ln in lines:
            if section == "scenarios" and not ln.startswith("    "):
                group = ln.strip()
            else:
                out.setdefault((section, group), []).append(ln.split()[0])
    return out


def test_list_shows_every_file_in_specs(capsys):
    """Every file under specs/ is listed once, by the name a command takes, in its section."""
    doc = json.loads(listed(capsys, "--json"))
    files = [e["file"] for kind in ("specs", "scenarios", "studies") for e in doc[kind]]
    assert sorted(files) == sorted(str(p.relative_to(SPECS)) for p in SPECS.rglob("*") if p.is_file())
    expected = {("specs", ""): NAMES, ("studies", ""): sorted(p.stem for p in (SPECS / "sweeps").glob("*.yaml")),
                ("scenarios", "shared, in scenarios/"): sorted(p.stem for p in (SPECS / "scenarios").glob("*.yaml"))}
    for d in sorted(p for p in (SPECS / "scenarios").iterdir() if p.is_dir()):
        stems = sorted(p.stem for p in d.glob("*.yaml"))
        if d.name in NAMES:
            expected["scenarios", f"{d.name}'s own, in scenarios/{d.name}/"] = stems
        else:
            expected["scenarios", f"the set {d.name}/ in scenarios/{d.name}/"] = [f"{d.name}/{s}" for s in stems]
    assert sections(listed(capsys)) == expected
    assert ("scenarios", "the set faults/ in scenarios/faults/") in expected and len(expected) >= 6


def test_list_describes_each_file_as_written(capsys):
    """A spec: the first sentence of its opening comment and its moving joints and task axes; a
    scenario or study: its `description:` (PyYAML reads the files here)."""
    doc = json.loads(listed(capsys, "--json"))
    for e in doc["specs"]:
        text = (SPECS / e["file"]).read_text()
        comment = " ".join(" ".join(ln.lstrip("#").strip() for ln in text.split("\nname:")[0].splitlines()).split())
        assert e["description"] and comment.startswith(e["description"]) and e["description"][-1] in ".!?"
        data = yaml.safe_load(text)
        moving, axes = [j["name"] for j in data["joints"] if j["type"] != "fixed"], data["contact"]["axes"]
        passive = len(set(moving) - {a["joint"] for a in data["actuators"]})
        joints = f"{len(moving) - passive} joints" + (f" + {passive} passive" if passive else "")
        assert e["facts"].startswith(f"{joints},")
        assert e["facts"].endswith(f"{len(axes)}-D task {', '.join(axes)}")
    for e in doc["scenarios"] + doc["studies"]:
        assert e["description"] == " ".join(yaml.safe_load((SPECS / e["file"]).read_text())["description"].split())


def test_list_says_which_specs_a_scenario_is_for(capsys):
    """`for` holds exactly the shipped specs for which simulate finds the scenario by its name and
    its preflight (vdcgen.sim.preflight.prepare: steps 1-5, nothing compiled) passes."""
    from vdcgen.sim.preflight import prepare
    from vdcgen.sim.scenario import load_scenario
    doc = json.loads(listed(capsys, "--json"))
    assert {s for e in doc["scenarios"] for s in e["for"]} == set(NAMES)    # every spec has some
    for e in doc["scenarios"]:
        runs = []
        for name in NAMES:
            spec = SPECS_DIR / f"{name}.yaml"
            try:
                scenario = load_scenario(e["name"], spec)
                with tempfile.TemporaryDirectory() as d:
                    prepare(spec, scenario, Path(d))
                if Path(scenario.file) == SPECS_DIR / e["file"]:
                    runs.append(name)
            except SpecError:
                pass
        assert e["for"] == runs, e


def spec_commands():
    """(command, its SPEC action) of every subcommand that takes a spec, from the parser itself."""
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return [(name, a) for name, p in sub.choices.items() for a in p._actions if a.dest == "spec"]


def test_every_spec_argument_takes_a_name():
    commands = dict(spec_commands())
    assert {"validate", "graph", "compile", "check", "simulate", "zwidth", "sweep", "export-fmu", "demo"} \
        <= set(commands)
    assert "import-urdf" not in commands and all(a.type is _spec for a in commands.values())


@pytest.mark.parametrize("command, action", spec_commands(), ids=[c for c, _ in spec_commands()])
@pytest.mark.parametrize("arg", ["hydrolic_2dof", "specs/hydraulic_2dof", "nowhere/hydraulic_2dof.yaml", "x" * 5000])
def test_an_unknown_name_exits_2_with_one_line(tmp_path, monkeypatch, capsys, command, action, arg):
    monkeypatch.chdir(tmp_path)
    assert main([command, action.option_strings[0], arg] if action.option_strings else [command, arg]) == 2
    line = one_error_line(capsys.readouterr().err)
    names = ", ".join(NAMES)
    assert line.startswith(f"error: {arg[:300]}") and len(line) < 800
    problem = "file not found" if "/" in arg else "no such file and no shipped spec of that name"
    assert f": <file>: {problem}; expected a path to a YAML file, or a shipped spec's name: {names}" in line
    assert ("(did you mean 'hydraulic_2dof'?)" in line) == ("hydr" in arg and "/" not in arg)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("arg", ["hydraulic_2dof", "hydraulic_2dof.yaml"])
def test_a_name_validates_from_anywhere(tmp_path, monkeypatch, capsys, arg):
    monkeypatch.chdir(tmp_path)
    assert main(["validate", arg]) == 0
    out = capsys.readouterr().out
    assert f"ok: {SPECS_DIR / 'hydraulic_2dof.yaml'} is valid" in out and "hydraulic_2dof" in out.splitlines()[0]
    assert main(["validate", "--json", *NAMES]) == 0                 # every shipped spec by its name
    assert [d["name"] for d in json.loads(capsys.readouterr().out)] == NAMES


def test_names_reach_check_graph_and_simulate(tmp_path, monkeypatch, capsys):
    """check (its report names the shipped file), graph, and simulate: serial_6dof's own scenario
    is found through the name (the rig has none of that name); the run stops at its --out, a file."""
    monkeypatch.chdir(tmp_path)
    assert main(["check", "hydraulic_2dof", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["file"] == str(SPECS_DIR / "hydraulic_2dof.yaml") and report["ok"]
    assert main(["graph", "serial_6dof", "-o", "g.dot"]) == 0 and (tmp_path / "g.dot").read_text().startswith("digraph")
    (tmp_path / "file").write_text("mine")
    for spec in ("serial_6dof", "serial_6dof.yaml"):
        assert main(["simulate", spec, "--scenario", "slide-table", "--out", "file"]) == 2
        assert "file: is a file; expected a directory" in one_error_line(capsys.readouterr().err)
    assert main(["simulate", "hydraulic_2dof", "--scenario", "slide-table", "--out", "file"]) == 2
    assert "no scenario named 'slide-table'" in one_error_line(capsys.readouterr().err)


def test_an_existing_path_wins_over_a_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "hydraulic_2dof.yaml").write_text((SPECS / "serial_6dof.yaml").read_text())
    (tmp_path / "hydraulic_2dof").write_text((SPECS / "crane_3dof.yaml").read_text())
    (tmp_path / "panda").mkdir()
    assert main(["validate", "--json", "hydraulic_2dof.yaml", "hydraulic_2dof", "serial_6dof"]) == 0
    assert [d["name"] for d in json.loads(capsys.readouterr().out)] == ["serial_6dof", "crane_3dof", "serial_6dof"]
    assert main(["validate", "panda"]) == 2                         # the directory, not the shipped panda
    assert "panda: <file>: is a directory" in one_error_line(capsys.readouterr().err)


def test_a_study_is_named_by_the_same_rule(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert shipped_file("robustness.yaml", SWEEPS_DIR, "study") == SWEEPS_DIR / "robustness.yaml"
    (tmp_path / "robustness.yaml").write_text("mine")
    assert shipped_file("robustness.yaml", SWEEPS_DIR, "study") == Path("robustness.yaml")
    with pytest.raises(SpecError, match="no such file and no shipped study of that name; expected a path to a "
                       "YAML file, or a shipped study's name: paper-flow, paper-law, robustness, stiffness-filter"):
        shipped_file("robust", SWEEPS_DIR, "study")


def test_the_wheel_ships_what_list_shows():
    """pyproject.toml's package data covers every folder `vdcgen list` reads (the wheel itself is
    built in tests/packaging/test_wheel.py)."""
    text = (ROOT / "pyproject.toml").read_text()
    assert '"vdcgen._specs" = ["*.yaml"]' in text and '"vdcgen._specs.sweeps" = ["*.yaml"]' in text
    assert '"vdcgen._specs.scenarios" = ["*.yaml", "*/*.yaml"]' in text
    assert not [p for p in (SPECS / "scenarios").glob("*/*/*") if p.is_file()]    # nothing deeper to ship
