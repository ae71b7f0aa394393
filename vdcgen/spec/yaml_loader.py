"""Safe YAML loading that remembers the line of every mapping key and sequence item."""
from __future__ import annotations

import yaml

from ..errors import SpecError


class LineDict(dict):
    """A dict that knows the 1-based line of each key (`lines`) and of itself (`line`)."""

    line: int | None = None
    lines: dict


class LineList(list):
    line: int | None = None
    lines: list


class _Loader(yaml.SafeLoader):
    """SafeLoader: no Python object construction; records source lines."""


def _mapping(loader: _Loader, node: yaml.MappingNode) -> LineDict:
    explicit = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        if isinstance(key_node, yaml.ScalarNode) and key_node.value in explicit:
            raise SpecError(None, key_node.value, "duplicate key", "each key once",
                            line=key_node.start_mark.line + 1)
        explicit.add(getattr(key_node, "value", None))
    loader.flatten_mapping(node)  # YAML merge keys (<<: *anchor); explicit keys win
    out = LineDict()
    out.line = node.start_mark.line + 1
    out.lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, str):
            raise SpecError(None, str(key), "mapping keys must be strings",
                            line=key_node.start_mark.line + 1)
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = key_node.start_mark.line + 1
    return out


def _sequence(loader: _Loader, node: yaml.SequenceNode) -> LineList:
    out = LineList(loader.construct_object(child, deep=True) for child in node.value)
    out.line = node.start_mark.line + 1
    out.lines = [child.start_mark.line + 1 for child in node.value]
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)


def load_yaml(text: str, file: str | None):
    """Parse YAML text safely. Raises SpecError with file and line on any problem."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader derives from SafeLoader
    except SpecError as err:
        err.file = file
        raise SpecError(file, err.path, err.problem, err.expected, err.line) from None
    except yaml.constructor.ConstructorError as err:
        mark = err.problem_mark
        line = mark.line + 1 if mark else None
        tag = ""
        if err.problem and "tag" in err.problem:
            tag = err.problem.split("tag")[-1].strip(" '")
        raise SpecError(file, "<document>",
                        f"YAML tag {tag!r} is not allowed (vdcgen never constructs objects from YAML)"
                        if tag else f"YAML construction error: {err.problem}",
                        "plain YAML: mappings, lists, numbers and strings", line=line) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = mark.line + 1 if mark else None
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise SpecError(file, "<document>", f"YAML syntax error: {problem}",
                        "valid YAML", line=line) from None
