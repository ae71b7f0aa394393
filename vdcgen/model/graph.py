"""The simple oriented graph of VDC (Definition 3, Fig. 1(c)).

Nodes are subsystems: the base, one open chain per moving joint (the joint with its actuator),
one object per rigid body, and the environment when a contact frame exists. Each VCP is a
directed edge from the subsystem that sees it as *driving* to the one that sees it as *driven*;
the force reference points from the base outwards.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..spec import BASE

ENVIRONMENT = "environment"


@dataclass(frozen=True)
class VCP:
    name: str
    frame: str               # frame name the VCP sits at
    driving_subsystem: str   # force is exerted from here ...
    driven_subsystem: str    # ... onto here


@dataclass
class SubsystemNode:
    name: str
    kind: str                                  # base | open_chain | object | environment
    driven: list[str] = field(default_factory=list)
    driving: list[str] = field(default_factory=list)


@dataclass
class Graph:
    subsystems: list[SubsystemNode]
    vcps: list[VCP]

    def node(self, name: str) -> SubsystemNode:
        return next(s for s in self.subsystems if s.name == name)

    def to_text(self) -> str:
        lines = []
        for s in self.subsystems:
            ins = ", ".join(s.driven) or "-"
            outs = ", ".join(s.driving) or "-"
            lines.append(f"  {s.name:<22} [{s.kind}]  driven: {ins:<18} driving: {outs}")
        lines.append("  edges (driving → driven):")
        for v in self.vcps:
            lines.append(f"    {v.driving_subsystem} --{v.name}--> {v.driven_subsystem}")
        return "\n".join(lines)

    def to_dot(self, title: str) -> str:
        shape = {"base": "box", "environment": "box", "open_chain": "ellipse", "object": "box"}
        style = {"base": "filled", "environment": "filled", "open_chain": "solid", "object": "rounded"}
        out = [f'digraph "{title}" {{', "  rankdir=LR;", '  node [fontname="Helvetica"];']
        for s in self.subsystems:
            out.append(f'  "{s.name}" [shape={shape[s.kind]}, style={style[s.kind]}, label="{s.name}\\n({s.kind})"];')
        for v in self.vcps:
            out.append(f'  "{v.driving_subsystem}" -> "{v.driven_subsystem}" [label="{v.name}"];')
        out.append("}")
        return "\n".join(out) + "\n"


def chain_name(joint: str) -> str:
    return f"chain_{joint}"


def build_graph(objects, joints, contact_object: str | None, contact_frame: str | None) -> Graph:
    nodes = [SubsystemNode(BASE, "base")]
    vcps: list[VCP] = []
    for jt in joints:
        nodes.append(SubsystemNode(chain_name(jt.name), "open_chain"))
    for o in objects:
        nodes.append(SubsystemNode(o.name, "object"))
    if contact_object is not None:
        nodes.append(SubsystemNode(ENVIRONMENT, "environment"))
    by_name = {n.name: n for n in nodes}

    def edge(name, frame, a, b):
        vcps.append(VCP(name, frame, a, b))
        by_name[a].driving.append(name)
        by_name[b].driven.append(name)

    for jt in joints:
        c = chain_name(jt.name)
        edge(f"T_{jt.name}", f"{jt.parent}:{jt.name}", jt.parent, c)   # on the parent side of the joint
        edge(f"B_{jt.name}", jt.child, c, jt.child)                    # the child object's frame
    if contact_object is not None:
        edge(contact_frame, contact_frame, contact_object, ENVIRONMENT)
    # tree order: base, then open chain and object alternating outward, then the environment
    tree = [BASE]
    for jt in joints:
        tree += [chain_name(jt.name), jt.child]
    tree.append(ENVIRONMENT)
    nodes.sort(key=lambda n: tree.index(n.name))
    return Graph(nodes, vcps)
