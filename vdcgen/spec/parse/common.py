"""What every section of the parser shares: the reserved base, lists of parts, unique names,
"unknown x" errors, and symmetric positive-definite matrices."""
from __future__ import annotations

import numpy as np

from ...errors import SpecError, shown
from ...guards import MAX_NAME_CHARS, MAX_PARTS
from ..reader import Node, did_you_mean

from ...dynamics import BASE  # noqa: F401 (re-exported as vdcgen.spec.BASE)


def c_name(stem: str) -> str:
    """The default spec name: the file name made a C identifier (guards.NAME_RULE)."""
    name = "".join(c if c.isascii() and c.isalnum() else "_" for c in stem)
    if not name or not (name[0].isalpha() or name[0] == "_"):
        name = "robot_" + name
    return name[:MAX_NAME_CHARS]


def parts(node: Node) -> list[Node]:
    """The entries of a list of bodies, joints, frames, actuators or subsystems (guards.MAX_PARTS)."""
    items = node.items()
    if len(items) > MAX_PARTS:
        raise node.error(f"has {len(items)} entries", f"at most {MAX_PARTS}")
    return items


def unique(node: Node, names: list[str], reserved: set[str] = frozenset()) -> None:
    seen: dict[str, Node] = {}
    for item, name in zip(node.items(), names):
        if name in reserved:
            raise item.get("name").error(f"'{name}' is a reserved name", "a name other than " + ", ".join(sorted(reserved)))
        if name in seen:
            first = seen[name]
            raise item.get("name").error(f"duplicate name '{name}'", "unique names",
                                         f"first used at {first.path}, line {first.line}")
        seen[name] = item.get("name")


def unknown(node: Node, what: str, value: str, choices) -> SpecError:
    """'unknown body 'x'; expected one of: ... (did you mean ...?)'."""
    choices = sorted(choices)
    return node.error(f"unknown {what} {shown(value)}",
                      "one of: " + ", ".join(choices) if choices else f"a declared {what} (there are none)",
                      did_you_mean(value, choices))


def check_spd(node: Node, M, expected: str) -> None:
    A = np.array(M)
    if not np.allclose(A, A.T):
        raise node.error("is not symmetric", expected)
    eig = np.linalg.eigvalsh(A)
    if eig.min() <= 0:
        raise node.error(f"is not positive-definite (eigenvalues {', '.join(f'{e:.4g}' for e in eig)})", expected)
