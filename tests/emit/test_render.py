"""The one renderer of the hand-written text (vdcgen.emit.render): its tags, its loud failures,
and the template files it reads (package data, each used by the emitter). That the emitted files
are the same text as before the templates moved out of Python is the byte-for-byte comparison of
generated/ (tests/emit/test_emitted_c.py: test_committed_generated_is_up_to_date) and of every spec x real x target the refactor was
checked on."""
import fnmatch
import re
import tomllib
from pathlib import Path

import pytest

from vdcgen.emit import render as rendering
from vdcgen.emit.render import TEMPLATES, render, render_each
from vdcgen.errors import InternalError

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def templates(tmp_path, monkeypatch):
    """A folder of test templates in place of vdcgen/emit/templates/: write(name, text)."""
    monkeypatch.setattr(rendering, "TEMPLATES", tmp_path)
    rendering.template.cache_clear()
    yield lambda name, text: (tmp_path / name).write_text(text)
    rendering.template.cache_clear()


def test_values_sections_and_literal_text(templates):
    templates("t.in", "x = @{x}@; n = @{n}@\n"
                      "@{if a}@\n"
                      "a\n"
                      "  @{if not b}@\n"
                      "a, not b\n"
                      "  @{else}@\n"
                      "a and b\n"
                      "  @{end}@\n"
                      "@{else}@\n"
                      "not a\n"
                      "@{end}@\n"
                      "inline [@{if a}@A@{else}@-@{end}@] $@ @CMAKE_VAR@ ${x}\n")
    assert render("t.in", x="1", n=2, a=True, b=False) == "x = 1; n = 2\na\na, not b\ninline [A] $@ @CMAKE_VAR@ ${x}\n"
    assert render("t.in", x="1", n=2, a=True, b=True) == "x = 1; n = 2\na\na and b\ninline [A] $@ @CMAKE_VAR@ ${x}\n"
    # a section not taken needs none of its values
    assert render("t.in", x="1", n=2, a=False) == "x = 1; n = 2\nnot a\ninline [-] $@ @CMAKE_VAR@ ${x}\n"


def test_a_value_alone_on_its_line_is_a_block_of_lines(templates):
    templates("t.in", "{\n  @{rows}@\n}\n")
    assert render("t.in", rows="  a;\n  b;\n") == "{\n  a;\n  b;\n}\n"
    assert render("t.in", rows="") == "{\n}\n"
    with pytest.raises(InternalError, match=r"template t.in: @\{rows\}@ alone on its line takes lines"):
        render("t.in", rows="a; b;")
    templates("row.in", "<@{v}@>\n")
    assert render_each("row.in", [{"v": 1}, {"v": 2}]) == "<1>\n<2>\n"
    assert render_each("row.in", [{"v": 1}, {"v": 2}], sep="\n") == "<1>\n\n<2>\n"


@pytest.mark.parametrize("text, values, message", [
    ("a @{x}@ b\n", {}, r"@\{x\}@ has no value"),
    ("@{if c}@\nx\n@{end}@\n", {}, r"@\{if c\}@ has no value"),
    ("a @{x}@\n", {"x": "1", "y": "2", "z": 3}, r"value\(s\) y, z not named in the template"),
    ("@{if c}@\nx\n", {"c": True}, r"1 @\{if \.\.\.\}@ section\(s\) without @\{end\}@"),
    ("@{if c}@\n@{if d}@\nx\n@{end}@\n", {"c": False}, r"1 @\{if \.\.\.\}@ section\(s\) without @\{end\}@"),
    ("x\n@{end}@\n", {}, r"@\{end\}@ without its @\{if \.\.\.\}@"),
    ("x\n@{else}@\n", {}, r"@\{else\}@ without its @\{if \.\.\.\}@"),
    ("@{if c}@\na\n@{else}@\nb\n@{else}@\nc\n@{end}@\n", {"c": True}, r"a second @\{else\}@ in one section"),
    ("a @{x y}@ b\n", {}, r"malformed tag @\{x y\}@"),
    ("a @{x\n", {"x": "1"}, r"malformed tag near 'x\\n'"),
    ("a @{x}@\n", {"x": True}, r"@\{x\}@ must be a str or an int, got bool"),
    ("a @{x}@\n", {"x": 1.5}, r"@\{x\}@ must be a str or an int, got float"),
    ("@{if c}@\nx\n@{end}@\n", {"c": 1}, r"@\{if c\}@ needs a bool, got int"),
])
def test_it_fails_loudly_naming_the_template_and_the_tag(templates, text, values, message):
    templates("bad.c.in", text)
    with pytest.raises(InternalError, match=r"^template bad\.c\.in: " + message):
        render("bad.c.in", **values)


def test_an_unbalanced_section_fails_even_where_it_is_not_taken(templates):
    templates("t.in", "@{if c}@\n@{end}@\n@{end}@\n")
    with pytest.raises(InternalError, match=r"@\{end\}@ without its"):
        render("t.in", c=False)


def _shipped():
    return sorted(p.name for p in TEMPLATES.iterdir())


def test_every_shipped_template_is_package_data_and_used():
    """Found beside the module (a wheel ships them: pyproject's package-data, checked by
    tests/packaging/test_wheel.py), and each one named by the emitter's code."""
    names = _shipped()
    assert len(names) >= 19 and all(n.endswith(".in") for n in names), names
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["vdcgen.emit"]
    for n in names:
        assert any(fnmatch.fnmatch(f"templates/{n}", p) for p in patterns), n
    code = "".join(p.read_text() for p in (ROOT / "vdcgen" / "emit").glob("*.py"))
    used = set(re.findall(r'"([\w.]+\.in)"', code))
    assert set(names) == used, (set(names) - used, used - set(names))


def test_every_shipped_template_is_well_formed():
    """No malformed tag and every section balanced, in every template (a tag's values are the
    callers': the emitted files show them)."""
    for n in _shipped():
        text = (TEMPLATES / n).read_text()
        opened = len(re.findall(r"@\{if (?:not )?\w+\}@", text))
        assert opened == text.count("@{end}@"), n
        assert "@{" not in re.sub(r"@\{(?:(?:if |if not )?\w+|else|end)\}@", "", text), n


def test_the_example_without_a_controller_has_no_loop():
    """example_main.c for a function set without a controller step: the inverse dynamics only
    (the control loop's sections are not taken, and need no values)."""
    from vdcgen.emit.scaffold import example_main
    text = example_main("m", [], 3)
    assert "int main(void)" in text and "k < 3" in text
    assert "N_STEPS" not in text and "rotation_vector" not in text and "@{" not in text
    assert '#include "m.h"\n\nint main(void)' in text and "id_out.tau[k]); }\n  return status;\n}\n" in text
