"""The plant overrides' checks: a mapping of keys onto a frozen dataclass, every value checked,
every error one line with the key path (vdcgen.plant.params holds the format)."""
from __future__ import annotations

import math
from dataclasses import fields, replace
from typing import Any

from ..errors import SpecError, shown
from ..guards import MAX_MAGNITUDE, magnitude_problem

SOURCE = "plant overrides"
POSITIVE = {"smoothing_velocity", "stribeck_velocity", "slip_velocity", "beta", "Va0", "Vb0",
            "Aa", "Ab", "stroke", "spool_frequency", "spool_damping", "transition_pressure",
            "pressure_full_scale", "p_supply", "k", "n", "piston_resolution", "joint_resolution", "payload_mass",
            "frequency", "valve", "displacement", "ratio"}
VECTORS = {"point", "normal"}


def join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def error(path: str, problem: str, expected: str | None = None) -> SpecError:
    return SpecError(SOURCE, path, problem, expected)


def mapping(value: Any, path: str) -> dict:
    if not isinstance(value, dict):
        raise error(path, f"is {shown(value)}", "a mapping")
    return value


def number(value: Any, path: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise error(path, f"is {shown(value)}", "a finite number")
    if magnitude_problem(value):
        raise error(path, magnitude_problem(value), f"a number within ±{MAX_MAGNITUDE:g}")
    if key in POSITIVE and value <= 0:
        raise error(path, f"is {value:g}", "a positive number")
    if key not in POSITIVE and value < 0:
        raise error(path, f"is {value:g}", "a non-negative number")
    return float(value)


def apply(obj, d: Any, path: str, aliases: dict[str, tuple[str, ...]] | None = None, hidden: tuple[str, ...] = ()):
    """dataclasses.replace(obj, **d) after checking keys and values; `aliases` set several fields
    at once, `hidden` fields are not keys."""
    d = mapping(d, path)
    aliases = aliases or {}
    names = [f.name for f in fields(obj) if f.name not in hidden]
    changes: dict[str, Any] = {}
    for key, value in d.items():
        p = join(path, key)
        if key in aliases:
            for target in aliases[key]:
                changes[target] = number(value, p, key)
        elif key not in names:
            raise error(p, "unknown key", "one of: " + ", ".join(sorted([*names, *aliases])))
        elif key in VECTORS:
            changes[key] = vector(value, p, key)
        elif key == "seed":
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise error(p, f"is {shown(value)}", "a non-negative integer")
            changes[key] = value
        else:
            changes[key] = number(value, p, key)
    return replace(obj, **changes)


def vector(value: Any, path: str, key: str):
    """A 3-vector of finite numbers (`point` may be None: no surface); `normal` is made unit."""
    if value is None and key == "point":
        return None
    ok = isinstance(value, (list, tuple)) and len(value) == 3 and all(
        not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) for v in value)
    if not ok:
        raise error(path, f"is {shown(value)}", "three finite numbers" + (" or null" if key == "point" else ""))
    v = tuple(float(x) for x in value)
    if key == "normal":
        norm = math.sqrt(sum(x * x for x in v))
        if norm < 1e-9:
            raise error(path, f"is {shown(value)}", "a non-zero normal")
        v = tuple(x / norm for x in v)
    return v
