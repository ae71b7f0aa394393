"""The import plan: what a URDF becomes in a spec, decided from the links and joints as read,
without XML or YAML. Pure: `plan_import(robot, file, ...)` → `ImportPlan`, or a SpecError.

* The URDF root link is `base`. Links welded to it (through fixed joints) become frames on
  `base`: they never move, so their mass has no effect on the dynamics.
* Every other link is a body; a moving joint (`continuous` → `revolute` without limits) or a
  fixed joint joins it to its parent body, and every moving joint gets an `ideal` actuator with
  the URDF effort limit.
* A link on a fixed joint whose own mass properties vdcgen would reject (mass 0, or an inertia
  for which `vdcgen.dynamics.inertia.inertia_problem` has an objection) is merged into the
  nearest body it is welded to (`moved` and `combine`: the parallel-axis theorem) and becomes
  a frame there. A moving link whose own inertia is rejected takes its whole welded subtree.
  Dynamically this is exact: it is what Pinocchio does with every fixed joint.
* URDF names become unique C identifiers; bodies and frames share one namespace.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..dynamics.inertia import combine, inertia_problem, moved
from ..dynamics.spatial import rpy_matrix
from ..errors import SpecError
from ..guards import MAX_NAME_CHARS, NAME_RULE, name_problem
from ..spec.schema import Spec, default
from .read import MOVING, Joint, Link, Robot

BASE = "base"
_RESERVED = {"base", "environment"}


# ------------------------------------------------------------------ the plan
@dataclass(frozen=True)
class PlannedBody:
    name: str
    link: str                    # the URDF link (others may be merged into it)
    mass: float
    com: tuple                   # in the link frame
    inertia: tuple               # 3x3 about the COM, link axes, symmetric


@dataclass(frozen=True)
class PlannedJoint:
    name: str
    type: str                    # revolute | prismatic | fixed
    parent: str                  # a planned body or base
    child: str
    xyz: tuple
    rpy: tuple
    axis: tuple | None           # None for fixed joints
    lower: float | None
    upper: float | None
    effort: float | None
    urdf: str                    # the URDF joint


@dataclass(frozen=True)
class PlannedFrame:
    name: str
    body: str                    # a planned body or base
    xyz: tuple
    rpy: tuple
    link: str                    # the URDF link it stands for


@dataclass(frozen=True)
class Merge:
    link: str                    # a URDF link with mass ...
    body: str                    # ... merged into this planned body
    mass: float


@dataclass(frozen=True)
class PlannedActuator:
    name: str
    joint: str
    effort: float | None


@dataclass(frozen=True)
class ImportPlan:
    name: str
    sample_time: float
    bodies: tuple[PlannedBody, ...]
    joints: tuple[PlannedJoint, ...]
    actuators: tuple[PlannedActuator, ...]
    frames: tuple[PlannedFrame, ...]
    merges: tuple[Merge, ...]
    notes: tuple[str, ...]       # what was merged, ignored or renamed

    @property
    def joint_names(self) -> dict[str, str]:
        """URDF joint name → spec joint name, moving joints in spec order."""
        return {j.urdf: j.name for j in self.joints if j.type != "fixed"}

    def spec_data(self) -> dict:
        """The spec as plain data, for vdcgen.spec.writer."""
        data = {"name": self.name, "gravity": list(default(Spec, "gravity")), "sample_time": self.sample_time,
                "bodies": [{"name": b.name, "mass": b.mass, "com": list(b.com), "inertia": _inertia_keys(b.inertia)}
                           for b in self.bodies],
                "joints": [_joint_data(j) for j in self.joints],
                "actuators": [{"name": a.name, "joint": a.joint, "type": "ideal",
                               **({"effort_limit": a.effort} if a.effort is not None else {})}
                              for a in self.actuators]}
        if self.frames:
            data["frames"] = [{"name": f.name, "body": f.body, "origin": {"xyz": list(f.xyz), "rpy": list(f.rpy)}}
                              for f in self.frames]
        return data


def _inertia_keys(I) -> dict:
    return {"ixx": I[0][0], "iyy": I[1][1], "izz": I[2][2], "ixy": I[0][1], "ixz": I[0][2], "iyz": I[1][2]}


def _joint_data(j: PlannedJoint) -> dict:
    d = {"name": j.name, "type": j.type, "parent": j.parent, "child": j.child,
         "origin": {"xyz": list(j.xyz), "rpy": list(j.rpy)}}
    if j.axis is not None:
        d["axis"] = list(j.axis)
    if j.lower is not None:
        d["limits"] = {"lower": j.lower, "upper": j.upper}
    return d


# ------------------------------------------------------------------ names and poses
class Names:
    """URDF names → unique C identifiers (bodies and frames share one namespace)."""

    def __init__(self):
        self.used: dict[str, set] = {"link": set(_RESERVED), "joint": set(), "actuator": set()}
        self.map: dict[tuple, str] = {}

    def get(self, kind: str, urdf_name: str) -> str:
        key = (kind, urdf_name)
        if key in self.map:
            return self.map[key]
        s = re.sub(r"[^A-Za-z0-9_]", "_", urdf_name)
        if not s or not (s[0].isalpha() or s[0] == "_"):
            s = ("link_" if kind == "link" else "j_") + s
        if s in _RESERVED:
            s = "urdf_" + s
        base, k = s[:MAX_NAME_CHARS], 2
        s = base
        while s in self.used[kind]:
            suffix = f"_{k}"
            s, k = base[:MAX_NAME_CHARS - len(suffix)] + suffix, k + 1
        self.used[kind].add(s)
        self.map[key] = s
        return s

    def renamed(self) -> list[str]:
        """Notes on every link and joint whose name had to change."""
        return [f"{kind} '{old}' is named '{new}' (C identifier, unique)"
                for (kind, old), new in self.map.items() if old != new and kind != "actuator"]


def _pose(xyz, rpy) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(rpy)
    T[:3, 3] = xyz
    return T


def _origin_of(T) -> tuple[tuple, tuple]:
    import pinocchio as pin
    return tuple(float(v) for v in T[:3, 3]), tuple(float(v) for v in pin.rpy.matrixToRpy(T[:3, :3]))


def spec_name(robot: Robot, file: str, name: str | None) -> str:
    """The spec name: `name`, else the robot's, else the file's, made a C identifier."""
    if name is not None and name_problem(name):
        raise SpecError(file, "--name", name_problem(name), NAME_RULE)
    s = name or robot.element.attrib.get("name") or Path(file).stem
    s = re.sub(r"[^A-Za-z0-9_]", "_", s)
    if not s or not (s[0].isalpha() or s[0] == "_"):
        s = "robot_" + s
    return s[:MAX_NAME_CHARS]


def _valid(mass: float, I) -> bool:
    """What vdcgen's spec parser accepts as a body (docs/spec.md: bodies)."""
    return mass > 0 and inertia_problem(I) is None


# ------------------------------------------------------------------ planning
@dataclass
class _Planner:
    """The walk over the URDF tree, depth first, children in document order."""
    robot: Robot
    names: Names = field(default_factory=Names)
    notes: list = field(default_factory=list)
    # anchor[link] = (planned body or BASE, 4x4 pose of the link frame in the anchor's frame)
    anchor: dict = field(default_factory=dict)
    parts: dict = field(default_factory=dict)        # body → [(m, c, I)] in the body frame
    body_link: dict = field(default_factory=dict)    # body → its URDF link
    body_joint: dict = field(default_factory=dict)   # body → the moving URDF joint that moves it
    joints: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    merges: list = field(default_factory=list)
    absorb: set = field(default_factory=set)         # moving links that take their welded subtree

    def walk(self) -> None:
        r = self.robot
        self.anchor[r.root] = (BASE, np.eye(4))
        if r.links[r.root].mass > 0:
            self.notes.append(f"root link '{r.root}' is the fixed base: its mass {r.links[r.root].mass:g} kg "
                              "has no effect")
        children: dict[str, list[Joint]] = {}
        for j in r.joints:
            children.setdefault(j.parent, []).append(j)
        stack = list(reversed(children.get(r.root, [])))
        while stack:
            j = stack.pop()
            (self.moving if j.type in MOVING else self.fixed)(j, r.links[j.child])
            stack.extend(reversed(children.get(j.child, [])))

    def _joint(self, j: Joint, jtype: str, child: str, T, p_pose, moving: bool) -> None:
        p_anchor = self.anchor[j.parent][0]
        xyz, rpy = (j.xyz, j.rpy) if np.allclose(p_pose, np.eye(4), atol=0, rtol=0) else _origin_of(T)
        self.joints.append(PlannedJoint(
            self.names.get("joint", j.name), jtype, p_anchor, child, tuple(xyz), tuple(rpy),
            tuple(float(a) for a in j.axis) if moving else None,
            j.lower if moving else None, j.upper if moving else None, j.effort if moving else None, j.name))

    def _body(self, link: Link, bname: str, own: bool) -> None:
        self.anchor[link.name] = (bname, np.eye(4))
        self.parts[bname] = [(link.mass, link.com, link.inertia)] if own else []
        self.body_link[bname] = link

    def moving(self, j: Joint, link: Link) -> None:
        p_pose = self.anchor[j.parent][1]
        bname = self.names.get("link", link.name)
        self._joint(j, "prismatic" if j.type == "prismatic" else "revolute", bname,
                    p_pose @ _pose(j.xyz, j.rpy), p_pose, moving=True)
        if j.type == "continuous":
            self.notes.append(f"joint '{j.name}' is continuous: imported as revolute without limits")
        if j.mimic:
            self.notes.append(f"joint '{j.name}' mimics '{j.mimic}': imported as an independent joint")
        self._body(link, bname, own=link.mass > 0)
        self.body_joint[bname] = j
        if not _valid(link.mass, link.inertia):
            self.absorb.add(bname)

    def fixed(self, j: Joint, link: Link) -> None:
        p_anchor, p_pose = self.anchor[j.parent]
        T = p_pose @ _pose(j.xyz, j.rpy)
        if p_anchor == BASE:
            self.anchor[link.name] = (BASE, T)
            self.frames.append((self.names.get("link", link.name), BASE, T, link.name))
            if link.mass > 0:
                self.notes.append(f"link '{link.name}' is welded to the base: its mass {link.mass:g} kg "
                                  "has no effect")
        elif p_anchor not in self.absorb and _valid(link.mass, link.inertia):
            bname = self.names.get("link", link.name)
            self._joint(j, "fixed", bname, T, p_pose, moving=False)
            self._body(link, bname, own=True)
        else:                                          # merged into the anchor body, a frame there
            self.anchor[link.name] = (p_anchor, T)
            self.frames.append((self.names.get("link", link.name), p_anchor, T, link.name))
            if link.mass > 0:
                self.parts[p_anchor].append(moved((link.mass, link.com, link.inertia), T[:3, :3], T[:3, 3]))
                self.merges.append(Merge(link.name, p_anchor, link.mass))
                self.notes.append(f"link '{link.name}' ({link.mass:g} kg) is merged into body '{p_anchor}' "
                                  "and kept as a frame")

    def bodies(self, file: str) -> list[PlannedBody]:
        """Each body's mass properties with the links merged into it; SpecError if vdcgen would
        reject them even so."""
        out = []
        for b, parts in self.parts.items():
            m, c, I = combine(parts) if len(parts) != 1 else parts[0]
            link = self.body_link[b]
            if not _valid(m, I):
                eig = np.linalg.eigvalsh(0.5 * (I + I.T)) if m > 0 else np.zeros(3)
                j = self.body_joint.get(b)
                what = (f"mass {m:g} kg" if m <= 0 else
                        f"an inertia vdcgen rejects (principal moments {', '.join(f'{e:.3g}' for e in eig)})")
                raise SpecError(file, f"link[{link.name}].inertial",
                                f"link '{link.name}'" + (f", moved by joint '{j.name}'," if j else "") +
                                f" has {what}, even with the links welded to it",
                                "a mass > 0 and a positive-definite inertia about the COM that satisfies "
                                "I1 + I2 >= I3 on every moving link", link.line,
                                "give the link an <inertial>, or weld a link with mass to it")
            S = 0.5 * (I + I.T)
            out.append(PlannedBody(b, link.name, float(m), tuple(float(v) for v in c),
                                   tuple(tuple(float(v) for v in row) for row in S)))
        return out


def plan_import(robot: Robot, file: str, name: str | None = None, sample_time: float = 1e-3) -> ImportPlan:
    """What the URDF becomes in a spec (see the module docstring); SpecError on what cannot be."""
    sname = spec_name(robot, file, name)
    p = _Planner(robot)
    p.walk()
    if not any(j.type != "fixed" for j in p.joints):
        raise SpecError(file, "<robot>", "has no moving joint (revolute, continuous or prismatic)",
                        "a robot with at least one moving joint", robot.element.line)
    bodies = p.bodies(file)
    actuators = [PlannedActuator(p.names.get("actuator", j.name + "_actuator"), j.name, j.effort)
                 for j in p.joints if j.type != "fixed"]
    frames = [PlannedFrame(fname, body, *_origin_of(T), link) for fname, body, T, link in p.frames]
    return ImportPlan(sname, float(sample_time), tuple(bodies), tuple(p.joints), tuple(actuators),
                      tuple(frames), tuple(p.merges), tuple(p.notes + p.names.renamed()))
