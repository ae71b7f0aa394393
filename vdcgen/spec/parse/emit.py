"""The `emit:` section: the scalar type, the board and the footprint `vdcgen compile` uses when
its options do not say (docs/spec.md). The board's name is checked where the boards are
(vdcgen.emit.targets), with this file's line."""
from __future__ import annotations

from ...scalar import SCALARS
from .. import schema as S
from ..reader import Node

KEYS = ["real", "target", "footprint"]


def emit(n: Node) -> S.Emit:
    n.mapping(KEYS)
    return S.Emit(real=n.get("real").string(SCALARS) if n.has("real") else None,
                  target=n.get("target").string() if n.has("target") else None,
                  footprint=n.get("footprint").boolean() if n.has("footprint") else None)
