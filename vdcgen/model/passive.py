"""Passive joints: unactuated joints distal to the contact frame {G} (a swinging grapple, a free
rotator). The plant simulates them (with the joint's `damping`); the controller does not: it
sees the load they put on {G}'s body, the passive subtree's mass as a point mass at the first
passive joint's pivot (the force a freely hanging pendulum puts on its pivot at rest: its weight,
and no moment).

`controlled_spec(spec)` is the spec the controller is derived from: every passive subtree
replaced by one body `<joint>_load`, welded by a fixed joint at that joint's origin, with the
subtree's mass; the frames on the removed bodies are dropped (they are the plant's). Its name and
source stay the spec's: it is the same machine, seen from the controller.
"""
from __future__ import annotations

from dataclasses import replace

from ..spec.schema import Body, Inertia, Joint, Spec

LOAD_INERTIA = 1e-6     # m²: the lumped load's inertia per kg about its point (a point mass, kept definite)


def passive_joints(spec: Spec) -> list[Joint]:
    """The moving joints without an actuator, in spec order."""
    return [j for j in spec.joints if j.type != "fixed" and spec.actuator_of(j.name) is None]


def subtree(spec: Spec, body: str) -> list[str]:
    """`body` and every body below it, in spec order."""
    out = [body]
    for j in spec.joints:            # parent before child
        if j.parent in out:
            out.append(j.child)
    return out


def passive_roots(spec: Spec) -> list[Joint]:
    """The passive joints no other passive joint is above: each one's subtree is lumped."""
    passive = passive_joints(spec)
    below = {b for j in passive for b in subtree(spec, j.child)}
    return [j for j in passive if j.parent not in below]


def controlled_spec(spec: Spec) -> Spec:
    """The spec without its passive subtrees, each lumped at its pivot (module docstring)."""
    roots = passive_roots(spec)
    if not roots:
        return spec
    removed: set[str] = set()
    bodies = list(spec.bodies)
    joints = [j for j in spec.joints]
    for r in roots:
        names = subtree(spec, r.child)
        removed.update(names)
        mass = sum(spec.body(b).mass for b in names)
        i = LOAD_INERTIA * mass
        load = Body(f"{r.name}_load", mass, inertia=Inertia(i, i, i))
        bodies.append(load)
        joints[joints.index(r)] = Joint(f"{r.name}_pivot", "fixed", r.parent, load.name, r.origin)
    bodies = [b for b in bodies if b.name not in removed]
    joints = [j for j in joints if j.child not in removed]
    loads: dict[str, list[str]] = {}                              # each load joins its pivot's subsystem
    for r in roots:
        loads.setdefault(r.parent, []).append(f"{r.name}_load")
    subsystems = tuple(s for s in (replace(s, bodies=tuple(b for b in s.bodies if b not in removed)
                                           + tuple(x for b in s.bodies for x in loads.get(b, ())))
                                   for s in spec.subsystems) if s.bodies)
    frames = tuple(f for f in spec.frames if f.body not in removed)
    return replace(spec, bodies=tuple(bodies), joints=tuple(joints), subsystems=subsystems, frames=frames)
