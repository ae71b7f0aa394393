"""A URDF's links and joints as read from its XML, with every number and reference checked.

Links carry their own mass, COM and inertia about the COM in link axes (URDF product sign
convention); joints their type, ends, origin, unit axis, limits, effort and mimic. The links and
joints must form one tree. Bad input raises `SpecError` naming the file, the element and line.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics.spatial import rpy_matrix
from ..errors import SpecError, shown
from ..guards import LITERAL_RULE, MAX_PARTS, literal_problem, magnitude_problem
from .elements import Element, parse_xml

MOVING = ("revolute", "continuous", "prismatic")
SUPPORTED = MOVING + ("fixed",)


@dataclass
class Link:
    name: str
    line: int
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))   # about COM, link axes


@dataclass
class Joint:
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple
    rpy: tuple
    axis: np.ndarray
    lower: float | None
    upper: float | None
    effort: float | None
    mimic: str | None
    line: int


def _where(el: Element, kind: str, name: str | None, sub: str | None = None) -> str:
    s = f"{kind}[{name}]" if name else kind
    return s + (f".{sub}" if sub else "")


def _floats(file, el: Element, attr: str, n: int, where: str, default=None):
    raw = el.attrib.get(attr)
    if raw is None:
        if default is None:
            raise SpecError(file, where, f"missing attribute '{attr}'", f"{n} number(s)", el.line)
        return tuple(default)
    parts = raw.split()
    if len(parts) > n:
        raise SpecError(file, where, f"'{attr}' has {len(parts)} entries", f"exactly {n} number(s)", el.line)
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise SpecError(file, where, f"{attr}={shown(raw)} is not a list of numbers", f"{n} number(s)",
                        el.line) from None
    if len(vals) != n:
        raise SpecError(file, where, f"{attr}={shown(raw)} has {len(vals)} number(s)", f"exactly {n}", el.line)
    for p, v in zip(parts, vals):
        problem = literal_problem(p, v) or (magnitude_problem(v) if math.isfinite(v) else None)
        if problem:
            raise SpecError(file, where, f"{attr}: {problem}", LITERAL_RULE, el.line)
    if not all(math.isfinite(v) for v in vals):
        raise SpecError(file, where, f"{attr}={shown(raw)} is not finite", "finite numbers", el.line)
    return vals


def _origin(file, el: Element | None, where: str):
    if el is None:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    return (_floats(file, el, "xyz", 3, where + ".origin", (0.0, 0.0, 0.0)),
            _floats(file, el, "rpy", 3, where + ".origin", (0.0, 0.0, 0.0)))


def _read_link(file, el: Element) -> Link:
    name = el.attrib.get("name")
    if not name:
        raise SpecError(file, "link", "a <link> has no name", "<link name=\"...\">", el.line)
    link = Link(name, el.line)
    inertial = el.find("inertial")
    if inertial is None:
        return link
    where = _where(el, "link", name, "inertial")
    mel = inertial.find("mass")
    if mel is None:
        raise SpecError(file, where, "<inertial> has no <mass>", "<mass value=\"...\"/> in kg", inertial.line)
    (mass,) = _floats(file, mel, "value", 1, where + ".mass")
    if mass < 0:
        raise SpecError(file, where + ".mass", f"negative mass {mass:g}", "a mass >= 0 in kg", mel.line)
    xyz, rpy = _origin(file, inertial.find("origin"), where)
    iel = inertial.find("inertia")
    if iel is None:
        if mass > 0:
            raise SpecError(file, where, "<inertial> has a mass but no <inertia>",
                            "<inertia ixx=... iyy=... izz=... ixy=... ixz=... iyz=.../>", inertial.line)
        I = np.zeros((3, 3))
    else:
        v = {k: _floats(file, iel, k, 1, where + ".inertia")[0]      # urdfdom requires all six
             for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        for k in ("ixx", "iyy", "izz"):
            if v[k] < 0:
                raise SpecError(file, where + ".inertia", f"negative {k} = {v[k]:g}", "moments of inertia >= 0",
                                iel.line)
        I = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                      [v["ixz"], v["iyz"], v["izz"]]])
    R = rpy_matrix(rpy)
    link.mass, link.com, link.inertia = mass, np.array(xyz, dtype=float), R @ I @ R.T
    return link


def _read_joint(file, el: Element, links: dict) -> Joint:
    name = el.attrib.get("name")
    if not name:
        raise SpecError(file, "joint", "a <joint> has no name", "<joint name=\"...\" type=\"...\">", el.line)
    where = _where(el, "joint", name)
    jtype = el.attrib.get("type")
    if jtype not in SUPPORTED:
        raise SpecError(file, where + ".type", f"joint type '{jtype}' is not supported" if jtype
                        else "missing attribute 'type'", "one of: " + ", ".join(SUPPORTED), el.line)
    ends = {key: _end(file, el, where, key, links) for key in ("parent", "child")}
    if ends["parent"] == ends["child"]:
        raise SpecError(file, where + ".child", f"joint connects link '{ends['child']}' to itself",
                        "a parent and a different child link", el.line)
    xyz, rpy = _origin(file, el.find("origin"), where)
    axis = np.array([1.0, 0.0, 0.0])          # the URDF default axis is x
    ael = el.find("axis")
    if ael is not None:
        axis = np.array(_floats(file, ael, "xyz", 3, where + ".axis", (1.0, 0.0, 0.0)))
    if jtype in MOVING:
        norm = float(np.linalg.norm(axis))
        if norm < 1e-9:
            raise SpecError(file, where + ".axis", "is the zero vector", "a non-zero joint axis",
                            (ael or el).line)
        axis = axis / norm
    lower, upper, effort = _limits(file, el, where, jtype)
    mimic = el.find("mimic")
    return Joint(name, jtype, ends["parent"], ends["child"], xyz, rpy, axis, lower, upper, effort,
                  mimic.attrib.get("joint") if mimic is not None else None, el.line)


def _end(file, el: Element, where: str, key: str, links: dict) -> str:
    """The link named by the joint's <parent> or <child>."""
    e = el.find(key)
    if e is None or not e.attrib.get("link"):
        raise SpecError(file, f"{where}.{key}", f"missing <{key} link=\"...\"/>", "the name of a <link>",
                        (e or el).line)
    lname = e.attrib["link"]
    if lname not in links:
        close = difflib.get_close_matches(lname, list(links), n=1, cutoff=0.6)
        raise SpecError(file, f"{where}.{key}", f"unknown link '{lname}'", "the name of a <link> in this file",
                        e.line, f"did you mean '{close[0]}'?" if close else None)
    return lname


def _limits(file, el: Element, where: str, jtype: str):
    """(lower, upper, effort) of a moving joint: None where the URDF gives none (continuous
    joints have no position limits; an effort of 0 means none)."""
    lower = upper = effort = None
    lel = el.find("limit")
    if lel is None and jtype in ("revolute", "prismatic"):
        raise SpecError(file, where, f"a {jtype} joint without <limit>",
                        "<limit lower=... upper=... effort=... velocity=.../> (or type 'continuous')", el.line)
    if lel is not None and jtype in MOVING:
        lw = _floats(file, lel, "lower", 1, where + ".limit", (0.0,))[0]
        up = _floats(file, lel, "upper", 1, where + ".limit", (0.0,))[0]
        ef = _floats(file, lel, "effort", 1, where + ".limit")[0]          # urdfdom requires both
        _floats(file, lel, "velocity", 1, where + ".limit")
        if jtype != "continuous" and lw < up:
            lower, upper = lw, up
        if ef > 0:
            effort = ef
    return lower, upper, effort


@dataclass
class Robot:
    element: Element              # <robot>
    links: dict[str, Link]        # in document order
    joints: list[Joint]           # in document order
    root: str                     # the one link that is no joint's child


def read_urdf(text: str, file: str) -> Robot:
    """The links and joints of a URDF text, checked; they form one tree."""
    robot = parse_xml(text, file)
    for tag in ("link", "joint"):
        els = robot.findall(tag)
        if len(els) > MAX_PARTS:
            raise SpecError(file, "<robot>", f"has {len(els)} <{tag}> elements", f"at most {MAX_PARTS}",
                            els[MAX_PARTS].line)
    links: dict[str, Link] = {}
    for el in robot.findall("link"):
        link = _read_link(file, el)
        if link.name in links:
            raise SpecError(file, f"link[{link.name}]", f"duplicate link name '{link.name}'", "unique link names",
                            el.line, f"first defined at line {links[link.name].line}")
        links[link.name] = link
    if not links:
        raise SpecError(file, "<robot>", "has no <link>", "at least one <link>", robot.line)
    joints, parent_of = _read_joints(file, robot, links)
    _check_loops(file, joints, parent_of)
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        others = ", ".join(f"'{r}' (line {links[r].line})" for r in roots[1:4])
        raise SpecError(file, f"link[{roots[1]}]",
                        f"{len(roots)} links have no parent joint: '{roots[0]}' and {others}",
                        "exactly one root link, every other link the child of one joint", links[roots[1]].line)
    return Robot(robot, links, joints, roots[0])


def _read_joints(file, robot: Element, links: dict[str, Link]) -> tuple[list[Joint], dict[str, Joint]]:
    """The joints, uniquely named, each link the child of at most one; and each child's joint."""
    joints: list[Joint] = []
    names: dict[str, Joint] = {}
    parent_of: dict[str, Joint] = {}
    for el in robot.findall("joint"):
        j = _read_joint(file, el, links)
        if j.name in names:
            raise SpecError(file, f"joint[{j.name}]", f"duplicate joint name '{j.name}'", "unique joint names",
                            el.line, f"first defined at line {names[j.name].line}")
        if j.child in parent_of:
            raise SpecError(file, f"joint[{j.name}].child",
                            f"link '{j.child}' already has parent joint '{parent_of[j.child].name}'",
                            "each link the child of at most one joint (a tree; closed loops are not supported)",
                            j.line)
        names[j.name] = j
        parent_of[j.child] = j
        joints.append(j)
    return joints, parent_of


def _check_loops(file, joints: list[Joint], parent_of: dict[str, Joint]) -> None:
    """Walking up from any link must end at a link that is no joint's child."""
    for j in joints:
        seen, link = [j.child], j.parent
        while link in parent_of:
            if link in seen:
                cycle = seen[seen.index(link):] + [link]
                raise SpecError(file, f"joint[{j.name}]", "joints form a loop: " + " -> ".join(reversed(cycle)),
                                "a tree of links with one root", j.line)
            seen.append(link)
            link = parent_of[link].parent
