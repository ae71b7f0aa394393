"""Bad specs give one clear SpecError: file, key path, line, what is wrong and what was expected.

Each bad spec is specs/hydraulic_2dof.yaml with exactly one fault (a single text replacement that
must match exactly once), so a test fails for its own fault and no other. Lines are located by a
marker string in the mutated text, not hard-coded, so editing the reference spec does not break them.

The same cases run through the CLI contract (`vdcgen validate SPEC` prints str(err) to stderr and
returns 2); those tests skip until vdcgen/cli.py exists.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from vdcgen.errors import SpecError
from vdcgen.spec import load_spec, parse_spec

SPECS = Path(__file__).resolve().parents[2] / "specs"
GOOD = (SPECS / "hydraulic_2dof.yaml").read_text()
GOOD = GOOD[:GOOD.index("\nretune:")] + "\n"    # its keys repeat the gains' (retune errors: tests/emit/test_retune_box.py)
FILE = "x.yaml"


def mutate(old: str, new: str, text: str = GOOD) -> str:
    """Replace `old` by `new`; `old` must occur exactly once, so there is exactly one fault."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in the reference spec"
    return text.replace(old, new)


def line_of(text: str, marker: str) -> int:
    """1-based line of the one line that contains `marker`."""
    hits = [i for i, line in enumerate(text.splitlines(), 1) if marker in line]
    assert len(hits) == 1, f"{marker!r} is on lines {hits}"
    return hits[0]


@dataclass
class Case:
    text: str
    path: str           # key path the error must name
    line: int | None    # line it must give (None: YAML has none)
    says: tuple[str, ...]  # words of the problem, the expectation and any hint


def case(text, path, line, *says):
    if isinstance(line, str):
        line = line_of(text, line)
    return Case(text, path, line, says)


def _extra_body(text=GOOD):
    return mutate("\njoints:", "  - name: extra\n    mass: 1.0\n    inertia: {ixx: 1, iyy: 1, izz: 1}\n\njoints:", text)


def _pedestal():
    """A valid variant: a pedestal body welded to base (so part of the base, in no subsystem)."""
    text = mutate("\njoints:\n", "  - name: pedestal\n    mass: 100.0\n    inertia: {ixx: 1, iyy: 1, izz: 1}\n\n"
                  "joints:\n  - {name: bolt, type: fixed, parent: base, child: pedestal}\n")
    parse_spec(text, file=FILE)
    return text


def _dup_body_case():
    text = mutate("  - name: tilt_link\n    mass", "  - name: lift_link   # duplicate\n    mass")
    return case(text, "bodies[1].name", "# duplicate", "duplicate name 'lift_link'", "expected unique names",
                "first used at bodies[0].name")


def _dup_joint_case():
    old = next(l for l in GOOD.splitlines() if l.startswith("  - name: tilt "))
    text = mutate(old + "\n", "  - name: lift   # duplicate\n")
    return case(text, "joints[1].name", "# duplicate", "duplicate name 'lift'", "expected unique names",
                "first used at joints[0].name")


def _range_case():
    text = mutate("limits: {lower: -0.17, upper: 1.40}", "limits: {lower: -1.50, upper: 1.40}")
    return case(text, "actuators[0].hydraulics.stroke", "stroke: 0.58", "the joint range [-1.5, 1.4] rad",
                "needs piston travel", "expected a stroke, x0 or joint limits such that 0 <= x <= stroke")


# id -> lazily built case (built inside the test, so a broken mutation fails one test, not collection)
CASES = {
    # ---- YAML level
    "yaml-syntax": lambda: case(mutate("    com: [0.80, 0.05, 0.0]", "     com: [0.80, 0.05, 0.0]"),
                                "<document>", "     com: [0.80", "YAML syntax error", "expected valid YAML"),
    "empty-file": lambda: case("", "<document>", 1, "empty", "expected a YAML mapping"),
    "only-comments": lambda: case("".join(l + "\n" for l in GOOD.splitlines() if l.startswith("#")),
                                  "<document>", 1, "empty", "expected a YAML mapping"),
    "document-is-list": lambda: case(yaml.safe_dump([yaml.safe_load(GOOD)]), "<document>", 1,
                                     "is a list", "expected a mapping"),
    "document-is-scalar": lambda: case(yaml.safe_dump(yaml.safe_load(GOOD)["name"]), "<document>", 1,
                                       "is a string", "expected a mapping"),
    "python-tag": lambda: case(mutate("name: hydraulic_2dof", 'name: !!python/object/apply:os.system ["echo hi"]'),
                               "name", "!!python", "YAML tag '!!python/object/apply:os.system' is not allowed",
                               "expected plain YAML"),
    "duplicate-key": lambda: case(mutate("    mass: 80.0\n", "    mass: 80.0\n    mass: 81.0\n"),
                                  "bodies[0].mass", "mass: 81.0", "duplicate key 'mass'", "expected each key once"),
    "non-string-key": lambda: case(mutate("sample_time: 0.003", "3: 0.003\nsample_time: 0.003"),
                                   "3", "3: 0.003", "mapping key '3' is a !!int", "expected string keys"),
    # ---- keys
    "unknown-key-typo": lambda: case(mutate("    mass: 80.0", "    mas: 80.0"), "bodies[0].mas", "mas: 80.0",
                                     "unknown key 'mas'", "expected one of: name, mass", "did you mean 'mass'?"),
    "missing-key": lambda: case(mutate("    mass: 80.0\n", ""), "bodies[0].mass", "- name: lift_link",
                                "missing required key 'mass'", "expected a positive number in kg"),
    "missing-top-key": lambda: case(mutate("sample_time: 0.003", "# no sample time"), "sample_time", 1,
                                    "missing required key 'sample_time'", "expected a positive number in s"),
    # ---- values
    "string-for-number": lambda: case(mutate("mass: 80.0", "mass: eighty"), "bodies[0].mass", "eighty",
                                      "is a string ('eighty')", "expected a positive number in kg"),
    "com-2-entries": lambda: case(mutate("com: [0.80, 0.05, 0.0]", "com: [0.80, 0.05]"), "bodies[0].com",
                                  "com: [0.80, 0.05]", "has 2 entries", "expected exactly 3 numbers"),
    "nan": lambda: case(mutate("mass: 80.0", "mass: .nan"), "bodies[0].mass", ".nan", "is nan", "finite number"),
    "inf": lambda: case(mutate("mass: 80.0", "mass: .inf"), "bodies[0].mass", ".inf", "is inf", "finite number"),
    "minus-inf": lambda: case(mutate("mass: 80.0", "mass: -.inf"), "bodies[0].mass", "-.inf", "is -inf",
                              "finite number"),
    "nan-in-vector": lambda: case(mutate("com: [0.80, 0.05, 0.0]", "com: [.nan, 0.05, 0.0]"), "bodies[0].com[0]",
                                  ".nan", "is nan", "finite number in m"),
    "mass-zero": lambda: case(mutate("mass: 80.0", "mass: 0"), "bodies[0].mass", "mass: 0", "must be > 0, got 0",
                              "expected a positive number in kg"),
    "mass-negative": lambda: case(mutate("mass: 80.0", "mass: -80.0"), "bodies[0].mass", "-80.0",
                                  "must be > 0, got -80", "expected a positive number in kg"),
    "inertia-not-pd": lambda: case(mutate("{ixx: 0.6, iyy: 17.1, izz: 17.1}", "{ixx: 0.6, iyy: 17.1, izz: 17.1, ixy: 5.0}"),
                                   "bodies[0].inertia", "ixy: 5.0", "not positive-definite", "eigenvalues",
                                   "expected a symmetric positive-definite tensor"),
    "inertia-singular": lambda: case(mutate("{ixx: 0.6, iyy: 17.1, izz: 17.1}", "{ixx: 0.0, iyy: 17.1, izz: 17.1}"),
                                     "bodies[0].inertia", "ixx: 0.0", "not positive-definite",
                                     "expected a symmetric positive-definite tensor"),
    "inertia-triangle": lambda: case(mutate("{ixx: 0.6, iyy: 17.1, izz: 17.1}", "{ixx: 1, iyy: 1, izz: 5}"),
                                     "bodies[0].inertia", "izz: 5}", "triangle inequality", "1 + 1 < 5",
                                     "expected I1 + I2 >= I3"),
    # ---- the tree
    "unknown-parent": lambda: case(mutate("parent: lift_link", "parent: lift_lnk"), "joints[1].parent", "lift_lnk",
                                   "unknown body 'lift_lnk'", "expected one of: base, lift_link",
                                   "did you mean 'lift_link'?"),
    "unknown-child": lambda: case(mutate("child: tilt_link", "child: tilt_lnk"), "joints[1].child", "tilt_lnk",
                                  "unknown body 'tilt_lnk'", "expected one of: lift_link",
                                  "did you mean 'tilt_link'?"),
    "duplicate-body": lambda: _dup_body_case(),
    "duplicate-joint": lambda: _dup_joint_case(),
    "joint-loop": lambda: case(mutate("    parent: base\n", "    parent: payload\n"), "joints[0].parent",
                               "parent: payload", "joints form a loop", "lift_link -> payload",
                               "expected a tree rooted at 'base'"),
    "body-connected-to-nothing": lambda: case(_extra_body(), "bodies[3].name", "name: extra",
                                              "body 'extra' is connected to nothing", "expected every body the child"),
    "zero-axis": lambda: case(mutate("axis: [0, 0, 1]\n    limits: {lower: -2.79", "axis: [0, 0, 0]\n    limits: {lower: -2.79"),
                              "joints[1].axis", "axis: [0, 0, 0]", "is the zero vector", "expected a non-zero joint axis"),
    # ---- actuators
    "stroke-too-short": lambda: case(mutate("stroke: 0.58", "stroke: 0.40"), "actuators[0].hydraulics.stroke",
                                     "stroke: 0.40", "needs piston travel", "outside the stroke [0, 0.4] m",
                                     "expected a stroke, x0 or joint limits"),
    "stroke-beyond-triangle": lambda: case(mutate("stroke: 0.58", "stroke: 0.59"), "actuators[0].hydraulics.stroke",
                                           "stroke: 0.59              # the lift", "reaches beyond the triangle",
                                           "closes only for x in [-0.169, 0.583] m",
                                           "every piston position in [0, stroke] closes the triangle"),
    "joint-range-beyond-stroke": lambda: _range_case(),
    "effort-limit-on-cylinder": lambda: case(mutate("    joint: lift\n", "    joint: lift\n    effort_limit: 100.0\n"),
                                             "actuators[0].effort_limit", "effort_limit", "only for ideal actuators",
                                             "expected no such key"),
    # ---- subsystems, contact, impedance
    "fixed-joint-splits-subsystem": lambda: case(
        mutate("    bodies: [tilt_link, payload]", "    bodies: [tilt_link]\n  - name: object_3\n    bodies: [payload]"),
        "subsystems[2].bodies[0]", "bodies: [payload]", "fixed joint 'payload_mount'", "splitting one rigid body",
        "expected bodies joined by a fixed joint in the same subsystem"),
    "subsystem-welded-to-base": lambda: case(
        mutate("  - name: object_1\n", "  - name: stand\n    bodies: [pedestal]\n  - name: object_1\n", _pedestal()),
        "subsystems[0].bodies", "bodies: [pedestal]", "welded to 'base' by fixed joint 'bolt'",
        "expected a subsystem driven by a revolute or prismatic joint"),
    "subsystem-named-after-other-body": lambda: case(
        mutate("  - name: object_1\n", "  - name: tilt_link   # a body's name\n"), "subsystems[0].name",
        "# a body's name", "'tilt_link' is the name of a body outside this subsystem",
        "expected a subsystem name that is not another body's"),
    "impedance-D_d-not-pd": lambda: case(mutate("D_d: [1.0e5, 2.2e3]", "D_d: [1.0e5, -2.2e3]"), "impedance.D_d",
                                         "D_d:", "not positive-definite", "-2200",
                                         "expected a symmetric positive-definite matrix"),
    "impedance-D_d-not-symmetric": lambda: case(mutate("D_d: [1.0e5, 2.2e3]", "D_d: [[1.0e5, 10.0], [0.0, 2.2e3]]"),
                                                "impedance.D_d", "D_d:", "is not symmetric",
                                                "expected a symmetric positive-definite matrix"),
}


IDS = list(CASES)


def check(err: SpecError, c: Case, file: str = FILE) -> str:
    msg = str(err)
    assert err.exit_code == 2
    assert (err.file, err.path or "<document>", err.line) == (file, c.path, c.line), msg
    where = f"{file}:{c.line}" if c.line is not None else file
    assert msg.startswith(f"{where}: {c.path}: "), msg
    assert "; expected " in msg, msg
    for word in c.says:
        assert word in msg, f"{word!r} not in {msg!r}"
    return msg


# ---------------------------------------------------------------- the parser
@pytest.mark.parametrize("name", IDS)
def test_parse_spec_rejects(name):
    c = CASES[name]()
    with pytest.raises(SpecError) as info:
        parse_spec(c.text, file=FILE)
    check(info.value, c)


@pytest.mark.parametrize("name", IDS)
def test_load_spec_rejects(name, tmp_path):
    c = CASES[name]()
    path = tmp_path / "bad.yaml"
    path.write_text(c.text, encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    check(info.value, c, file=str(path))


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(SpecError) as info:
        load_spec(path)
    err = info.value
    assert err.exit_code == 2 and err.path == "<file>"
    assert str(err) == f"{path}: <file>: file not found; expected a path to a YAML spec"


@pytest.mark.parametrize("payload", [
    '!!python/object/apply:os.system ["touch {m}"]',
    '!!python/object/apply:subprocess.call [["touch", "{m}"]]',
    '!!python/object/new:os.system ["touch {m}"]',
    '!!python/name:os.system',
    '!!python/module:os',
    '!mytag "touch {m}"',
])
@pytest.mark.parametrize("where", ["mass: 80.0", "name: hydraulic_2dof"])
def test_object_tags_never_execute(payload, where, tmp_path, capfd):
    marker = tmp_path / "executed"
    key = where.split(":")[0]
    text = mutate(where, f"{key}: " + payload.format(m=marker))
    with pytest.raises(SpecError) as info:
        parse_spec(text, file=FILE)
    msg = str(info.value)
    assert info.value.exit_code == 2
    assert "is not allowed" in msg and "; expected plain YAML" in msg
    assert msg.startswith(f"{FILE}:{line_of(text, payload.split()[0])}: "
                          f"{'bodies[0].mass' if key == 'mass' else 'name'}: ")
    assert not marker.exists()
    assert "hi" not in capfd.readouterr().out


def test_python_tag_echo_does_not_run(capfd):
    text = mutate("name: hydraulic_2dof", 'name: !!python/object/apply:os.system ["echo hi"]')
    with pytest.raises(SpecError):
        parse_spec(text, file=FILE)
    out = capfd.readouterr()
    assert "hi" not in out.out and "hi" not in out.err


def test_ideal_actuator_rejects_cylinder_control():
    text = mutate("{name: m1, joint: j1, type: ideal, effort_limit: 150.0}",
                  "{name: m1, joint: j1, type: ideal, effort_limit: 150.0, control: {k_x: 1.0}}",
                  (SPECS / "serial_6dof.yaml").read_text())
    with pytest.raises(SpecError) as info:
        parse_spec(text, file=FILE)
    assert str(info.value).startswith(f"{FILE}:{line_of(text, 'k_x')}: actuators[0].control: ")


# ---------------------------------------------------------------- good input
def test_reference_specs_load():
    two = load_spec(SPECS / "hydraulic_2dof.yaml")
    six = load_spec(SPECS / "serial_6dof.yaml")
    assert two.name == "hydraulic_2dof" and six.name == "serial_6dof"
    assert [(s.name, s.bodies) for s in two.subsystems] == [
        ("object_1", ("lift_link",)), ("object_2", ("tilt_link", "payload"))]
    assert len(six.joints) == 6 and len(six.subsystems) == 6


def test_numbers_without_dot_are_numbers():
    """YAML 1.1 reads 1e-4 as a string; the spec accepts it wherever a number goes."""
    text = mutate("rho: 1.0e3", "rho: 1e-4")
    text = mutate("D_d: [1.0e5, 2.2e3]", "D_d: 1e5", text)
    spec = parse_spec(text, file=FILE)
    assert spec.control.default.rho == (1e-4,) * 13
    assert spec.impedance.D_d == ((1e5, 0.0), (0.0, 1e5))


# ---------------------------------------------------------------- the CLI contract
def _validate(path, capsys):
    cli = pytest.importorskip("vdcgen.cli")
    rc = cli.main(["validate", str(path)])
    out = capsys.readouterr()
    return rc, out


@pytest.mark.parametrize("name", IDS)
def test_cli_validate_rejects(name, tmp_path, capsys):
    pytest.importorskip("vdcgen.cli")
    c = CASES[name]()
    path = tmp_path / "bad.yaml"
    path.write_text(c.text, encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    rc, out = _validate(path, capsys)
    assert rc == 2
    assert str(info.value) in out.err
    assert "Traceback" not in out.err + out.out


def test_cli_validate_missing_file(tmp_path, capsys):
    pytest.importorskip("vdcgen.cli")
    path = tmp_path / "nope.yaml"
    rc, out = _validate(path, capsys)
    assert rc == 2
    assert f"{path}: <file>: file not found" in out.err
    assert "Traceback" not in out.err + out.out


@pytest.mark.parametrize("spec", ["hydraulic_2dof.yaml", "serial_6dof.yaml"])
def test_cli_validate_accepts_reference_specs(spec, capsys):
    pytest.importorskip("vdcgen.cli")
    rc, out = _validate(SPECS / spec, capsys)
    assert rc == 0, out.err
    assert "Traceback" not in out.err + out.out


def test_estimated_force_needs_cylinders_on_every_joint():
    text = (SPECS / "serial_6dof.yaml").read_text().replace("force: measured", "force: estimated")
    with pytest.raises(SpecError) as info:
        parse_spec(text, "arm.yaml")
    msg = str(info.value)
    assert info.value.exit_code == 2 and "contact.force" in msg and "j1" in msg and "expected force: measured" in msg
