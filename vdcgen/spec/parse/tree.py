"""The tree sections of a spec: bodies (mass properties), joints, their tree, and frames."""
from __future__ import annotations

import math

from ...dynamics.inertia import inertia_problem
from .. import schema as S
from ..reader import Node
from ..schema import default
from .common import BASE, unknown


def body(n: Node) -> S.Body:
    n.mapping(["name", "mass", "com", "inertia"])
    name = n.get("name").name()
    mass = n.get("mass").number(positive=True, unit="kg")
    com = n.get("com", default(S.Body, "com")).vector(3, unit="m")
    inode = n.get("inertia").mapping(["ixx", "iyy", "izz", "ixy", "ixz", "iyz"])
    vals = {k: inode.get(k, default(S.Inertia, k)).number(unit="kg m²") for k in ["ixy", "ixz", "iyz"]}
    vals.update({k: inode.get(k).number(nonnegative=True, unit="kg m²") for k in ["ixx", "iyy", "izz"]})
    inertia = S.Inertia(**vals)
    problem = inertia_problem(inertia.matrix())
    if problem:
        raise inode.error(*problem)
    return S.Body(name, mass, com=com, inertia=inertia)


def origin(n: Node) -> S.Origin:
    n.mapping(["xyz", "rpy"])
    return S.Origin(n.get("xyz", default(S.Origin, "xyz")).vector(3, unit="m"),
                    n.get("rpy", default(S.Origin, "rpy")).vector(3, unit="rad"))


def joint(n: Node) -> S.Joint:
    n.mapping(["name", "type", "parent", "child", "origin", "axis", "limits", "damping"])
    name = n.get("name").name()
    jtype = n.get("type").string(["revolute", "prismatic", "fixed"])
    parent = n.get("parent").name()
    child = n.get("child").name()
    where = origin(n.get("origin", {}))
    axis_node = n.get("axis", default(S.Joint, "axis"))
    axis = axis_node.vector(3)
    norm = math.sqrt(sum(a * a for a in axis))
    if jtype != "fixed" and norm < 1e-9:
        raise axis_node.error("is the zero vector", "a non-zero joint axis (it is normalised)")
    axis = tuple(a / norm for a in axis) if norm > 0 else default(S.Joint, "axis")
    lower = upper = velocity = None
    if n.has("limits"):
        lim = n.get("limits").mapping(["lower", "upper", "velocity"])
        unit = "rad" if jtype == "revolute" else "m"
        if lim.has("lower") or lim.has("upper") or not lim.has("velocity"):
            lower = lim.get("lower").number(unit=unit)
            upper = lim.get("upper").number(unit=unit)
            if lower >= upper:
                raise lim.get("upper").error(f"upper {upper:g} is not above lower {lower:g}", "lower < upper")
        if lim.has("velocity"):
            velocity = lim.get("velocity").number(positive=True, unit=unit + "/s")
    damping = n.get("damping", default(S.Joint, "damping")).number(
        nonnegative=True, unit="N m s/rad" if jtype == "revolute" else "N s/m")
    if damping and jtype == "fixed":
        raise n.get("damping").error("is set on a fixed joint", "damping on a passive (unactuated) moving joint")
    return S.Joint(name, jtype, parent, child, where, axis, lower, upper, velocity, damping)


def check_tree(root: Node, bodies, joints) -> None:
    """Every body has exactly one parent joint, the joints form a tree rooted at base, in order."""
    jnodes = root.get("joints").items()
    _check_ends(jnodes, {b.name for b in bodies}, joints)
    by_child = {j.child: j for j in joints}
    for j, jn in zip(joints, jnodes):   # loops: walk to base
        seen, b = [j.child], j.parent
        while b != BASE:
            if b in seen:
                raise jn.get("parent").error(f"joints form a loop: {' -> '.join(seen + [b])}",
                                             "a tree rooted at 'base'")
            seen.append(b)
            if b not in by_child:
                break
            b = by_child[b].parent
    bnodes = root.get("bodies").items()
    for b, bn in zip(bodies, bnodes):
        if b.name not in by_child:
            what = "has no parent joint" if any(j.parent == b.name for j in joints) else "is connected to nothing"
            raise bn.get("name").error(f"body '{b.name}' {what}",
                                       "every body the child of one joint, tracing back to 'base'")
    order = {j.name: i for i, j in enumerate(joints)}
    for j, jn in zip(joints, jnodes):
        if j.parent != BASE:
            pj = by_child[j.parent]
            if order[pj.name] > order[j.name]:
                raise jn.get("name").error(f"joint '{j.name}' is listed before its parent joint '{pj.name}'",
                                           "joints listed from the base outwards")


def _check_ends(jnodes: list[Node], names: set[str], joints) -> None:
    """Each joint joins known bodies (or base, as parent), not a body to itself; one parent each."""
    parent_of: dict[str, str] = {}
    for j, jn in zip(joints, jnodes):
        for key in ("parent", "child"):
            v = getattr(j, key)
            if v not in names and not (key == "parent" and v == BASE):
                raise unknown(jn.get(key), "body", v, names | ({BASE} if key == "parent" else set()))
        if j.child == j.parent:
            raise jn.get("child").error(f"joint connects body '{j.child}' to itself", "a parent and a different child")
        if j.child in parent_of:
            raise jn.get("child").error(
                f"body '{j.child}' already has parent joint '{parent_of[j.child]}'",
                "each body the child of exactly one joint (a tree; closed loops are not supported)")
        parent_of[j.child] = j.name


def frame(n: Node, bodies) -> S.Frame:
    n.mapping(["name", "body", "origin"])
    name = n.get("name").name()
    on = n.get("body").name()
    if on not in {b.name for b in bodies} | {BASE}:
        raise unknown(n.get("body"), "body", on, {b.name for b in bodies} | {BASE})
    return S.Frame(name, on, origin(n.get("origin", {})))


def check_two_axis_hang(root: Node, joints, bodies, jnodes, driven) -> None:
    """Each passive subtree hangs from its pivot by two passive revolute joints whose axes cross
    there (a cardan: the second at the first's child's origin, not parallel), the link between them
    with its COM on the pivot. Then at rest its COM hangs below the pivot at every pose, and its
    load on the machine is its weight there, with no moment: what the controller's model lumps
    (vdcgen.model.passive). A single swing axis that tilts with the boom cannot hang its COM below
    the pivot, and would put a moment the controller does not see."""
    import numpy as np

    from ...dynamics.spatial import rpy_matrix
    passive = [j for j in joints if j.type != "fixed" and j.name not in driven]
    below = {j.child for j in passive}
    for r in (j for j in passive if j.parent not in below):
        nxt = [j for j in passive if j.parent == r.child]
        second = nxt[0] if len(nxt) == 1 else None
        body = next(b for b in bodies if b.name == r.child)
        ok = (r.type == "revolute" and second is not None and second.type == "revolute"
              and max(map(abs, second.origin.xyz)) < 1e-9 and max(map(abs, body.com)) < 1e-9)
        if ok:
            a2 = np.asarray(rpy_matrix(second.origin.rpy)) @ np.asarray(second.axis, float)
            ok = np.linalg.norm(np.cross(np.asarray(r.axis, float), a2)) > 0.1
        if not ok:
            raise jnodes[r.name].error(
                f"joint '{r.name}' is passive, but the subtree below it does not hang from two crossing axes",
                "two passive revolute joints at the pivot, the second at the first's child's origin and not "
                "parallel to it, with that child's COM at the pivot: the controller sees a passive subtree as its "
                "weight at the pivot, which holds only when it can hang below it at every pose")


def check_passive(root: Node, joints, actuators, frames, contact, bodies=()) -> None:
    """An unactuated moving joint is passive: allowed only distal to the contact frame {G} (below
    the body that carries it), with nothing actuated below it; `damping` only on passive joints.
    The controller sees a passive subtree as the load it puts on {G}'s body (vdcgen.model.passive).
    Without a contact section there is no controller, and nothing to check but the damping."""
    driven = {a.joint for a in actuators}
    jnodes = dict(zip((j.name for j in joints), root.get("joints").items()))
    by_child = {j.child: j for j in joints}
    carrier = next((f.body for f in frames if contact is not None and f.name == contact.frame), None)

    def above(body):                 # the joints from `body` up to the base
        while body in by_child:
            yield by_child[body]
            body = by_child[body].parent
    for j in joints:
        if j.type == "fixed":
            continue
        up = list(above(j.parent))
        passive_above = [u.name for u in up if u.type != "fixed" and u.name not in driven]
        if j.name in driven:
            if j.damping:
                raise jnodes[j.name].get("damping").error(
                    f"joint '{j.name}' has an actuator", "damping only on a passive (unactuated) joint; "
                    "an actuator's friction is in its own section")
            if passive_above:
                raise jnodes[j.name].error(f"joint '{j.name}' is actuated but hangs below the passive joint "
                                           f"'{passive_above[0]}'", "passive joints only at the end of the chain")
        elif carrier is not None and carrier not in {j.parent, *(u.parent for u in up)}:
            raise jnodes[j.name].error(
                f"joint '{j.name}' has no actuator and is not below the contact frame {{{contact.frame}}}",
                "an actuator on every joint between the base and {G}; unactuated (passive) joints only below "
                "{G}'s body")
    if carrier is not None:
        check_two_axis_hang(root, joints, bodies, jnodes, driven)
    touch = contact.touch_frame if contact is not None else None
    if touch is not None:
        body = next(f.body for f in frames if f.name == touch)
        if carrier not in {body, *(u.parent for u in above(body))}:
            raise root.get("contact").get("touch_frame").error(
                f"frame '{touch}' is on '{body}', not on {{{contact.frame}}}'s body '{carrier}' or below it",
                "a frame on the contact frame's body or on a passive subtree below it")
