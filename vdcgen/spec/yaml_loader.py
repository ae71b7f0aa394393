"""Safe YAML loading that remembers the line of every mapping key and sequence item.

The document is composed first and its node tree checked (tags, key types, duplicate keys, number
literals), with key paths, before anything is constructed: a `!!python/...` tag is rejected, never
executed. While composing, the limits of vdcgen.guards hold: nesting depth, and the size of the
document with every alias expanded (an alias bomb is rejected at the list that multiplies it, at
once, whatever its expanded size); an alias inside its own anchor is rejected too.
"""
from __future__ import annotations

import yaml

from ..errors import SpecError, clip, shown
from ..guards import LITERAL_RULE, MAX_DEPTH, MAX_NODES, depth_problem, literal_problem, size_problem

_STR = "tag:yaml.org,2002:str"
_MERGE = "tag:yaml.org,2002:merge"
_INT = "tag:yaml.org,2002:int"
_FLOAT_TAG = "tag:yaml.org,2002:float"
_FLOATS = yaml.constructor.SafeConstructor()     # reads a float literal (1.0e400 -> inf)
_PLAIN = "plain YAML: mappings, lists, numbers and strings"


class LineDict(dict):
    """A dict that knows the 1-based line of each key (`lines`) and of itself (`line`)."""

    line: int | None = None
    lines: dict


class LineList(list):
    line: int | None = None
    lines: list


class _Loader(yaml.SafeLoader):
    """SafeLoader: no Python object construction; records source lines; composes within the
    depth and expanded-size limits (vdcgen.guards)."""

    def __init__(self, text: str, file: str | None):
        super().__init__(text)
        self.file = file
        self._path: list[str] = []          # key path of the node being composed
        self._size: dict[int, int] = {}     # id(node) -> its size with aliases expanded

    def compose_node(self, parent, index):
        event = self.peek_event()
        line = event.start_mark.line + 1
        self._path.append(_piece(parent, index))
        try:
            problem = depth_problem(len(self._path))
            if problem:
                raise SpecError(self.file, self._where(), problem, f"at most {MAX_DEPTH} levels", line)
            node = super().compose_node(parent, index)
            if isinstance(event, yaml.AliasEvent):
                if id(node) not in self._size:
                    raise SpecError(self.file, self._where(), f"alias *{clip(event.anchor, 40)} is inside "
                                    "its own anchor (a recursive structure)", "aliases of complete nodes", line)
            else:
                self._size[id(node)] = 1 + sum(self._size[id(c)] for c in _children(node))
            problem = size_problem(self._size[id(node)])
            if problem:
                raise SpecError(self.file, self._where(), problem + " (aliases count at every use)",
                                f"a document of at most {MAX_NODES} nodes", line)
            return node
        finally:
            self._path.pop()

    def _where(self) -> str:
        return "".join(self._path).lstrip(".")


def _piece(parent, index) -> str:
    """This node's step in the key path: `.key` in a mapping, `[i]` in a list, `` at the root."""
    if isinstance(parent, yaml.SequenceNode):
        return f"[{index}]"
    if isinstance(parent, yaml.MappingNode):
        if index is None:
            return ".<key>"                  # the key node itself
        return "." + clip(index.value if isinstance(index, yaml.ScalarNode) else "?", 60)
    return ""


def _children(node: yaml.Node):
    if isinstance(node, yaml.SequenceNode):
        return node.value
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return ()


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
                        f"YAML tag '{clip(_short(node.tag), 80)}' is not allowed (vdcgen never constructs "
                        "objects from YAML)", _PLAIN, line)
    if node.tag in (_INT, _FLOAT_TAG):
        value = _FLOATS.construct_yaml_float(node) if node.tag == _FLOAT_TAG else None
        problem = literal_problem(node.value, value)
        if problem:
            raise SpecError(file, path, problem, LITERAL_RULE, line)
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
                raise SpecError(file, sub, f"mapping key {shown(key)} is a {clip(_short(key_node.tag), 80)}, "
                                "not a string", "string keys (quote it)", key_line)
            if key in keys:
                raise SpecError(file, sub, f"duplicate key {shown(key)}", "each key once per mapping", key_line)
            keys.add(key)
            _check(value_node, sub, file, seen)


def load_yaml(text: str, file: str | None):
    """Parse YAML text safely. Raises SpecError with file, key path and line on any problem."""
    loader = None
    try:
        loader = _Loader(text, file)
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
