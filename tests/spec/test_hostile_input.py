"""Hostile input: specs, scenarios and URDFs that try to exhaust time, memory or the error line.

Each case is one file given to the real CLI in a subprocess (`validate`, `simulate`, `import-urdf`):
it must exit 2 with ONE short line on stderr (no traceback) naming the problem, and finish well
within the timeout (generous for a shared 2-core machine; a hang or an exponential blow-up takes
minutes, not seconds). The limits are those of vdcgen/guards.py (docs/spec.md, "Limits").
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "hydraulic_2dof.yaml"
GOOD = SPEC.read_text()
TIMEOUT = 20.0          # s per case; every case here takes well under 2 s
MAX_LINE = 400          # characters of the one error line


def mutate(old: str, new: str, text: str = GOOD) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """A flow list whose last entry expands to width**levels strings (4 KB of text)."""
    parts = ["&b0 [" + ", ".join(['"lol"'] * width) + "]"]
    parts += [f"&b{i} [" + ", ".join([f"*b{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "[" + ", ".join(parts) + "]"


def merge_bomb(levels: int = 9, width: int = 9) -> str:
    """Merge keys multiply the same way: each level merges the previous one `width` times."""
    lines = ["m0: &m0 {" + ", ".join(f"k{i}: 1" for i in range(width)) + "}"]
    lines += [f"m{i}: &m{i} {{<<: [{', '.join([f'*m{i - 1}'] * width)}], x{i}: 1}}" for i in range(1, levels)]
    return "\n".join(lines)


def deep_flow(n: int) -> str:
    return "[" * n + "]" * n



# ---------------------------------------------------------------- spec YAML (vdcgen validate)
SPEC_CASES = {
    "alias-bomb-name": (mutate("name: hydraulic_2dof", "name: " + alias_bomb()), "more than the 100000 allowed"),
    "alias-bomb-contact-axes": (mutate("  axes: [x, y]", "  axes: " + alias_bomb()), "more than the 100000 allowed"),
    "alias-bomb-merge-keys": (merge_bomb() + "\n" + GOOD, "more than the 100000 allowed"),
    "alias-bomb-wide": (mutate("name: hydraulic_2dof", "name: " + alias_bomb(levels=3, width=60)),
                        "more than the 100000 allowed"),
    "recursive-alias": (mutate("    com: [0.80, 0.05, 0.0]", "    com: &c [0.80, 0.05, *c]"),
                        "inside its own anchor"),
    "nesting-300-flow": (mutate("name: hydraulic_2dof", "name: " + deep_flow(300)), "nesting deeper than 32"),
    "nesting-40-block": (GOOD + "extra:\n" + "".join("  " * (i + 1) + "a:\n" for i in range(40)) + "  " * 41 + "b: 1\n",
                         "nesting deeper than 32"),
    "nesting-33-exactly": (mutate("name: hydraulic_2dof", "name: " + deep_flow(32)), "nesting deeper than 32"),
    "number-401-digits": (mutate("sample_time: 0.003", "sample_time: 1" + "0" * 400), "has 401 characters"),
    "int-4301-digits": (mutate("sample_time: 0.003", "sample_time: " + "1" * 4301), "has 4301 characters"),
    "float-out-of-range": (mutate("sample_time: 0.003", "sample_time: 1.0e400"), "outside the double range"),
    "string-number-out-of-range": (mutate("sample_time: 0.003", "sample_time: 1e400"), "outside the double range"),
    "long-float-literal": (mutate("sample_time: 0.003", "sample_time: 0." + "0" * 60 + "3"), "has 63 characters"),
    "mass-1e307": (mutate("mass: 80.0", "mass: 1e307"), "1e+307 is beyond ±1e+15"),
    "inertia-1e200": (mutate("{ixx: 0.6, iyy: 17.1, izz: 17.1}", "{ixx: 1.0e200, iyy: 1.0e200, izz: 1.0e200}"),
                      "is beyond ±1e+15"),
    "gain-huge": (mutate("rho: 1.0e3", "rho: 1.0e300"), "is beyond ±1e+15"),
    "name-100000-chars": (mutate("name: hydraulic_2dof", "name: " + "a" * 100_000), "has 100000 characters"),
    "name-65-chars": (mutate("name: hydraulic_2dof", "name: " + "a" * 65), "has 65 characters"),
    "name-not-identifier": (mutate("name: hydraulic_2dof", "name: boom-arm"), "'boom-arm' is not a valid name"),
    "name-non-ascii": (mutate("name: hydraulic_2dof", "name: bööm"), "is not a valid name"),
    "name-with-path": (mutate("name: hydraulic_2dof", "name: ../../etc/x"), "is not a valid name"),
    "body-name-long": (mutate("  - name: lift_link\n", "  - name: " + "b" * 5000 + "\n"), "has 5000 characters"),
    "frame-name-long": (mutate("  - name: G ", "  - name: " + "G" * 300 + " "), "has 300 characters"),
    "unknown-key-huge": (mutate("    mass: 80.0", "    ? " + "k" * 100_000 + "\n    : 80.0"), "unknown key"),
    "string-for-number-huge": (mutate("mass: 80.0", "mass: " + "x" * 100_000), "is a string"),
    "list-for-name-huge": (mutate("name: hydraulic_2dof", "name: [" + ", ".join(["abc"] * 20_000) + "]"),
                           "is a list"),
    "nodes-200000": (mutate("    com: [0.80, 0.05, 0.0]", "    com: [" + ",".join(["0"] * 200_000) + "]"),
                     "more than the 100000 allowed"),
    "bodies-2000": (mutate("\njoints:", "".join(f"  - {{name: b{i}, mass: 1, inertia: {{ixx: 1, iyy: 1, izz: 1}}}}\n"
                                                for i in range(2000)) + "\njoints:"), "has 2003 entries"),
    "file-5-MB": (GOOD + "# " + "x" * (5 * 2 ** 20) + "\n", "bytes; expected a YAML spec of at most"),
    "python-tag": (mutate("name: hydraulic_2dof", 'name: !!python/object/apply:os.system ["echo pwned"]'),
                   "is not allowed"),
    "python-tag-long": (mutate("mass: 80.0", "mass: !!python/name:" + "x" * 100_000), "is not allowed"),
    "not-utf8": (b"name: \xff\xfe\n", "is not UTF-8 text"),
    "nul-byte": (mutate("mass: 80.0", "mass: 80.0\x00"), "YAML error"),
}

# ---------------------------------------------------------------- scenario YAML (vdcgen simulate)
SCENARIO = "name: hostile\nduration: 0.1\npath:\n  - {duration: 0.1}\n"
SCENARIO_CASES = {
    "repeat-1e9": ("name: r\npath:\n  - {duration: 0.1}\nrepeat: 1.0e+9\n", "repeat: must be <= 1000"),
    "repeat-fraction": ("name: r\npath:\n  - {duration: 0.1}\nrepeat: 1.5\n", "a whole number"),
    "segments-20000": ("name: r\npath:\n" + "  - {duration: 0.01}\n" * 20 + "repeat: 1000\n", "at most 10000 segments"),
    "path-too-long": ("name: r\npath:\n  - {duration: 1.0e+6}\n", "lasts more than 600 s"),
    "duration-1e9": (SCENARIO.replace("duration: 0.1\n", "duration: 1.0e+9\n", 1), "must be <= 600"),
    "duration-401-digits": (SCENARIO.replace("duration: 0.1\n", "duration: 1" + "0" * 400 + "\n", 1),
                            "has 401 characters"),
    "substep-tiny": (SCENARIO + "substep: 1.0e-300\n", "must be >= 1e-06"),
    "seed-huge": (SCENARIO + "seed: 1.0e+300\n", "is beyond ±1e+15"),
    "contact-mu-huge": (SCENARIO + "contact: {mu: 1.0e+300}\n", "is beyond ±1e+15"),
    "name-100000-chars": ("name: " + "n" * 100_000 + "\npath:\n  - {duration: 0.1}\n", "has 100000 characters"),
    "description-long": (SCENARIO + "description: " + "d" * 5000 + "\n", "has 5000 characters"),
    "alias-bomb-description": (SCENARIO + "description: " + alias_bomb() + "\n", "more than the 100000 allowed"),
    "alias-bomb-spec-overrides": (SCENARIO + "spec_overrides: {contact: {axes: " + alias_bomb() + "}}\n",
                                  "more than the 100000 allowed"),
    "alias-bomb-plant": (SCENARIO + "plant: {payload_mass: " + alias_bomb() + "}\n", "more than the 100000 allowed"),
    "nesting-300-plant": (SCENARIO + "plant: " + deep_flow(300) + "\n", "nesting deeper than 32"),
    "python-tag": (SCENARIO + 'description: !!python/object/apply:os.system ["echo pwned"]\n', "is not allowed"),
    "payload-huge-value": (SCENARIO + "plant: {payload_mass: 1.0e+300}\n", "is beyond ±1e+15"),
    "override-bomb-value": (SCENARIO + "spec_overrides: {sample_time: 1" + "0" * 400 + "}\n", "has 401 characters"),
    "file-5-MB": (SCENARIO + "# " + "x" * (5 * 2 ** 20) + "\n", "bytes; expected a scenario YAML file of at most"),
}

# ---------------------------------------------------------------- URDF XML (vdcgen import-urdf)
LINK = ('<link name="a"><inertial><mass value="1.0"/>'
        '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>')
JOINT = ('<joint name="j1" type="revolute"><parent link="world"/><child link="a"/>'
         '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>')


def robot(*parts, head: str = "") -> str:
    return head + '<robot name="t">\n<link name="world"/>\n' + "\n".join(parts) + "\n</robot>\n"


LAUGHS = ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
          + "".join(f' <!ENTITY lol{i} "' + f"&lol{i - 1 if i > 1 else ''};" * 10 + '">\n' for i in range(1, 10))
          + "]>\n")
URDF_CASES = {
    "billion-laughs": (robot(LINK.replace('name="a"', 'name="&lol9;"'), JOINT, head=LAUGHS), "DOCTYPE"),
    "external-entity": (robot(LINK, JOINT, head='<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'),
                        "DOCTYPE"),
    "external-dtd": (robot(LINK, JOINT, head='<!DOCTYPE robot SYSTEM "http://example.com/x.dtd">\n'), "DOCTYPE"),
    "nesting-300": (robot(LINK.replace("</link>", "<visual>" + "<g>" * 300 + "</g>" * 300 + "</visual></link>"),
                          JOINT), "nesting deeper than 32"),
    "elements-200000": (robot(LINK.replace("</link>", "<visual>" + "<g/>" * 200_000 + "</visual></link>"), JOINT),
                        "more than the 100000 allowed"),
    "mass-401-digits": (robot(LINK.replace('value="1.0"', 'value="1' + "0" * 400 + '"'), JOINT), "has 401 characters"),
    "mass-1e300": (robot(LINK.replace('value="1.0"', 'value="1e300"'), JOINT), "is beyond ±1e+15"),
    "mass-out-of-range": (robot(LINK.replace('value="1.0"', 'value="1e400"'), JOINT), "outside the double range"),
    "xyz-1e6-numbers": (robot(LINK, JOINT.replace('<axis xyz="0 0 1"/>', '<axis xyz="' + "1 " * 1_000_000 + '"/>')),
                        "has 1000000 entries"),
    "xyz-huge-string": (robot(LINK, JOINT.replace('<axis xyz="0 0 1"/>', '<axis xyz="' + "x" * 1_000_000 + '"/>')),
                        "is not a list of numbers"),
    "links-2000": (robot(*[LINK.replace('"a"', f'"l{i}"') for i in range(2000)], JOINT.replace('"a"', '"l0"')),
                   "has 2001 <link> elements"),
    "root-tag-huge": ("<" + "r" * 100_000 + "/>", "the root element is"),
    "file-5-MB": (robot(LINK, JOINT) + "<!-- " + "x" * (5 * 2 ** 20) + " -->\n", "bytes; expected a URDF"),
    "name-option-long": (robot(LINK, JOINT), "--name: the name"),
}

CASES = ([("spec", k, *v) for k, v in SPEC_CASES.items()] + [("scenario", k, *v) for k, v in SCENARIO_CASES.items()]
         + [("urdf", k, *v) for k, v in URDF_CASES.items()])


def cli(args, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "vdcgen.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=TIMEOUT)


def command(kind: str, name: str) -> tuple[str, list[str]]:
    """(input file name, CLI arguments) of a case."""
    if kind == "spec":
        return "x.yaml", ["validate", "x.yaml"]
    if kind == "scenario":
        return "s.yaml", ["simulate", str(SPEC), "--scenario", "s.yaml", "--out", "out"]
    extra = ["--name", "n" * 100] if name == "name-option-long" else []
    return "x.urdf", ["import-urdf", "x.urdf", "-o", "out.yaml", *extra]


@pytest.mark.parametrize("kind, name, text, says", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_hostile_input_is_one_short_line_and_exit_2(kind, name, text, says, tmp_path):
    file, args = command(kind, name)
    path = tmp_path / file
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    res = cli(args, tmp_path)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2, res.stderr[-2000:]
    assert "Traceback" not in res.stderr + res.stdout
    assert len(lines) == 1, res.stderr[:2000]
    line = lines[0]
    assert line.startswith(f"error: {file}"), line[:MAX_LINE]
    assert len(line) <= MAX_LINE, f"{len(line)} characters: {line}"
    assert says in line, line
    assert "pwned" not in res.stdout
    assert not (tmp_path / "out.yaml").exists()


def test_the_corpus_counts():
    """The note reports this number; the three file kinds are all covered."""
    kinds = {c[0] for c in CASES}
    assert kinds == {"spec", "scenario", "urdf"} and len(CASES) >= 60
