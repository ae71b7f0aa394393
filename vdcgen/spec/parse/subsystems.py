"""The subsystems section: groups of bodies joined by fixed joints, each one VDC object.

Unlisted bodies that hang on a fixed joint join their parent's group; every other body is an
object of its own.
"""
from __future__ import annotations

from .. import schema as S
from ..reader import Node
from .common import BASE, parts, unique, unknown


def subsystems(n: Node, bodies, joints) -> tuple[S.Subsystem, ...]:
    groups, listed, listed_at = _listed(n, {x.name for x in bodies})
    unique(n, [g.name for g in groups], reserved={BASE, "environment"})
    by_child = {j.child: j for j in joints}
    owner = _owners(joints, listed)
    _check_rigid(n, groups, by_child)
    for j in joints:
        if j.type == "fixed" and owner.get(j.parent, BASE) != owner[j.child] and j.parent in owner:
            at = listed_at.get(j.child) or listed_at[j.parent]
            raise at.error(f"fixed joint '{j.name}' joins '{j.parent}' (in '{owner[j.parent]}') and "
                           f"'{j.child}' (in '{owner[j.child]}'), splitting one rigid body across two subsystems",
                           "bodies joined by a fixed joint in the same subsystem")
    out = {g.name: list(g.bodies) for g in groups}
    for b in bodies:
        o = owner[b.name]
        if o == BASE or o in out and b.name in out[o]:
            continue
        out.setdefault(o, []).append(b.name)
    order = [b.name for b in bodies]
    return tuple(S.Subsystem(k, tuple(sorted(v, key=order.index))) for k, v in out.items())


def _listed(n: Node, body_names: set[str]):
    """The subsystems as written, and the subsystem (and node) of each body they list."""
    listed: dict[str, str] = {}
    listed_at: dict[str, Node] = {}
    groups: list[S.Subsystem] = []
    for item in parts(n):
        item.mapping(["name", "bodies"])
        name = item.get("name").name()
        member_nodes = item.get("bodies").items()
        members = tuple(b.name() for b in member_nodes)
        if not members:
            raise item.get("bodies").error("is empty", "at least one body")
        for b, bn in zip(members, member_nodes):
            if b not in body_names:
                raise unknown(bn, "body", b, body_names)
            if b in listed:
                raise bn.error(f"body '{b}' is already in subsystem '{listed[b]}'", "each body in one subsystem")
            listed[b], listed_at[b] = name, bn
        if name in body_names and name not in members:
            raise item.get("name").error(f"'{name}' is the name of a body outside this subsystem",
                                         "a subsystem name that is not another body's (unlisted bodies "
                                         "become subsystems named after themselves)")
        groups.append(S.Subsystem(name, members))
    return groups, listed, listed_at


def _owners(joints, listed: dict[str, str]) -> dict[str, str]:
    """Each body's subsystem: as listed; else its parent's across a fixed joint (base's if welded
    to base); else its own."""
    owner = dict(listed)
    for j in joints:
        if j.child not in owner:
            if j.type == "fixed" and j.parent in owner:
                owner[j.child] = owner[j.parent]
            elif j.type == "fixed" and j.parent == BASE:
                owner[j.child] = BASE
            else:
                owner[j.child] = j.child
    return owner


def _check_rigid(n: Node, groups, by_child) -> None:
    """Each listed group is one rigid body: its members joined by fixed joints, one root, moved."""
    for gi, g in enumerate(groups):
        roots = [b for b in g.bodies if by_child[b].parent not in g.bodies]
        gn = n.items()[gi]
        if len(roots) != 1:
            raise gn.get("bodies").error(f"bodies {', '.join(roots)} are not joined to each other",
                                         "bodies connected by fixed joints, forming one rigid body")
        root_joint = by_child[roots[0]]
        if root_joint.type == "fixed" and root_joint.parent == BASE:
            raise gn.get("bodies").error(
                f"body '{roots[0]}' is welded to 'base' by fixed joint '{root_joint.name}', so nothing moves it",
                "a subsystem driven by a revolute or prismatic joint (bodies fixed to base are part of the base)")
        for b in g.bodies:
            if b != roots[0] and by_child[b].type != "fixed":
                raise gn.get("bodies").error(
                    f"body '{b}' hangs on {by_child[b].type} joint '{by_child[b].name}'",
                    "only bodies joined by fixed joints in one subsystem (they move as one rigid body)")
