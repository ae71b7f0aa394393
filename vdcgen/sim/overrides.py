"""A scenario's `spec_overrides` (and `force`), merged into the spec the controller is built from.

The merge works on the spec's YAML tree (vdcgen.spec.yaml_loader), copy-on-write, and the parser
checks the result (docs/simulation.md, Scenarios):

* a mapping merges into a mapping key by key, recursively; any other value replaces the spec's;
* a mapping given for a list of named entries (bodies, joints, actuators, frames, subsystems)
  merges into the entries by name: `actuators: {lift_cylinder: {control: {k_x: 1.0e-2}}}`;
* every key must match something: a name an entry of that list, a key one the spec format accepts
  at that place (else the parser rejects it);
* every error points at the scenario: an error at or under an overridden key names its
  `spec_overrides.…` path and line; an error the overrides cause elsewhere in the spec names
  `spec_overrides` and the spec key it broke.
"""
from __future__ import annotations

from ..errors import SpecError, shown
from ..spec.reader import did_you_mean
from ..spec.yaml_loader import LineDict, LineList

ROOT = "spec_overrides"


def merge(tree, overrides: dict, scenario, origins: dict, spec_path: str = "", ov_path: str = ROOT):
    """`tree` with `overrides` merged in; records {spec key path: scenario key path} in `origins`."""
    out = _copy_mapping(tree)
    for key, value in overrides.items():
        sp = f"{spec_path}.{key}" if spec_path else str(key)
        op = f"{ov_path}.{key}"
        current = tree.get(key) if isinstance(tree, dict) else None
        if isinstance(value, dict) and isinstance(current, dict):
            out[key] = merge(current, value, scenario, origins, sp, op)
        elif isinstance(value, dict) and _named_list(current):
            out[key] = _merge_by_name(current, value, scenario, origins, sp, op)
        else:
            out[key] = value
            origins[sp] = op
    return out


def _merge_by_name(entries: list, overrides: dict, scenario, origins: dict, spec_path: str, ov_path: str):
    names = [e["name"] for e in entries]
    out = LineList(entries)
    out.line, out.lines = getattr(entries, "line", None), list(getattr(entries, "lines", []))
    for name, value in overrides.items():
        op = f"{ov_path}.{name}"
        if name not in names:
            raise scenario.error(op, f"no entry of the spec's {spec_path} is named {shown(name)}",
                                 "one of: " + ", ".join(map(str, names)), did_you_mean(name, map(str, names)))
        if not isinstance(value, dict):
            raise scenario.error(op, f"is {shown(value)}", f"a mapping of keys of {spec_path} '{name}' to change")
        i = names.index(name)
        out[i] = merge(entries[i], value, scenario, origins, f"{spec_path}[{i}]", op)
    return out


def _named_list(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(e, dict) and "name" in e for e in v)


def _copy_mapping(tree) -> LineDict:
    out = LineDict(tree if isinstance(tree, dict) else {})
    out.line = getattr(tree, "line", None)
    out.lines = dict(getattr(tree, "lines", {}))
    return out


def at_scenario(err: SpecError, origins: dict, scenario) -> SpecError:
    """The parser's error in the merged spec, moved to the scenario key that caused it."""
    path = err.path or ""
    hits = [sp for sp in origins if path == sp or path.startswith(sp + ".") or path.startswith(sp + "[")]
    if hits:
        sp = max(hits, key=len)
        return scenario.error(origins[sp] + path[len(sp):], err.problem, err.expected, err.hint)
    return scenario.error(ROOT, f"makes the spec invalid at {path or '<document>'}: {err.problem}",
                          err.expected, err.hint)


def plain(v):
    """LineDict/LineList trees as plain dicts and lists (for yaml.safe_dump)."""
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, list):
        return [plain(x) for x in v]
    return v
