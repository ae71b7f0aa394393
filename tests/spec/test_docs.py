"""docs/spec.md stays true: its example parses, and it names every key the parser accepts."""
from __future__ import annotations

import re
from pathlib import Path

from vdcgen.spec import parse_spec

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "spec.md").read_text(encoding="utf-8")
PARSER = "\n".join(p.read_text(encoding="utf-8") for p in sorted((ROOT / "vdcgen" / "spec" / "parse").glob("*.py")))


def test_example_parses():
    example = re.search(r"```yaml\n(.*?)```", DOC, re.S).group(1)
    spec = parse_spec(example, file="docs/spec.md")
    assert spec.name == "boom_1dof"
    assert [(s.name, s.bodies) for s in spec.subsystems] == [("arm", ("boom", "payload"))]


def accepted_keys() -> set[str]:
    """Every key in the parser's allowed-key lists (`.mapping([...])`, TOP_KEYS, `keys = [...]`)."""
    lists = re.findall(r"(?:\.mapping\(|TOP_KEYS = |keys = )\[([^\]]*)\]", PARSER, re.S)
    keys = {k for group in lists for k in re.findall(r'"(\w+)"', group)}
    assert len(keys) > 50, keys  # the regex still finds the lists
    return keys


def test_every_accepted_key_is_documented():
    missing = sorted(k for k in accepted_keys() if f"`{k}`" not in DOC)
    assert not missing, f"keys the parser accepts but docs/spec.md does not name: {missing}"


def test_defaults_live_only_in_the_schema():
    """A default the parser passes for an absent key comes from vdcgen.spec.schema, or is an empty
    section; no literal value is written twice."""
    given = re.findall(r'\.get\((?:"\w+"|k), ([^)]*\)?)', PARSER)
    assert len(given) > 25, given                       # the regex still finds them
    literal = [g for g in given if not re.match(r"default\(S\.\w+, |\{\}|\[\]|\[S\.\w+\.[A-Z_]+\] \*", g)]
    assert not literal, f"literal defaults in vdcgen/spec/parse/: {literal}"


def test_limits_are_documented():
    """docs/spec.md and docs/simulation.md state the limits of vdcgen/guards.py and the scenario's."""
    from vdcgen import guards
    from vdcgen.sim import preflight, scenario
    sim = (ROOT / "docs" / "simulation.md").read_text(encoding="utf-8")
    for text in (f"{guards.MAX_FILE_BYTES} bytes", f"{guards.MAX_DEPTH} levels", f"{guards.MAX_NODES} nodes",
                 f"at most {guards.MAX_NUMBER_CHARS} characters", f"±{guards.MAX_MAGNITUDE:g}".replace("+", ""),
                 f"at most {guards.MAX_NAME_CHARS} characters", f"at most {guards.MAX_PARTS} bodies"):
        assert text in DOC, text
    assert scenario.MIN_SUBSTEP == 1e-6
    for text in (f"from 1 to {scenario.MAX_REPEAT}", f"at most {scenario.MAX_SEGMENTS} segments",
                 f"at most {scenario.MAX_DURATION:g} s", "between 1e-6",
                 f"at most {preflight.MAX_SAMPLES} controller samples", f"{preflight.MAX_PLANT_STEPS:.0e}".replace("+0", ""),
                 "`duration` ≥ Ts", "a `substep` of at most Ts"):
        assert text in sim, text
    from vdcgen.spec import parse
    assert f"{parse.MIN_SAMPLE_TIME:g} and {parse.MAX_SAMPLE_TIME:g} s" in sim         # sample_time's bounds
    assert f"{parse.MIN_SAMPLE_TIME:g} to {parse.MAX_SAMPLE_TIME:g} s" in DOC
