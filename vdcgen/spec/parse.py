"""Parse and validate a spec file into a frozen `Spec`. Every error names file, key path and line."""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from ..dynamics.cylinder import Linkage, piston_position, reach
from ..dynamics.inertia import inertia_problem
from ..errors import SpecError, shown
from ..guards import MAX_NAME_CHARS, MAX_PARTS, read_text
from . import schema as S
from .reader import Node, did_you_mean, key_lines
from .yaml_loader import load_yaml

BASE = "base"
TOP_KEYS = ["name", "gravity", "sample_time", "bodies", "joints", "actuators", "frames",
            "subsystems", "contact", "impedance", "control"]


def load_spec(path: str | Path) -> S.Spec:
    path = Path(path)
    text, raw = read_text(path, "a YAML spec")
    return parse_spec(text, str(path), default_name=path.stem, sha256=hashlib.sha256(raw).hexdigest())


def parse_spec(text: str, file: str | None = None, default_name: str = "robot",
               sha256: str = "") -> S.Spec:
    return parse_spec_data(load_yaml(text, file), file, default_name, sha256)


def parse_spec_data(data, file: str | None = None, default_name: str = "robot", sha256: str = "") -> S.Spec:
    """A spec from YAML data as `load_yaml` returns it (LineDict/LineList carry the lines)."""
    root = Node(data, "", file, 1)
    if data is None:
        raise root.error("the file is empty", "a YAML mapping with keys " + ", ".join(TOP_KEYS[:5]) + ", ...")
    root.mapping(TOP_KEYS)
    name = root.get("name").name() if root.has("name") else _c_name(default_name, root)
    gravity = root.get("gravity", [0.0, 0.0, -9.81]).vector(3, unit="m/s²")
    ts = root.get("sample_time").number(positive=True, unit="s")

    bodies = tuple(_body(n) for n in _parts(root.get("bodies")))
    if not bodies:
        raise root.get("bodies").error("is empty", "at least one body")
    _unique(root.get("bodies"), [b.name for b in bodies], reserved={BASE})
    joints = tuple(_joint(n) for n in _parts(root.get("joints")))
    _unique(root.get("joints"), [j.name for j in joints])
    _check_tree(root, bodies, joints)

    frames_node = root.get("frames", [])
    frames = tuple(_frame(n, bodies) for n in _parts(frames_node))
    _unique(frames_node, [f.name for f in frames], reserved={b.name for b in bodies} | {BASE})

    act_node = root.get("actuators", [])
    actuators = tuple(_actuator(n, joints) for n in _parts(act_node))
    _unique(act_node, [a.name for a in actuators])
    seen: dict[str, int] = {}
    for i, a in enumerate(actuators):
        if a.joint in seen:
            raise act_node.items()[i].get("joint").error(
                f"joint '{a.joint}' already has actuator '{actuators[seen[a.joint]].name}'",
                "at most one actuator per joint")
        seen[a.joint] = i

    subsystems = _subsystems(root.get("subsystems", []), bodies, joints)
    contact = _contact(root.get("contact"), frames, bodies) if root.has("contact") else None
    if contact is not None and contact.force == "estimated":
        driven = {a.joint for a in actuators if a.type == "hydraulic_cylinder"}
        bare = [j.name for j in joints if j.type != "fixed" and j.name not in driven]
        if bare:
            raise root.get("contact").get("force").error(
                f"'estimated' needs chamber pressures, but joints {', '.join(bare)} have no hydraulic cylinder",
                "force: measured, or a hydraulic_cylinder on every moving joint")
    if root.has("impedance") and contact is None:
        raise root.get("impedance").error("needs a 'contact' section", "a contact frame and axes")
    impedance = _impedance(root.get("impedance"), contact) if root.has("impedance") else None
    control = _control(root.get("control", {}), subsystems, sum(j.type != "fixed" for j in joints))
    return S.Spec(name=name, file=file, gravity=gravity, sample_time=ts, bodies=bodies,
                  joints=joints, actuators=actuators, frames=frames, subsystems=subsystems,
                  contact=contact, impedance=impedance, control=control, source_sha256=sha256,
                  lines=key_lines(data))


def _c_name(stem: str, node: Node) -> str:
    """The default spec name: the file name made a C identifier (guards.NAME_RULE)."""
    name = "".join(c if c.isascii() and c.isalnum() else "_" for c in stem)
    if not name or not (name[0].isalpha() or name[0] == "_"):
        name = "robot_" + name
    return name[:MAX_NAME_CHARS]


def _parts(node: Node) -> list[Node]:
    """The entries of a list of bodies, joints, frames, actuators or subsystems (guards.MAX_PARTS)."""
    items = node.items()
    if len(items) > MAX_PARTS:
        raise node.error(f"has {len(items)} entries", f"at most {MAX_PARTS}")
    return items


def _unique(node: Node, names: list[str], reserved: set[str] = frozenset()) -> None:
    seen: dict[str, Node] = {}
    for item, name in zip(node.items(), names):
        if name in reserved:
            raise item.get("name").error(f"'{name}' is a reserved name", "a name other than " + ", ".join(sorted(reserved)))
        if name in seen:
            first = seen[name]
            raise item.get("name").error(f"duplicate name '{name}'", "unique names",
                                         f"first used at {first.path}, line {first.line}")
        seen[name] = item.get("name")


def _unknown(node: Node, what: str, value: str, choices) -> SpecError:
    """'unknown body 'x'; expected one of: ... (did you mean ...?)'."""
    choices = sorted(choices)
    return node.error(f"unknown {what} {shown(value)}",
                      "one of: " + ", ".join(choices) if choices else f"a declared {what} (there are none)",
                      did_you_mean(value, choices))


def _check_spd(node: Node, M, expected: str) -> None:
    A = np.array(M)
    if not np.allclose(A, A.T):
        raise node.error("is not symmetric", expected)
    eig = np.linalg.eigvalsh(A)
    if eig.min() <= 0:
        raise node.error(f"is not positive-definite (eigenvalues {', '.join(f'{e:.4g}' for e in eig)})", expected)


# ---------------------------------------------------------------- bodies
def _body(n: Node) -> S.Body:
    n.mapping(["name", "mass", "com", "inertia"])
    name = n.get("name").name()
    mass = n.get("mass").number(positive=True, unit="kg")
    com = n.get("com", [0.0, 0.0, 0.0]).vector(3, unit="m")
    inode = n.get("inertia").mapping(["ixx", "iyy", "izz", "ixy", "ixz", "iyz"])
    vals = {k: inode.get(k, 0.0).number(unit="kg m²") for k in ["ixy", "ixz", "iyz"]}
    vals.update({k: inode.get(k).number(nonnegative=True, unit="kg m²") for k in ["ixx", "iyy", "izz"]})
    inertia = S.Inertia(**vals)
    problem = inertia_problem(inertia.matrix())
    if problem:
        raise inode.error(*problem)
    return S.Body(name, mass, com, inertia)


def _origin(n: Node) -> S.Origin:
    n.mapping(["xyz", "rpy"])
    return S.Origin(n.get("xyz", [0.0, 0.0, 0.0]).vector(3, unit="m"),
                    n.get("rpy", [0.0, 0.0, 0.0]).vector(3, unit="rad"))


# ---------------------------------------------------------------- joints
def _joint(n: Node) -> S.Joint:
    n.mapping(["name", "type", "parent", "child", "origin", "axis", "limits"])
    name = n.get("name").name()
    jtype = n.get("type").string(["revolute", "prismatic", "fixed"])
    parent = n.get("parent").name()
    child = n.get("child").name()
    origin = _origin(n.get("origin", {}))
    axis_node = n.get("axis", [0.0, 0.0, 1.0])
    axis = axis_node.vector(3)
    norm = math.sqrt(sum(a * a for a in axis))
    if jtype != "fixed" and norm < 1e-9:
        raise axis_node.error("is the zero vector", "a non-zero joint axis (it is normalised)")
    axis = tuple(a / norm for a in axis) if norm > 0 else (0.0, 0.0, 1.0)
    lower = upper = None
    if n.has("limits"):
        lim = n.get("limits").mapping(["lower", "upper"])
        unit = "rad" if jtype == "revolute" else "m"
        lower = lim.get("lower").number(unit=unit)
        upper = lim.get("upper").number(unit=unit)
        if lower >= upper:
            raise lim.get("upper").error(f"upper {upper:g} is not above lower {lower:g}", "lower < upper")
    return S.Joint(name, jtype, parent, child, origin, axis, lower, upper)


def _check_tree(root: Node, bodies, joints) -> None:
    """Every body has exactly one parent joint, the joints form a tree rooted at base, in order."""
    names = {b.name for b in bodies}
    jnodes = root.get("joints").items()
    parent_of: dict[str, str] = {}
    for j, jn in zip(joints, jnodes):
        for key in ("parent", "child"):
            v = getattr(j, key)
            if v not in names and not (key == "parent" and v == BASE):
                raise _unknown(jn.get(key), "body", v, names | ({BASE} if key == "parent" else set()))
        if j.child == j.parent:
            raise jn.get("child").error(f"joint connects body '{j.child}' to itself", "a parent and a different child")
        if j.child in parent_of:
            raise jn.get("child").error(
                f"body '{j.child}' already has parent joint '{parent_of[j.child]}'",
                "each body the child of exactly one joint (a tree; closed loops are not supported)")
        parent_of[j.child] = j.name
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


# ---------------------------------------------------------------- frames
def _frame(n: Node, bodies) -> S.Frame:
    n.mapping(["name", "body", "origin"])
    name = n.get("name").name()
    body = n.get("body").name()
    if body not in {b.name for b in bodies} | {BASE}:
        raise _unknown(n.get("body"), "body", body, {b.name for b in bodies} | {BASE})
    return S.Frame(name, body, _origin(n.get("origin", {})))


# ---------------------------------------------------------------- actuators
def _actuator(n: Node, joints) -> S.Actuator:
    n.mapping(["name", "joint", "type", "geometry", "hydraulics", "control", "effort_limit"])
    name = n.get("name").name()
    jn = n.get("joint")
    jname = jn.name()
    joint = next((j for j in joints if j.name == jname), None)
    if joint is None:
        raise _unknown(jn, "joint", jname, {j.name for j in joints})
    if joint.type == "fixed":
        raise jn.error(f"joint '{jname}' is fixed", "a revolute or prismatic joint")
    atype = n.get("type").string(["hydraulic_cylinder", "ideal"])
    if atype == "ideal":
        for k in ("geometry", "hydraulics", "control"):
            if n.has(k):
                raise n.get(k).error(f"'{k}' is only for hydraulic_cylinder actuators", "no such key for type 'ideal'")
        unit = "N m" if joint.type == "revolute" else "N"
        lim = n.get("effort_limit").number(positive=True, unit=unit) if n.has("effort_limit") else None
        return S.Actuator(name, jname, atype, effort_limit=lim)
    if n.has("effort_limit"):
        raise n.get("effort_limit").error("'effort_limit' is only for ideal actuators",
                                          "no such key for type 'hydraulic_cylinder' (its force follows from the pressures)")
    hyd = _hydraulics(n.get("hydraulics"))
    geometry = None
    if n.has("geometry"):
        geometry = _geometry(n.get("geometry"))
        if joint.type != "revolute":
            raise n.get("geometry").error("triangle geometry needs a revolute joint",
                                          "no 'geometry' for a prismatic joint (the cylinder drives it directly)")
        _check_cylinder_range(n, joint, geometry, hyd)
    elif joint.type == "revolute":
        raise n.get("geometry").error("missing required key",
                                      "the triangle geometry of a cylinder driving a revolute joint")
    else:   # a prismatic joint driven directly: the joint position is the piston position x
        if joint.lower is None or joint.upper is None:
            raise n.error(f"joint '{joint.name}' has no limits", "joint limits, so that the cylinder stroke can be checked")
        if joint.lower < -1e-9 or joint.upper > hyd.stroke + 1e-9:
            raise n.get("hydraulics").get("stroke").error(
                f"the joint range [{joint.lower:.4g}, {joint.upper:.4g}] m lies outside the stroke [0, {hyd.stroke:g}] m",
                "joint limits within [0, stroke] for a cylinder that drives a prismatic joint directly")
    control = _actuator_control(n.get("control", {}))
    return S.Actuator(name, jname, atype, geometry, hyd, control)


def _geometry(n: Node) -> S.CylinderGeometry:
    n.mapping(["L1", "L11", "x0", "angle_offset", "angle_sign"])
    g = S.CylinderGeometry(
        L1=n.get("L1").number(positive=True, unit="m"),
        L11=n.get("L11").number(positive=True, unit="m"),
        x0=n.get("x0").number(positive=True, unit="m"),
        offset=n.get("angle_offset", 0.0).number(unit="rad"),
        sign=n.get("angle_sign", 1.0).number())
    if g.sign not in (1.0, -1.0):
        raise n.get("angle_sign").error(f"is {g.sign:g}", "+1 or -1 (q = angle_offset + angle_sign * joint angle)")
    return g


def _hydraulics(n: Node) -> S.Hydraulics:
    n.mapping(["bore", "rod", "stroke", "Va0", "Vb0", "beta", "p_supply", "p_return", "leakage", "valve"])
    bore = n.get("bore").number(positive=True, unit="m")
    rod = n.get("rod").number(positive=True, unit="m")
    if rod >= bore:
        raise n.get("rod").error(f"rod {rod:g} m is not smaller than bore {bore:g} m", "rod < bore")
    ps = n.get("p_supply").number(positive=True, unit="Pa")
    pr = n.get("p_return").number(nonnegative=True, unit="Pa")
    if pr >= ps:
        raise n.get("p_return").error(f"return pressure {pr:g} Pa is not below supply {ps:g} Pa", "p_return < p_supply")
    vn = n.get("valve").mapping(["c", "cp1", "cn1", "cp2", "cn2", "spool_frequency", "spool_damping"])
    c = vn.get("c").number(positive=True, unit="m³/(s √Pa)") if vn.has("c") else None
    coeff = {}
    for k in ("cp1", "cn1", "cp2", "cn2"):
        if vn.has(k):
            coeff[k] = vn.get(k).number(positive=True, unit="m³/(s √Pa)")
        elif c is not None:
            coeff[k] = c
        else:
            raise vn.get(k).error("missing required key", "either 'c' for all four edges or each of cp1, cn1, cp2, cn2")
    valve = S.Valve(**coeff, spool_frequency=vn.get("spool_frequency", 40.0).number(positive=True, unit="Hz"),
                    spool_damping=vn.get("spool_damping", 0.7).number(positive=True))
    return S.Hydraulics(bore=bore, rod=rod, stroke=n.get("stroke").number(positive=True, unit="m"),
                        Va0=n.get("Va0").number(positive=True, unit="m³"),
                        Vb0=n.get("Vb0").number(positive=True, unit="m³"),
                        beta=n.get("beta").number(positive=True, unit="Pa"),
                        p_supply=ps, p_return=pr,
                        leakage=n.get("leakage", 0.0).number(nonnegative=True, unit="m³/(s Pa)"),
                        valve=valve)


def _actuator_control(n: Node) -> S.ActuatorControl:
    keys = ["k_x", "k_f", "rho_friction", "rho_pressure", "rho_valve", "friction_coulomb", "friction_viscous"]
    n.mapping(keys)
    d = S.ActuatorControl()
    return S.ActuatorControl(**{k: n.get(k, getattr(d, k)).number(nonnegative=True) for k in keys})


def _check_cylinder_range(n: Node, joint: S.Joint, g: S.CylinderGeometry, h: S.Hydraulics) -> None:
    if joint.lower is None or joint.upper is None:
        raise n.error(f"joint '{joint.name}' has no limits", "joint limits, so that the cylinder stroke can be checked")
    link = Linkage.from_geometry(g)
    reach_lo, reach_hi = reach(link)
    if reach_lo > 1e-9 or h.stroke > reach_hi + 1e-9:
        raise n.get("hydraulics").get("stroke").error(
            f"the stroke [0, {h.stroke:g}] m reaches beyond the triangle, which closes only for "
            f"x in [{reach_lo:.4g}, {reach_hi:.4g}] m (|L1 - L11| - x0 <= x <= L1 + L11 - x0)",
            "a stroke, x0, L1 and L11 such that every piston position in [0, stroke] closes the triangle")
    angles = np.linspace(joint.lower, joint.upper, 721)
    xs = piston_position(link, angles)                                       # (E-10)
    lo, hi = float(np.min(xs)), float(np.max(xs))
    if lo < -1e-9 or hi > h.stroke + 1e-9:
        raise n.get("hydraulics").get("stroke").error(
            f"the joint range [{joint.lower:.4g}, {joint.upper:.4g}] rad needs piston travel "
            f"[{lo:.4g}, {hi:.4g}] m, outside the stroke [0, {h.stroke:g}] m",
            "a stroke, x0 or joint limits such that 0 <= x <= stroke over the whole range")
    qs = g.offset + g.sign * angles
    worst = float(np.min(np.abs(np.sin(qs))))
    if worst < 0.05:
        raise n.get("geometry").error(
            f"the lever J_x = -L1 L11 sin(q)/(x + x0) nearly vanishes in the joint range (|sin q| = {worst:.3g})",
            "a geometry with |sin q| >= 0.05 over the joint limits")


# ---------------------------------------------------------------- subsystems
def _subsystems(n: Node, bodies, joints) -> tuple[S.Subsystem, ...]:
    """Groups of bodies joined by fixed joints become one VDC object. Unlisted bodies that hang on a
    fixed joint join their parent's group; every other body is an object of its own."""
    listed: dict[str, str] = {}
    listed_at: dict[str, Node] = {}
    groups: list[S.Subsystem] = []
    body_names = {x.name for x in bodies}
    for item in _parts(n):
        item.mapping(["name", "bodies"])
        name = item.get("name").name()
        member_nodes = item.get("bodies").items()
        members = tuple(b.name() for b in member_nodes)
        if not members:
            raise item.get("bodies").error("is empty", "at least one body")
        for b, bn in zip(members, member_nodes):
            if b not in body_names:
                raise _unknown(bn, "body", b, body_names)
            if b in listed:
                raise bn.error(f"body '{b}' is already in subsystem '{listed[b]}'", "each body in one subsystem")
            listed[b], listed_at[b] = name, bn
        if name in body_names and name not in members:
            raise item.get("name").error(f"'{name}' is the name of a body outside this subsystem",
                                         "a subsystem name that is not another body's (unlisted bodies "
                                         "become subsystems named after themselves)")
        groups.append(S.Subsystem(name, members))
    _unique(n, [g.name for g in groups], reserved={BASE, "environment"})
    by_child = {j.child: j for j in joints}
    # unlisted bodies on fixed joints join the parent's group
    owner = dict(listed)
    for j in joints:
        if j.child not in owner:
            if j.type == "fixed" and j.parent in owner:
                owner[j.child] = owner[j.parent]
            elif j.type == "fixed" and j.parent == BASE:
                owner[j.child] = BASE
            else:
                owner[j.child] = j.child
    # each group must be one rigid body: its members joined by fixed joints, one root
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


# ---------------------------------------------------------------- contact & impedance
AXES = ("x", "y", "z")


def _contact(n: Node, frames, bodies) -> S.Contact:
    n.mapping(["frame", "axes", "force", "force_filter"])
    frame = n.get("frame").name()
    if frame not in {f.name for f in frames}:
        raise _unknown(n.get("frame"), "frame", frame, {f.name for f in frames})
    axes_node = n.get("axes", ["x", "y"])
    axes = tuple(a.string(AXES) for a in axes_node.items())
    if not axes or len(set(axes)) != len(axes):
        raise axes_node.error(f"{shown(list(axes))} is not a set of distinct axes", "distinct axes among x, y, z")
    force = n.get("force", "measured").string(["measured", "estimated"])
    cutoff = n.get("force_filter").number(positive=True, unit="Hz") if n.has("force_filter") else None
    return S.Contact(frame, axes, force, cutoff)


def _impedance(n: Node, contact: S.Contact | None) -> S.Impedance:
    n.mapping(["D_d", "K_d", "f_d", "gains", "Lambda_f", "Lambda_chi"])
    dim = len(contact.axes) if contact else 2
    D = n.get("D_d").matrix(dim, unit="N s/m")
    K = n.get("K_d").matrix(dim, unit="N/m")
    for key, M in (("D_d", D), ("K_d", K)):
        _check_spd(n.get(key), M, "a symmetric positive-definite matrix (diagonal in the paper)")
    fd = n.get("f_d", [0.0] * dim).vector(dim, unit="N")
    gains = n.get("gains", "condition_1").string(["condition_1", "explicit"])
    Lf = Lx = None
    if gains == "explicit":
        Lf = n.get("Lambda_f").matrix(dim)
        Lx = n.get("Lambda_chi").matrix(dim)
    else:
        for k in ("Lambda_f", "Lambda_chi"):
            if n.has(k):
                raise n.get(k).error("is given, but gains are 'condition_1'",
                                     "no explicit Λ with gains: condition_1, or gains: explicit")
    return S.Impedance(D, K, fd, gains, Lf, Lx)


def _object_control(n: Node, default: S.ObjectControl | None) -> S.ObjectControl:
    n.mapping(["K", "rho", "lower", "upper"])
    if default is None and not n.has("K"):
        K = tuple(tuple(1e3 if i == j else 0.0 for j in range(6)) for i in range(6))
    else:
        K = n.get("K").matrix(6) if n.has("K") else default.K
    _check_spd(n.get("K"), K, "a symmetric positive-definite 6x6 K_A (P-22)")
    if n.has("rho"):
        r = n.get("rho")
        rho = (r.number(positive=True),) * 13 if r.is_number() else r.vector(13, positive=True)
    else:
        rho = default.rho if default else (0.0,) * 13
    lower = n.get("lower").vector(13) if n.has("lower") else None
    upper = n.get("upper").vector(13) if n.has("upper") else None
    if (lower is None) != (upper is None):
        raise n.error("gives only one of 'lower' and 'upper'", "both θ bounds or neither")
    if lower is not None and any(lo > hi for lo, hi in zip(lower, upper)):
        raise n.get("upper").error("has an entry below 'lower'", "lower <= upper for each of the 13 parameters")
    return S.ObjectControl(K, rho, lower, upper)


def _redundancy(n: Node, n_joints: int) -> S.Redundancy:
    n.mapping(["weights", "null_space_gain", "posture"])
    return S.Redundancy(weights=n.get("weights", [1.0] * n_joints).vector(n_joints, positive=True),
                        null_space_gain=n.get("null_space_gain").number(nonnegative=True, unit="1/s"),
                        posture=n.get("posture").vector(n_joints, unit="rad or m"))


def _control(n: Node, subsystems, n_joints: int) -> S.Control:
    n.mapping(["default", "objects", "theta_bounds", "derivative", "filter_cutoff",
               "jacobian_damping", "joint_velocity", "joint_sensors", "redundancy"])
    default = _object_control(n.get("default", {}), None)
    objects = []
    on = n.get("objects", {})
    for name, sub in on.entries():
        if name not in {s.name for s in subsystems}:
            raise _unknown(sub, "subsystem", name, {s.name for s in subsystems})
        objects.append((name, _object_control(sub, default)))
    bn = n.get("theta_bounds", {}).mapping(["relative", "absolute"])
    bounds = S.ThetaBounds(bn.get("relative", 0.5).number(nonnegative=True),
                           bn.get("absolute", 1.0).number(nonnegative=True))
    return S.Control(default=default, objects=tuple(objects), bounds=bounds,
                     derivative=n.get("derivative", "analytic").string(["analytic", "filtered"]),
                     filter_cutoff=n.get("filter_cutoff", 20.0).number(positive=True, unit="Hz"),
                     jacobian_damping=n.get("jacobian_damping", 1e-3).number(nonnegative=True),
                     joint_velocity=n.get("joint_velocity", "measured").string(["measured", "estimated"]),
                     joint_sensors=n.get("joint_sensors", "angles").string(["angles", "pistons"]),
                     redundancy=_redundancy(n.get("redundancy"), n_joints) if n.has("redundancy") else None)
