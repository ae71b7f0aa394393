"""Typed access to raw YAML data with key paths, line numbers and clear errors."""
from __future__ import annotations

import difflib
import math
import re
from typing import Any, Iterable

from ..errors import SpecError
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
                    close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
                    hint = f"did you mean '{close[0]}'?" if close else None
                    raise SpecError(self.file, self._join(key), f"unknown key '{key}'",
                                    "one of: " + ", ".join(allowed), self._line_of(key), hint)
        return self

    def _join(self, key) -> str:
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else str(key)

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
        required key" (at the line of the enclosing mapping) as soon as it is read."""
        if not isinstance(self.value, dict):
            raise self.error(f"is {_kind(self.value)}", "a mapping")
        if key not in self.value:
            return Node(default, self._join(key), self.file, self.line)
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
            v = float(v)  # YAML 1.1 reads 1e6 (no dot) as a string
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(f"is {_kind(v)} ({v!r})", f"{kind} number{_unit(unit)}")
        v = float(v)
        if not math.isfinite(v):
            raise self.error(f"is {v}", f"{kind} finite number{_unit(unit)}")
        if positive and v <= 0:
            raise self.error(f"must be > 0, got {v:g}", f"a positive number{_unit(unit)}")
        if nonnegative and v < 0:
            raise self.error(f"must be >= 0, got {v:g}", f"a non-negative number{_unit(unit)}")
        if lo is not None and v < lo:
            raise self.error(f"must be >= {lo:g}, got {v:g}")
        if hi is not None and v > hi:
            raise self.error(f"must be <= {hi:g}, got {v:g}")
        return v

    def string(self, choices: Iterable[str] | None = None) -> str:
        v = self.value
        if not isinstance(v, str) or not v:
            raise self.error(f"is {_kind(v)} ({v!r})", "a non-empty string")
        if choices is not None:
            choices = list(choices)
            if v not in choices:
                close = difflib.get_close_matches(v, choices, n=1, cutoff=0.6)
                raise self.error(f"'{v}' is not allowed", "one of: " + ", ".join(choices),
                                 f"did you mean '{close[0]}'?" if close else None)
        return v

    def name(self) -> str:
        v = self.string()
        if not v.isascii() or not (v[0].isalpha() or v[0] == "_") or not all(c.isalnum() or c == "_" for c in v):
            raise self.error(f"'{v}' is not a valid name",
                             "ASCII letters, digits and '_', starting with a letter or '_' (it becomes a C identifier)")
        return v

    def boolean(self) -> bool:
        if not isinstance(self.value, bool):
            raise self.error(f"is {_kind(self.value)} ({self.value!r})", "true or false")
        return self.value

    def vector(self, n: int | None = None, **kw) -> tuple[float, ...]:
        if not isinstance(self.value, list):
            raise self.error(f"is {_kind(self.value)} ({self.value!r})",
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
