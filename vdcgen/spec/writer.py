"""Spec YAML text from plain data: the one writer of specs (the URDF importer, the benchmark's
random chains).

`spec_text(data)` takes a spec as the YAML reader would return it (dicts, lists, str, float,
int) and emits it with PyYAML's safe emitter, so every name is quoted exactly when YAML would
otherwise read it as something else, and every float is written by `repr` (it reads back to
the same double). The layout is fixed, so the text is deterministic:

* the top-level sections in the order given, a blank line between them, an optional comment
  line above a section (`comments`), comment lines before (`header`) and after (`footer`);
* lists of parts (bodies, joints, ...) in block style, indented under their key;
* a vector, or a mapping of scalars and vectors (an origin, an inertia, limits, a small part),
  in flow style on one line: `com: [0.0, 0.0, 0.05]`.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import yaml

WIDTH = 120    # flow collections wider than this wrap


class _Dumper(yaml.SafeDumper):
    """The safe dumper with block lists indented under their key."""

    def increase_indent(self, flow=False, indentless=False):
        return super().increase_indent(flow, False)


def _is_scalar(v) -> bool:
    return v is None or isinstance(v, (str, int, float, bool))


def _is_leaf(v) -> bool:
    """A scalar, or a list of scalars: what a flow collection may hold."""
    return _is_scalar(v) or (isinstance(v, (list, tuple)) and all(_is_scalar(x) for x in v))


def _represent_list(dumper, data):
    flow = all(_is_scalar(x) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", list(data), flow_style=flow)


def _represent_dict(dumper, data):
    flow = all(_is_leaf(v) for v in data.values())
    return dumper.represent_mapping("tag:yaml.org,2002:map", list(data.items()), flow_style=flow)


class _Section(dict):
    """One top-level key and its value: always a block mapping."""


def _represent_section(dumper, data):
    return dumper.represent_mapping("tag:yaml.org,2002:map", list(data.items()), flow_style=False)


_Dumper.add_representer(_Section, _represent_section)
_Dumper.add_representer(list, _represent_list)
_Dumper.add_representer(tuple, _represent_list)
_Dumper.add_representer(dict, _represent_dict)


def _plain(value):
    """Plain Python data: numpy scalars and arrays become Python numbers and lists."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return _plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float) and value == 0:
        return 0.0                      # -0.0 is written 0.0
    return value


def _comment(lines: Sequence[str]) -> list[str]:
    return [f"# {ln}".rstrip() for ln in lines]


def spec_text(data: Mapping, *, header: Sequence[str] = (), comments: Mapping[str, str] | None = None,
              footer: Sequence[str] = ()) -> str:
    """YAML text of the spec `data` (see the module docstring); `comments[section]` is a comment
    line above that top-level section."""
    comments = comments or {}
    out = _comment(header)
    blocks: list[str] = []
    for key, value in data.items():
        body = yaml.dump(_Section({key: _plain(value)}), Dumper=_Dumper, sort_keys=False, allow_unicode=True,
                         default_flow_style=False, width=WIDTH)
        lines = _comment([comments[key]]) if key in comments else []
        blocks.append("\n".join(lines + [body.rstrip("\n")]))
    # scalars (name, gravity, sample_time) sit together; a blank line before every block section
    text: list[str] = list(out)
    for block, value in zip(blocks, data.values()):
        if not _is_leaf(_plain(value)) and text:
            text.append("")
        text.append(block)
    if footer:
        text += [""] + _comment(footer)
    return "\n".join(text) + "\n"
