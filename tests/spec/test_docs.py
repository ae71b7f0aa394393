"""docs/spec.md stays true: its example parses, and it names every key the parser accepts."""
from __future__ import annotations

import re
from pathlib import Path

from vdcgen.spec import parse_spec

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "spec.md").read_text(encoding="utf-8")
PARSER = (ROOT / "vdcgen" / "spec" / "parse.py").read_text(encoding="utf-8")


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
