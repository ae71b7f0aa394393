"""The one renderer of the hand-written text vdcgen emits around CasADi's C: the example, the
Makefile, CMake and pkg-config files, the toolchain file, the typed API and the FMU's glue live
as template files in vdcgen/emit/templates/ (package data); Python computes only their values.

A template's tags are all of the form `@{...}@`; any other text is literal (CMake's `@VAR@` and
make's `$@` pass through):

- `@{name}@`                 the value `name` (a str or an int); alone on its line (spaces
  around it), a block: the line is replaced by the value, lines each ending in a newline (or none)
- `@{if name}@`, `@{if not name}@`, `@{else}@`, `@{end}@`   a conditional section on the bool
  `name`; sections nest. Alone on its line, such a tag removes the whole line.

`render` fails loudly (InternalError, naming the template and the tag) on a tag of a section it
takes with no value or a value of the wrong kind, on a value the template nowhere names, on an
unbalanced section and on a malformed tag (these two over the whole template, taken or not).
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

from ..errors import InternalError

TEMPLATES = Path(__file__).resolve().parent / "templates"
_TAG = re.compile(r"^[ \t]*(@\{[^}@\n]*\}@)[ \t]*\n|@\{[^}@\n]*\}@", re.M)
_FORM = re.compile(r"(?:(if|if not) )?(\w+)$")


@functools.cache
def template(name: str) -> str:
    """The text of vdcgen/emit/templates/<name>."""
    return (TEMPLATES / name).read_text(encoding="utf-8")


def render(file: str, /, **values) -> str:
    """Template `file` with its tags replaced by `values` (the module docstring)."""
    text = template(file)

    def fail(what: str) -> InternalError:
        return InternalError(f"template {file}: {what}")

    rest = _TAG.sub("", text)
    if "@{" in rest:
        raise fail(f"malformed tag near {rest.split('@{', 1)[1][:40]!r}")
    out, named = [], set()
    stack = []          # per open section: [taking its text, taking the enclosing text, past its @{else}@]
    pos = 0
    for m in _TAG.finditer(text):
        taking = not stack or stack[-1][0]
        if taking:
            out.append(text[pos:m.start()])
        pos = m.end()
        tag = (m.group(1) or m.group(0))[2:-2]
        if tag == "end" and stack:
            stack.pop()
        elif tag == "else" and stack and not stack[-1][2]:
            stack[-1] = [stack[-1][1] and not stack[-1][0], stack[-1][1], True]
        elif tag in ("end", "else"):
            raise fail("a second @{else}@ in one section" if stack else f"@{{{tag}}}@ without its @{{if ...}}@")
        else:
            form = _FORM.match(tag)
            if form is None:
                raise fail(f"malformed tag @{{{tag}}}@")
            kind, key = form.groups()
            named.add(key)
            if taking and key not in values:
                raise fail(f"@{{{tag}}}@ has no value")
            v = values.get(key)
            if kind is None:
                if taking and (isinstance(v, bool) or not isinstance(v, (str, int))):
                    raise fail(f"@{{{tag}}}@ must be a str or an int, got {type(v).__name__}")
                if taking and m.group(1) and not str(v).endswith("\n") and v != "":
                    raise fail(f"@{{{tag}}}@ alone on its line takes lines, each ending in a newline: "
                               f"got {str(v)[-40:]!r}")
                out.append(str(v) if taking else "")
            else:
                if taking and not isinstance(v, bool):
                    raise fail(f"@{{{tag}}}@ needs a bool, got {type(v).__name__}")
                stack.append([taking and v == (kind == "if"), taking, False])
    if stack:
        raise fail(f"{len(stack)} @{{if ...}}@ section(s) without @{{end}}@")
    unused = sorted(set(values) - named)
    if unused:
        raise fail(f"value(s) {', '.join(unused)} not named in the template")
    return "".join(out) + text[pos:]


def render_each(file: str, rows, sep: str = "") -> str:
    """Template `file` once per row of values, joined by `sep` (a repeated piece: a struct member, a rule)."""
    return sep.join(render(file, **row) for row in rows)
