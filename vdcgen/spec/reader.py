"""Typed access to raw YAML data with key paths, line numbers and clear errors."""
from __future__ import annotations

import difflib
import math
import re
from typing import Any, Iterable

from ..errors import SpecError, clip, shown
from ..guards import LITERAL_RULE, MAX_MAGNITUDE, NAME_RULE, literal_problem, magnitude_problem, name_problem
from .yaml_loader import LineDict, LineList

_MISSING = object()
_FLOAT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


class Node:
    """A value in the spec, with its key path, for errors that point at it."""

    def __init__(self, value: Any, path: str, file: str | None, line: int | None):
        self.value, self.path, self.file, self.line = value, path, file, line

    # ---- errors --------------------------------------------------------
    def error(self, problem: str, expected: str | None = None, hint: str | None = None) -> SpecError:
        if self.value is _MISSING:  # a required key that is absent: say so, with what was expected
            problem = f"missing required key '{self.path.rsplit('.', 1)[-1]}'"
        return SpecError(self.file, self.path, problem, expected, self.line, hint)

    def is_number(self) -> bool:
        """A single number (including one YAML 1.1 read as a string, like 1e5), not a list."""
        v = self.value
        return (isinstance(v, (int, float)) and not isinstance(v, bool)) or \
            (isinstance(v, str) and bool(_FLOAT.fullmatch(v.strip())))

    # ---- structure -----------------------------------------------------
    def mapping(self, allowed: Iterable[str] | None = None) -> "Node":
        if not isinstance(self.value, dict):
            raise self.error(f"is {_kind(self.value)}", "a mapping (key: value)")
        if allowed is not None:
            allowed = list(allowed)
            for key in self.value:
                if key not in allowed:
                    raise SpecError(self.file, self._join(key), f"unknown key {shown(key)}",
                                    "one of: " + ", ".join(allowed), self._line_of(key), did_you_mean(key, allowed))
        return self

    def _join(self, key) -> str:
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        key = clip(key, 60)
        return f"{self.path}.{key}" if self.path else key

    def _line_of(self, key):
        lines = getattr(self.value, "lines", None)
        if isinstance(self.value, LineDict) and key in lines:
            return lines[key]
        if isinstance(self.value, LineList) and isinstance(key, int) and key < len(lines):
            return lines[key]
        return self.line

    def has(self, key: str) -> bool:
        return isinstance(self.value, dict) and key in self.value

    def get(self, key: str, default: Any = _MISSING) -> "Node":
        """The value at `key`. A required key that is absent gives a node that raises "missing
        required key" (at the line of the enclosing mapping) as soon as it is read. A default
        from the schema (tuples) reads like YAML data (lists)."""
        if not isinstance(self.value, dict):
            raise self.error(f"is {_kind(self.value)}", "a mapping")
        if key not in self.value:
            return Node(_as_data(default), self._join(key), self.file, self.line)
        return Node(self.value[key], self._join(key), self.file, self._line_of(key))

    def items(self) -> list["Node"]:
        if not isinstance(self.value, list):
            raise self.error(f"is {_kind(self.value)}", "a list")
        return [Node(v, self._join(i), self.file, self._line_of(i)) for i, v in enumerate(self.value)]

    def entries(self) -> list[tuple[str, "Node"]]:
        self.mapping()
        return [(k, self.get(k)) for k in self.value]

    # ---- scalars -------------------------------------------------------
    def number(self, *, positive: bool = False, nonnegative: bool = False,
               unit: str = "", lo: float | None = None, hi: float | None = None) -> float:
        v = self.value
        kind = "a positive" if positive else "a non-negative" if nonnegative else "a"
        if isinstance(v, str) and _FLOAT.fullmatch(v.strip()):
            text = v.strip()            # YAML 1.1 reads 1e6 (no dot) as a string
            problem = literal_problem(text, float(text))
            if problem:
                raise self.error(problem, LITERAL_RULE)
            v = float(text)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(f"is {_kind(v)} ({shown(v)})", f"{kind} number{_unit(unit)}")
        v = float(v)
        if not math.isfinite(v):
            raise self.error(f"is {v}", f"{kind} finite number{_unit(unit)}")
        if magnitude_problem(v):
            raise self.error(magnitude_problem(v), f"{kind} number{_unit(unit)} within ±{MAX_MAGNITUDE:g}")
        if positive and v <= 0:
            raise self.error(f"must be > 0, got {v:g}", f"a positive number{_unit(unit)}")
        if nonnegative and v < 0:
            raise self.error(f"must be >= 0, got {v:g}", f"a non-negative number{_unit(unit)}")
        if lo is not None and v < lo:
            raise self.error(f"must be >= {lo:g}, got {v:g}", f"{kind} number{_unit(unit)} of at least {lo:g}")
        if hi is not None and v > hi:
            raise self.error(f"must be <= {hi:g}, got {v:g}", f"{kind} number{_unit(unit)} of at most {hi:g}")
        return v

    def string(self, choices: Iterable[str] | None = None) -> str:
        v = self.value
        if not isinstance(v, str) or not v:
            raise self.error(f"is {_kind(v)} ({shown(v)})", "a non-empty string")
        if choices is not None:
            choices = list(choices)
            if v not in choices:
                raise self.error(f"{shown(v)} is not allowed", "one of: " + ", ".join(choices),
                                 did_you_mean(v, choices))
        return v

    def name(self) -> str:
        """A name that becomes a C identifier (vdcgen.guards.NAME_RULE)."""
        v = self.string()
        problem = name_problem(v)
        if problem:
            raise self.error(problem, NAME_RULE)
        return v

    def boolean(self) -> bool:
        if not isinstance(self.value, bool):
            raise self.error(f"is {_kind(self.value)} ({shown(self.value)})", "true or false")
        return self.value

    def vector(self, n: int | None = None, **kw) -> tuple[float, ...]:
        if not isinstance(self.value, list):
            raise self.error(f"is {_kind(self.value)} ({shown(self.value)})",
                             f"a list of {n if n else 'some'} numbers")
        if n is not None and len(self.value) != n:
            raise self.error(f"has {len(self.value)} entries", f"exactly {n} numbers")
        return tuple(item.number(**kw) for item in self.items())

    def matrix(self, n: int, *, unit: str = "") -> tuple[tuple[float, ...], ...]:
        """n numbers (a diagonal) or an n x n nested list; a scalar means scalar * identity."""
        v = self.value
        if self.is_number():
            s = self.number(unit=unit)
            return tuple(tuple(s if i == j else 0.0 for j in range(n)) for i in range(n))
        if isinstance(v, list) and v and all(isinstance(r, list) for r in v):
            rows = self.items()
            if len(rows) != n:
                raise self.error(f"has {len(rows)} rows", f"a {n}x{n} matrix")
            return tuple(r.vector(n, unit=unit) for r in rows)
        if isinstance(v, list):
            d = self.vector(n, unit=unit)
            return tuple(tuple(d[i] if i == j else 0.0 for j in range(n)) for i in range(n))
        raise self.error(f"is {_kind(v)}", f"a number, a list of {n} numbers (diagonal) or a {n}x{n} matrix")


def key_lines(data, path: str = "", out: dict | None = None) -> dict[str, int]:
    """{key path: line} of every mapping key and list item in YAML data from `load_yaml`, with
    the key paths the parser's errors use (`bodies[0].mass`)."""
    out = {} if out is None else out
    if isinstance(data, LineDict):
        for k, v in data.items():
            sub = f"{path}.{k}" if path else str(k)
            out[sub] = data.lines.get(k)
            key_lines(v, sub, out)
    elif isinstance(data, LineList):
        for i, v in enumerate(data):
            sub = f"{path}[{i}]"
            out[sub] = data.lines[i]
            key_lines(v, sub, out)
    return out


def line_at(lines: dict, path: str) -> int | None:
    """The line of `path`, or of its nearest enclosing key that has one."""
    while path:
        if lines.get(path) is not None:
            return lines[path]
        cut = max(path.rfind("."), path.rfind("["))
        path = path[:cut] if cut > 0 else ""
    return None


def did_you_mean(value, choices) -> str | None:
    """'did you mean 'x'?' for a near miss among `choices` (short values only: difflib is quadratic)."""
    if not isinstance(value, str) or len(value) > 100:
        return None
    close = difflib.get_close_matches(value, list(choices), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


def _as_data(value):
    """Schema values as YAML data: tuples become lists, so a default reads like a written value."""
    return [_as_data(v) for v in value] if isinstance(value, tuple) else value


def _unit(unit: str) -> str:
    return f" in {unit}" if unit else ""


def _kind(v: Any) -> str:
    """What a YAML value is, with its article: "a string", "null", ..."""
    if v is None:
        return "null (no value)"
    for types, kind in ((bool, "a boolean"), ((int, float), "a number"), (str, "a string"),
                        (list, "a list"), (dict, "a mapping")):
        if isinstance(v, types):
            return kind
    return f"a {type(v).__name__}"
