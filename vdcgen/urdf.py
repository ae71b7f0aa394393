"""`vdcgen import-urdf`: a URDF robot description → a vdcgen spec skeleton (YAML text).

What is read, and how (docs/urdf.md has the full rules):

* The file is parsed twice. Pinocchio's URDF parser (`pinocchio.buildModelFromXML`, no meshes)
  is the reference: the URDF must be one that Pinocchio accepts, and after writing the spec the
  importer checks that the spec's inverse dynamics (the VDC recursion, `Model.inverse_dynamics`)
  equal `pinocchio.rnea` on Pinocchio's own model of the URDF at random states. The raw link
  inertias and the fixed joints, which Pinocchio folds into frames and merged inertias, are read
  from the XML itself (`xml.parsers.expat`, which also gives the line of every element for
  error messages). That read enforces the input limits of vdcgen.guards before Pinocchio sees
  the file: size, no DOCTYPE (so no entities: no billion laughs, no external files), element
  depth and count, number literals and magnitudes, and at most MAX_PARTS links and joints.
* Links become bodies (mass, COM, inertia about the COM in link axes, URDF product sign
  convention); joints become joints (`continuous` → `revolute` without limits); every moving
  joint gets an `ideal` actuator with the URDF effort limit.
* The URDF root link is `base`. Links welded to it (through fixed joints) become frames on
  `base`: they never move, so their mass has no effect on the dynamics.
* A link on a fixed joint whose own inertia vdcgen would reject (mass 0, a zero or singular
  tensor, a broken triangle inequality) is merged into the nearest body it is welded to
  (parallel-axis theorem) and becomes a frame there. A moving link whose own inertia is
  rejected takes its whole welded subtree. Dynamically this is exact: it is what Pinocchio does
  with every fixed joint.
* Bad input raises `SpecError` (exit 2 in the CLI) naming the URDF file, the element and line.
"""
from __future__ import annotations

import math
import re
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .dynamics.inertia import combine, inertia_problem, moved
from .errors import InternalError, SpecError, clip, shown
from .guards import (LITERAL_RULE, MAX_DEPTH, MAX_FILE_BYTES, MAX_NAME_CHARS, MAX_NODES, MAX_PARTS,
                     NAME_RULE, depth_problem, literal_problem, magnitude_problem, name_problem, read_text,
                     size_problem)

BASE = "base"
_RESERVED = {"base", "environment"}
_YAML_WORDS = {"y", "n", "yes", "no", "on", "off", "true", "false", "null", "~"}
MOVING = ("revolute", "continuous", "prismatic")
SUPPORTED = MOVING + ("fixed",)


# ------------------------------------------------------------------ XML with line numbers
@dataclass
class _El:
    tag: str
    attrib: dict
    line: int
    children: list = field(default_factory=list)

    def find(self, tag):
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag):
        return [c for c in self.children if c.tag == tag]


def _parse_xml(text: str, file: str) -> _El:
    """The element tree of a URDF, within the limits of vdcgen.guards; no DTD, so no entities."""
    if len(text) > MAX_FILE_BYTES:
        raise SpecError(file, "<file>", f"has {len(text)} characters", f"a URDF of at most {MAX_FILE_BYTES} bytes")
    parser = xml.parsers.expat.ParserCreate()
    parser.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[_El] = []
    root: list[_El] = []
    count = [0]

    def start(tag, attrib):
        el = _El(tag, dict(attrib), parser.CurrentLineNumber)
        count[0] += 1
        path = "/".join(clip(e.tag, 40) for e in stack + [el])
        problem = depth_problem(len(stack) + 1) or size_problem(count[0], "elements")
        if problem:
            raise SpecError(file, f"<{path}>", problem, f"at most {MAX_DEPTH} levels and {MAX_NODES} elements",
                            el.line)
        if stack:
            stack[-1].children.append(el)
        else:
            root.append(el)
        stack.append(el)

    def end(tag):
        stack.pop()

    def doctype(*args):
        raise SpecError(file, "<document>", "has a DOCTYPE declaration (no DTDs or entities)",
                        "a plain URDF XML file", parser.CurrentLineNumber)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = doctype          # (only inside a DOCTYPE; never reached)
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as err:
        raise SpecError(file, "<document>", f"is not well-formed XML ({xml.parsers.expat.ErrorString(err.code)}, "
                        f"column {err.offset + 1})", "a URDF file: XML with a <robot> root element",
                        err.lineno) from None
    if not root:
        raise SpecError(file, "<document>", "has no XML element", "a <robot> root element", 1)
    if root[0].tag != "robot":
        raise SpecError(file, f"<{clip(root[0].tag, 40)}>", f"the root element is <{clip(root[0].tag, 40)}>",
                        "a URDF file whose root element is <robot>", root[0].line)
    return root[0]


# ------------------------------------------------------------------ URDF structure
@dataclass
class _Link:
    name: str
    line: int
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))   # about COM, link axes


@dataclass
class _Joint:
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


def _where(el: _El, kind: str, name: str | None, sub: str | None = None) -> str:
    s = f"{kind}[{name}]" if name else kind
    return s + (f".{sub}" if sub else "")


def _floats(file, el: _El, attr: str, n: int, where: str, default=None):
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


def _origin(file, el: _El | None, where: str):
    if el is None:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    return (_floats(file, el, "xyz", 3, where + ".origin", (0.0, 0.0, 0.0)),
            _floats(file, el, "rpy", 3, where + ".origin", (0.0, 0.0, 0.0)))


def _rpy_matrix(rpy) -> np.ndarray:
    from .dynamics.spatial import rpy_matrix
    return rpy_matrix(rpy)


def _read_link(file, el: _El) -> _Link:
    name = el.attrib.get("name")
    if not name:
        raise SpecError(file, "link", "a <link> has no name", "<link name=\"...\">", el.line)
    link = _Link(name, el.line)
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
    R = _rpy_matrix(rpy)
    link.mass, link.com, link.inertia = mass, np.array(xyz, dtype=float), R @ I @ R.T
    return link


def _read_joint(file, el: _El, links: dict) -> _Joint:
    name = el.attrib.get("name")
    if not name:
        raise SpecError(file, "joint", "a <joint> has no name", "<joint name=\"...\" type=\"...\">", el.line)
    where = _where(el, "joint", name)
    jtype = el.attrib.get("type")
    if jtype not in SUPPORTED:
        raise SpecError(file, where + ".type", f"joint type '{jtype}' is not supported" if jtype
                        else "missing attribute 'type'", "one of: " + ", ".join(SUPPORTED), el.line)
    ends = {}
    for key in ("parent", "child"):
        e = el.find(key)
        if e is None or not e.attrib.get("link"):
            raise SpecError(file, f"{where}.{key}", f"missing <{key} link=\"...\"/>", "the name of a <link>",
                            (e or el).line)
        lname = e.attrib["link"]
        if lname not in links:
            import difflib
            close = difflib.get_close_matches(lname, list(links), n=1, cutoff=0.6)
            raise SpecError(file, f"{where}.{key}", f"unknown link '{lname}'", "the name of a <link> in this file",
                            e.line, f"did you mean '{close[0]}'?" if close else None)
        ends[key] = lname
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
    mimic = el.find("mimic")
    return _Joint(name, jtype, ends["parent"], ends["child"], xyz, rpy, axis, lower, upper, effort,
                  mimic.attrib.get("joint") if mimic is not None else None, el.line)


def _read_urdf(text: str, file: str):
    robot = _parse_xml(text, file)
    for tag in ("link", "joint"):
        els = robot.findall(tag)
        if len(els) > MAX_PARTS:
            raise SpecError(file, "<robot>", f"has {len(els)} <{tag}> elements", f"at most {MAX_PARTS}",
                            els[MAX_PARTS].line)
    links: dict[str, _Link] = {}
    for el in robot.findall("link"):
        link = _read_link(file, el)
        if link.name in links:
            raise SpecError(file, f"link[{link.name}]", f"duplicate link name '{link.name}'", "unique link names",
                            el.line, f"first defined at line {links[link.name].line}")
        links[link.name] = link
    if not links:
        raise SpecError(file, "<robot>", "has no <link>", "at least one <link>", robot.line)
    joints: list[_Joint] = []
    names: dict[str, _Joint] = {}
    parent_of: dict[str, _Joint] = {}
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
    # loops: walking up from any link must end at a link that is no joint's child
    for j in joints:
        seen, link = [j.child], j.parent
        while link in parent_of:
            if link in seen:
                cycle = seen[seen.index(link):] + [link]
                raise SpecError(file, f"joint[{j.name}]", "joints form a loop: " + " -> ".join(reversed(cycle)),
                                "a tree of links with one root", j.line)
            seen.append(link)
            link = parent_of[link].parent
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        others = ", ".join(f"'{r}' (line {links[r].line})" for r in roots[1:4])
        raise SpecError(file, f"link[{roots[1]}]",
                        f"{len(roots)} links have no parent joint: '{roots[0]}' and {others}",
                        "exactly one root link, every other link the child of one joint", links[roots[1]].line)
    return robot, links, joints, roots[0]


# ------------------------------------------------------------------ inertia bookkeeping
def _valid_inertia(mass: float, I: np.ndarray) -> bool:
    """What vdcgen's spec parser accepts as a body (docs/spec.md: bodies)."""
    return mass > 0 and inertia_problem(I) is None


def _pose(xyz, rpy):
    T = np.eye(4)
    T[:3, :3] = _rpy_matrix(rpy)
    T[:3, 3] = xyz
    return T


def _origin_of(T):
    import pinocchio as pin
    return tuple(float(v) for v in T[:3, 3]), tuple(float(v) for v in pin.rpy.matrixToRpy(T[:3, :3]))


# ------------------------------------------------------------------ names and YAML
class _Names:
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


def _name(s: str) -> str:
    return f'"{s}"' if s.lower() in _YAML_WORDS else s


def _num(x: float) -> str:
    x = float(x)
    if x == 0:
        return "0.0"
    s = repr(x)
    if "e" in s:
        mant, exp = s.split("e")
        if "." not in mant:
            mant += ".0"
        s = f"{mant}e{exp}"
    elif "." not in s:
        s += ".0"
    return s


def _vec(v) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


# ------------------------------------------------------------------ the import
@dataclass(frozen=True)
class ImportResult:
    yaml: str                    # the spec text
    name: str                    # spec name
    joint_names: dict            # URDF joint name → spec joint name (moving joints, spec order)
    n_dof: int
    notes: tuple                 # what was merged, ignored or renamed
    check_error: float | None    # max relative error of ID vs pinocchio.rnea (None: not checked)


def pinocchio_model(text: str, file: str):
    """Pinocchio's own model of the URDF (the reference), without meshes.

    urdfdom prints its complaints to the C stderr; they are captured and the first one becomes
    the message of the SpecError.
    """
    import os
    import tempfile

    import pinocchio as pin
    with tempfile.TemporaryFile() as cap:
        try:
            saved = os.dup(2)
        except OSError:
            saved = None
        if saved is not None:
            os.dup2(cap.fileno(), 2)
        try:
            return pin.buildModelFromXML(text)
        except Exception as exc:   # pinocchio raises ValueError / RuntimeError with its parser's text
            err = exc
        finally:
            if saved is not None:
                os.dup2(saved, 2)
                os.close(saved)
        cap.seek(0)
        lines = [ln.strip() for ln in cap.read().decode(errors="replace").splitlines()]
    said = [ln[len("Error:"):].strip() for ln in lines if ln.startswith("Error:")]
    msg = said[0] if said else (str(err).strip().splitlines() or [type(err).__name__])[0]
    raise SpecError(file, "<document>", f"Pinocchio's URDF parser rejected it: {msg}",
                    "a URDF that pinocchio.buildModelFromXML accepts") from None


def import_urdf(text: str, file: str = "<urdf>", name: str | None = None, sample_time: float = 1e-3,
                check: bool = True, n_check: int = 20) -> ImportResult:
    """URDF text → spec YAML text; see the module docstring. Raises SpecError on bad input."""
    robot, links, joints, root = _read_urdf(text, file)
    pm = pinocchio_model(text, file)
    names = _Names()
    notes: list[str] = []
    children: dict[str, list[_Joint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)

    if name is not None and name_problem(name):
        raise SpecError(file, "--name", name_problem(name), NAME_RULE)
    spec_name = name or robot.attrib.get("name") or Path(file).stem
    spec_name = re.sub(r"[^A-Za-z0-9_]", "_", spec_name)
    if not spec_name or not (spec_name[0].isalpha() or spec_name[0] == "_"):
        spec_name = "robot_" + spec_name
    spec_name = spec_name[:MAX_NAME_CHARS]

    # anchor[link] = (emitted body name or BASE, 4x4 pose of the link frame in the anchor's frame)
    anchor: dict[str, tuple[str, np.ndarray]] = {root: (BASE, np.eye(4))}
    bodies: dict[str, list] = {}                  # body → [(m, com, I)] in the body frame
    body_line: dict[str, int] = {}
    body_joint: dict[str, _Joint] = {}
    out_joints: list[dict] = []
    frames: list[tuple[str, str, np.ndarray]] = []
    absorb: set[str] = set()                      # moving links that take their whole welded subtree
    if links[root].mass > 0:
        notes.append(f"root link '{root}' is the fixed base: its mass {links[root].mass:g} kg has no effect")

    def own(link: _Link):
        return (link.mass, link.com, link.inertia)

    order: list[_Joint] = []
    stack = list(reversed(children.get(root, [])))
    while stack:                                  # depth first, children in document order
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children.get(j.child, [])))

    for j in order:
        link = links[j.child]
        p_anchor, p_pose = anchor[j.parent]
        T = p_pose @ _pose(j.xyz, j.rpy)
        if j.type in MOVING:
            bname = names.get("link", link.name)
            jname = names.get("joint", j.name)
            xyz, rpy = (j.xyz, j.rpy) if np.allclose(p_pose, np.eye(4), atol=0, rtol=0) else _origin_of(T)
            jt = "prismatic" if j.type == "prismatic" else "revolute"
            out_joints.append(dict(name=jname, type=jt, parent=p_anchor, child=bname, xyz=xyz, rpy=rpy,
                                   axis=tuple(j.axis), lower=j.lower, upper=j.upper, effort=j.effort,
                                   urdf=j.name))
            if j.type == "continuous":
                notes.append(f"joint '{j.name}' is continuous: imported as revolute without limits")
            if j.mimic:
                notes.append(f"joint '{j.name}' mimics '{j.mimic}': imported as an independent joint")
            anchor[link.name] = (bname, np.eye(4))
            bodies[bname] = [own(link)] if link.mass > 0 else []
            body_line[bname] = link.line
            body_joint[bname] = j
            if not _valid_inertia(link.mass, link.inertia):
                absorb.add(bname)
        else:
            if p_anchor == BASE:
                anchor[link.name] = (BASE, T)
                frames.append((names.get("link", link.name), BASE, T))
                if link.mass > 0:
                    notes.append(f"link '{link.name}' is welded to the base: its mass {link.mass:g} kg has no effect")
                continue
            if p_anchor not in absorb and _valid_inertia(link.mass, link.inertia):
                bname = names.get("link", link.name)
                xyz, rpy = (j.xyz, j.rpy) if np.allclose(p_pose, np.eye(4), atol=0, rtol=0) else _origin_of(T)
                out_joints.append(dict(name=names.get("joint", j.name), type="fixed", parent=p_anchor,
                                       child=bname, xyz=xyz, rpy=rpy, axis=None, lower=None, upper=None,
                                       effort=None, urdf=j.name))
                anchor[link.name] = (bname, np.eye(4))
                bodies[bname] = [own(link)]
                body_line[bname] = link.line
                continue
            # merged into the anchor body, kept as a frame there
            anchor[link.name] = (p_anchor, T)
            frames.append((names.get("link", link.name), p_anchor, T))
            if link.mass > 0:
                R, p = T[:3, :3], T[:3, 3]
                bodies[p_anchor].append(moved((link.mass, link.com, link.inertia), R, p))
                notes.append(f"link '{link.name}' ({link.mass:g} kg) is merged into body '{p_anchor}' "
                             "and kept as a frame")

    if not out_joints or not any(oj["type"] != "fixed" for oj in out_joints):
        raise SpecError(file, "<robot>", "has no moving joint (revolute, continuous or prismatic)",
                        "a robot with at least one moving joint", robot.line)

    body_data = {}
    for b, parts in bodies.items():
        m, c, I = combine(parts) if len(parts) != 1 else parts[0]
        if not _valid_inertia(m, I):
            eig = np.linalg.eigvalsh(0.5 * (I + I.T)) if m > 0 else np.zeros(3)
            j = body_joint.get(b)
            what = (f"mass {m:g} kg" if m <= 0 else
                    f"an inertia vdcgen rejects (principal moments {', '.join(f'{e:.3g}' for e in eig)})")
            urdf_link = next(k[1] for k, v in names.map.items() if v == b and k[0] == "link")
            raise SpecError(file, f"link[{urdf_link}].inertial",
                            f"link '{urdf_link}'" + (f", moved by joint '{j.name}'," if j else "") +
                            f" has {what}, even with the links welded to it",
                            "a mass > 0 and a positive-definite inertia about the COM that satisfies "
                            "I1 + I2 >= I3 on every moving link", body_line[b],
                            "give the link an <inertial>, or weld a link with mass to it")
        body_data[b] = (m, c, 0.5 * (I + I.T))

    # ---- the YAML text
    L = [f"# Spec skeleton imported from {Path(file).name} by `vdcgen import-urdf` (vdcgen/urdf.py).",
         "# Bodies, joints and inertias follow the URDF (inertias about the COM, link axes, URDF sign",
         "# convention); every moving joint has an ideal torque/force actuator. Add frames, subsystems,",
         "# contact, impedance and control gains as needed (docs/spec.md).",
         f"name: {_name(spec_name)}",
         "gravity: [0.0, 0.0, -9.81]",
         f"sample_time: {_num(sample_time)}", "", "bodies:"]
    for b, (m, c, I) in body_data.items():
        L.append(f"  - {{name: {_name(b)}, mass: {_num(m)}, com: {_vec(c)},")
        L.append(f"     inertia: {{ixx: {_num(I[0, 0])}, iyy: {_num(I[1, 1])}, izz: {_num(I[2, 2])}, "
                 f"ixy: {_num(I[0, 1])}, ixz: {_num(I[0, 2])}, iyz: {_num(I[1, 2])}}}}}")
    L += ["", "joints:"]
    for oj in out_joints:
        s = (f"  - {{name: {_name(oj['name'])}, type: {oj['type']}, parent: {_name(oj['parent'])}, "
             f"child: {_name(oj['child'])},\n     origin: {{xyz: {_vec(oj['xyz'])}, rpy: {_vec(oj['rpy'])}}}")
        if oj["axis"] is not None:
            s += f", axis: {_vec(oj['axis'])}"
        if oj["lower"] is not None:
            s += f", limits: {{lower: {_num(oj['lower'])}, upper: {_num(oj['upper'])}}}"
        L.append(s + "}")
    moving = [oj for oj in out_joints if oj["type"] != "fixed"]
    L += ["", "actuators:"]
    for oj in moving:
        a = names.get("actuator", oj["name"] + "_actuator")
        s = f"  - {{name: {_name(a)}, joint: {_name(oj['name'])}, type: ideal"
        if oj["effort"] is not None:
            s += f", effort_limit: {_num(oj['effort'])}"
        L.append(s + "}")
    if frames:
        L += ["", "frames:"]
        for fname, body, T in frames:
            xyz, rpy = _origin_of(T)
            L.append(f"  - {{name: {_name(fname)}, body: {_name(body)}, "
                     f"origin: {{xyz: {_vec(xyz)}, rpy: {_vec(rpy)}}}}}")
    renamed = [(k, v) for k, v in names.map.items() if k[1] != v and k[0] != "actuator"]
    for (kind, old), new in renamed:
        notes.append(f"{kind} '{old}' is named '{new}' (C identifier, unique)")
    if notes:
        L += ["", "# import notes:"] + [f"#   {n}" for n in notes]
    text_out = "\n".join(L) + "\n"

    result = ImportResult(text_out, spec_name, {oj["urdf"]: oj["name"] for oj in moving}, len(moving),
                          tuple(notes), None)
    if check:
        err = check_against_pinocchio(result, pm, n_check)
        if not err <= 1e-9:
            raise InternalError(f"import of {file}: the spec's inverse dynamics differ from pinocchio.rnea "
                                f"on the URDF model (max relative error {err:.3g})")
        result = ImportResult(result.yaml, result.name, result.joint_names, result.n_dof, result.notes, err)
    return result


def urdf_configuration(pm, spec_joint_order: list[str], q, joint_names: dict):
    """Spec joint positions q → Pinocchio's q (continuous joints: cos, sin) and the index map.

    Returns (q_pin, idx_v): idx_v[k] is the spec index of Pinocchio's velocity index k.
    """
    spec_index = {n: i for i, n in enumerate(spec_joint_order)}
    q_pin = np.zeros(pm.nq)
    idx_v = np.zeros(pm.nv, dtype=int)
    for jid in range(1, pm.njoints):
        jm = pm.joints[jid]
        k = spec_index[joint_names[pm.names[jid]]]
        idx_v[jm.idx_v] = k
        if jm.nq == 2:
            q_pin[jm.idx_q:jm.idx_q + 2] = [math.cos(q[k]), math.sin(q[k])]
        elif jm.nq == 1:
            q_pin[jm.idx_q] = q[k]
        else:
            raise InternalError(f"unexpected Pinocchio joint {jm.shortname()} for '{pm.names[jid]}'")
    return q_pin, idx_v


def check_against_pinocchio(result: ImportResult, pm, n: int = 20, seed: int = 0) -> float:
    """Max relative error of the spec's VDC inverse dynamics against pinocchio.rnea on `pm`."""
    import pinocchio as pin

    from .model import Model
    from .spec import parse_spec
    model = Model(parse_spec(result.yaml, f"<import of {result.name}>"))
    data = pm.createData()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n):
        q, dq, ddq = rng.uniform(-2, 2, size=(3, model.n_dof))
        q_pin, idx = urdf_configuration(pm, model.joint_names, q, result.joint_names)
        tau_pin = pin.rnea(pm, data, q_pin, dq[idx], ddq[idx])
        tau = model.inverse_dynamics(q, dq, ddq)[idx]
        worst = max(worst, float(np.max(np.abs(tau - tau_pin)) / max(1.0, np.max(np.abs(tau_pin)))))
    return worst


def import_urdf_file(path, out=None, **kw) -> ImportResult:
    """Import the URDF at `path`; with `out`, write the spec there (atomically; an existing file
    there is replaced: the user named it)."""
    from .output_paths import atomic_write, check_file_path
    if out is not None:
        check_file_path(out, "the spec YAML")
    path = Path(path)
    file = str(path)
    text, _ = read_text(path, "a URDF (XML) file")
    result = import_urdf(text, file, **kw)
    if out is not None:
        atomic_write(out, result.yaml, "the spec YAML")
    return result
