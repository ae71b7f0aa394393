"""The limits of vdcgen/guards.py at their boundaries, in-process (the CLI corpus is
tests/spec/test_hostile_input.py)."""
from __future__ import annotations

import time

import pytest

from vdcgen.errors import SpecError, clip, shown
from vdcgen.guards import MAX_DEPTH, MAX_NAME_CHARS, MAX_NODES, MAX_NUMBER_CHARS, name_problem
from vdcgen.spec.yaml_loader import load_yaml


def nested(depth: int) -> str:
    """A document of `depth` levels: the root mapping and depth - 1 nested lists."""
    return "a: " + "[" * (depth - 1) + "]" * (depth - 1) + "\n"


def test_depth_limit_is_exact():
    load_yaml(nested(MAX_DEPTH), "x.yaml")
    with pytest.raises(SpecError, match=f"nesting deeper than {MAX_DEPTH} levels"):
        load_yaml(nested(MAX_DEPTH + 1), "x.yaml")


def bomb(levels: int) -> str:
    parts = ["&b0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"] + [f"&b{i} [" + ", ".join([f"*b{i - 1}"] * 9) + "]"
                                                    for i in range(1, levels)]
    return "a: [" + ", ".join(parts) + "]\n"


def test_alias_budget_counts_every_use():
    data = load_yaml(bomb(5), "x.yaml")               # 9**4 = 6561 leaves in the last entry: fine
    assert len(data["a"][4]) == 9 and data["a"][4][0] is data["a"][3]
    with pytest.raises(SpecError) as err:
        load_yaml(bomb(9), "x.yaml")
    assert err.value.path == "a[5]" and err.value.line == 1 and f"more than the {MAX_NODES} allowed" in str(err.value)


def test_shown_is_cheap_and_short_for_a_shared_giant():
    level = ["lol"] * 9
    for _ in range(9):                                 # 9**10 strings if expanded
        level = [level] * 9
    t0 = time.perf_counter()
    text = shown(level)
    assert time.perf_counter() - t0 < 0.05 and len(text) <= 201 and text.endswith("…")
    assert shown("x" * 10 ** 6, 50) == repr("x" * 50)[:50] + "…" and clip("abc", 2) == "ab…"


def test_spec_error_is_one_bounded_line():
    err = SpecError("f.yaml", "a." + "k" * 10 ** 5, "bad\nvalue " + "v" * 10 ** 5, "x" * 10 ** 5, 3, "h" * 10 ** 5)
    msg = str(err)
    assert "\n" not in msg and len(msg) < 1200 and msg.startswith("f.yaml:3: a.kkk")


def test_number_literal_limit_is_exact():
    ok = "1." + "0" * (MAX_NUMBER_CHARS - 2)
    assert load_yaml(f"a: {ok}\n", "x.yaml")["a"] == 1.0
    with pytest.raises(SpecError, match=f"has {MAX_NUMBER_CHARS + 1} characters"):
        load_yaml(f"a: {ok}0\n", "x.yaml")


def test_name_limit_is_exact():
    assert name_problem("a" * MAX_NAME_CHARS) is None and name_problem("_x1") is None
    assert "has 65 characters" in name_problem("a" * (MAX_NAME_CHARS + 1))
    for bad in ("1a", "a-b", "a b", "ä", "", "a.b"):
        assert name_problem(bad), bad
