"""Safe YAML loading that remembers the line of every mapping key and sequence item.

The document is composed first and its node tree checked (tags, key types, duplicate keys), with
key paths, before anything is constructed: a `!!python/...` tag is rejected, never executed.
"""
from __future__ import annotations

import yaml

from ..errors import SpecError

_STR = "tag:yaml.org,2002:str"
_MERGE = "tag:yaml.org,2002:merge"
_PLAIN = "plain YAML: mappings, lists, numbers and strings"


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
    loader.flatten_mapping(node)  # YAML merge keys (<<: *anchor); explicit keys win
    out = LineDict()
    out.line = node.start_mark.line + 1
    out.lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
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


def _short(tag: str) -> str:
    return "!!" + tag[len("tag:yaml.org,2002:"):] if tag.startswith("tag:yaml.org,2002:") else tag


def _check(node: yaml.Node, path: str, file: str | None, seen: set) -> None:
    """Reject unknown tags, non-string and duplicate keys, naming the key path."""
    if id(node) in seen:  # an alias: already checked where its anchor is
        return
    seen.add(id(node))
    line = node.start_mark.line + 1
    if node.tag is None or node.tag not in _Loader.yaml_constructors:
        raise SpecError(file, path,
                        f"YAML tag '{_short(node.tag)}' is not allowed (vdcgen never constructs objects from YAML)",
                        _PLAIN, line)
    if isinstance(node, yaml.SequenceNode):
        for i, child in enumerate(node.value):
            _check(child, f"{path}[{i}]", file, seen)
    elif isinstance(node, yaml.MappingNode):
        keys = set()
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE:
                _check(value_node, path, file, seen)
                continue
            key_line = key_node.start_mark.line + 1
            key = getattr(key_node, "value", "?") if isinstance(key_node, yaml.ScalarNode) else "?"
            sub = f"{path}.{key}" if path else str(key)
            if key_node.tag != _STR:
                raise SpecError(file, sub, f"mapping key {key!r} is a {_short(key_node.tag)}, not a string",
                                "string keys (quote it)", key_line)
            if key in keys:
                raise SpecError(file, sub, f"duplicate key '{key}'", "each key once per mapping", key_line)
            keys.add(key)
            _check(value_node, sub, file, seen)


def load_yaml(text: str, file: str | None):
    """Parse YAML text safely. Raises SpecError with file, key path and line on any problem."""
    loader = None
    try:
        loader = _Loader(text)
        node = loader.get_single_node()
        if node is None:
            return None
        _check(node, "", file, set())
        return loader.construct_document(node)
    except yaml.constructor.ConstructorError as err:
        mark = err.problem_mark or err.context_mark
        raise SpecError(file, "", f"YAML construction error: {_describe(err)}", _PLAIN,
                        line=mark.line + 1 if mark else None) from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        raise SpecError(file, "", f"YAML syntax error: {_describe(err)}", "valid YAML",
                        line=mark.line + 1 if mark else None) from None
    except yaml.reader.ReaderError as err:  # a character YAML does not allow, e.g. NUL
        raise SpecError(file, "", f"YAML error: {str(err).splitlines()[0]}", "printable UTF-8 text",
                        line=text.count("\n", 0, err.position) + 1) from None
    except yaml.YAMLError as err:
        raise SpecError(file, "", f"YAML error: {str(err).splitlines()[0]}", "valid YAML") from None
    finally:
        if loader is not None:
            loader.dispose()


def _describe(err: yaml.MarkedYAMLError) -> str:
    return ", ".join(p for p in (err.context, err.problem) if p) or str(err).splitlines()[0]
