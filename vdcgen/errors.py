"""Errors that the CLI reports as one clear message, never a traceback.

Every message that shows a value from the input renders it with `shown` (or `clip` for text
already rendered), so a hostile input cannot blow up an error line: a value is cut to about
SHOWN_CHARS characters, and a huge or alias-shared value costs only what is shown.
"""
from __future__ import annotations

SHOWN_CHARS = 200        # a rendered value in a message
_PATH_CHARS = 120        # a key path in a message
_PART_CHARS = 300        # the problem, the expectation or the hint of a message


def clip(text: str, limit: int = SHOWN_CHARS) -> str:
    """`text`, cut to `limit` characters with '…' when longer."""
    text = str(text)
    return text if len(text) <= limit else text[:limit] + "…"


def shown(value, limit: int = SHOWN_CHARS) -> str:
    """repr(value) cut to about `limit` characters. Built piece by piece and stopped once the
    limit is reached, so a list with 10⁹ (shared) entries costs no more than a short one."""
    out, size = [], 0
    for piece in _pieces(value, limit, 0):
        out.append(piece)
        size += len(piece)
        if size > limit:
            break
    return clip("".join(out), limit)


def _pieces(value, limit: int, depth: int):
    if depth > 8:
        yield "…"
    elif isinstance(value, str):
        yield repr(value[:limit + 1])
    elif isinstance(value, (list, tuple)):
        yield "["
        for i, item in enumerate(value):
            yield ", " if i else ""
            yield from _pieces(item, limit, depth + 1)
        yield "]"
    elif isinstance(value, dict):
        yield "{"
        for i, (k, v) in enumerate(value.items()):
            yield ", " if i else ""
            yield from _pieces(k, limit, depth + 1)
            yield ": "
            yield from _pieces(v, limit, depth + 1)
        yield "}"
    else:
        yield clip(repr(value), limit)


class VdcgenError(Exception):
    """Base class. `exit_code` is what the CLI returns."""

    exit_code = 1


class SpecError(VdcgenError):
    """Bad input: names the file, the key path (and line), what is wrong and what was expected.

    One line: `file:line: key.path: problem; expected ... (hint)`, each part cut to a bounded
    length (a hostile key or value cannot make the line long)."""

    exit_code = 2

    def __init__(self, file: str | None, path: str, problem: str,
                 expected: str | None = None, line: int | None = None,
                 hint: str | None = None):
        self.file, self.path, self.problem = file, path, problem
        self.expected, self.line, self.hint = expected, line, hint
        super().__init__(self.format())

    def format(self) -> str:
        where = clip(self.file or "<spec>", _PART_CHARS)
        if self.line is not None:
            where += f":{self.line}"
        msg = f"{where}: {clip(self.path or '<document>', _PATH_CHARS)}: {clip(self.problem, _PART_CHARS)}"
        if self.expected:
            msg += f"; expected {clip(self.expected, _PART_CHARS)}"
        if self.hint:
            msg += f" ({clip(self.hint, _PART_CHARS)})"
        return " ".join(msg.split("\n"))


class InternalError(VdcgenError):
    exit_code = 1
