"""Limits on untrusted input, one definition each, shared by specs, scenarios and URDFs.

A spec, a scenario or a URDF may come from anyone. Each limit below bounds the work or memory one
file can cause, and each breach is a `SpecError` (exit 2, one line, file:line: key.path):

    file size        MAX_FILE_BYTES    read_text (before the file is read)
    nesting depth    MAX_DEPTH         YAML mappings/lists, XML elements
    expanded size    MAX_NODES         YAML nodes with every alias expanded; XML elements
    number literal   MAX_NUMBER_CHARS  characters of one numeric literal; finite in double
    magnitude        MAX_MAGNITUDE     |x| of every number a spec, scenario or URDF gives
    names            MAX_NAME_CHARS    C identifiers (a spec's names become C symbols and files)
    parts            MAX_PARTS         bodies, joints, ... of one spec; links or joints of a URDF

docs/spec.md ("Limits") states them for users.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

from .errors import SpecError, shown

MAX_FILE_BYTES = 4 * 2 ** 20      # 20× the largest URDF of example-robot-data; a spec is ~10 KB
MAX_DEPTH = 32                    # the reference specs nest 6 deep, URDFs about 5
MAX_NODES = 100_000               # the reference specs have ~600 nodes
MAX_NUMBER_CHARS = 40             # '-1.2345678901234567e-308' is 24
MAX_MAGNITUDE = 1e15              # well inside double range: products in the model stay finite
MAX_NAME_CHARS = 64
MAX_PARTS = 1000                  # bodies, joints, frames, actuators or subsystems of one spec
C_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

NAME_RULE = (f"a C identifier: ASCII letters, digits and '_', starting with a letter or '_', "
             f"at most {MAX_NAME_CHARS} characters (it becomes C symbols and file names)")


def read_text(path, what: str) -> tuple[str, bytes]:
    """The UTF-8 text of an input file and its bytes; SpecError if it is missing, unreadable,
    larger than MAX_FILE_BYTES or not UTF-8. `what` names the expected file ("a YAML spec")."""
    path = Path(path)
    file = str(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise SpecError(file, "<file>", f"is {size} bytes", f"{what} of at most {MAX_FILE_BYTES} bytes")
        with path.open("rb") as f:           # bounded read: a device or pipe may not tell its size
            raw = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise SpecError(file, "<file>", "file not found", f"a path to {what}") from None
    except IsADirectoryError:
        raise SpecError(file, "<file>", "is a directory", f"a path to {what}") from None
    except OSError as err:
        raise SpecError(file, "<file>", f"cannot read: {err.strerror}", f"a readable {what}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise SpecError(file, "<file>", f"is more than {MAX_FILE_BYTES} bytes", f"{what} of at most that size")
    try:
        return raw.decode("utf-8"), raw
    except UnicodeDecodeError:
        raise SpecError(file, "<file>", "is not UTF-8 text", f"{what} (UTF-8 text)") from None


def name_problem(name: str) -> str | None:
    """What makes `name` unusable as a C identifier (NAME_RULE), or None."""
    if len(name) > MAX_NAME_CHARS:
        return f"the name {shown(name, 40)} has {len(name)} characters"
    if not C_NAME.fullmatch(name):
        return f"{shown(name)} is not a valid name"
    return None


def literal_problem(text: str, value: float | None = None) -> str | None:
    """What is wrong with a numeric literal: too long, or (given its value) outside double range."""
    if len(text) > MAX_NUMBER_CHARS:
        return f"the number literal {shown(text, 40)} has {len(text)} characters"
    if value is not None and math.isinf(value) and "inf" not in text.lower():
        return f"the number {text} is outside the double range (about ±1.8e308)"
    return None


LITERAL_RULE = f"a number literal of at most {MAX_NUMBER_CHARS} characters, within ±{MAX_MAGNITUDE:g}"


def magnitude_problem(value: float) -> str | None:
    """A finite value beyond ±MAX_MAGNITUDE, or None."""
    if abs(value) > MAX_MAGNITUDE:
        return f"{value:g} is beyond ±{MAX_MAGNITUDE:g}"
    return None


def depth_problem(depth: int) -> str | None:
    if depth > MAX_DEPTH:
        return f"nesting deeper than {MAX_DEPTH} levels"
    return None


def size_problem(nodes: int, what: str = "nodes") -> str | None:
    if nodes > MAX_NODES:
        return f"expands to {nodes} {what}, more than the {MAX_NODES} allowed"
    return None
