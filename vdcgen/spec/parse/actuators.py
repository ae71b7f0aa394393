"""The actuators section: one parser per kind (PARSERS): ideal actuators, hydraulic cylinders
(hydraulics, valve, triangle geometry (E-10)) with their stroke and lever checked over the joint
range, hydraulic motors (displacement, ratio), and the hydraulic actuators' control."""
from __future__ import annotations

import numpy as np

from ...dynamics import four_bar
from ...dynamics.cylinder import Linkage, piston_position, reach
from .. import schema as S
from ..reader import Node
from ..schema import default
from .common import parts, unique, unknown


def actuators(node: Node, joints) -> tuple[S.Actuator, ...]:
    """Every actuator, uniquely named, at most one per joint."""
    out = tuple(actuator(n, joints) for n in parts(node))
    unique(node, [a.name for a in out])
    seen: dict[str, int] = {}
    for i, a in enumerate(out):
        if a.joint in seen:
            raise node.items()[i].get("joint").error(
                f"joint '{a.joint}' already has actuator '{out[seen[a.joint]].name}'",
                "at most one actuator per joint")
        seen[a.joint] = i
    return out


COMMON = ("name", "joint", "type")
CLOSURE_MARGIN = 0.02        # × the shorter link: a four-bar within this of folding is refused
FOUR_BAR_LEVER_SHARE = 0.05  # a four-bar's |J_x| at least this share of its largest over the range


def actuator(n: Node, joints) -> S.Actuator:
    """One actuator: its name, joint and type, then the rest by the parser of its type (PARSERS)."""
    atype = n.get("type").string(sorted(PARSERS))
    keys, parse = PARSERS[atype]
    for k in n.value:
        owners = sorted(t for t, (ks, _) in PARSERS.items() if k in ks and k not in keys)
        if owners:
            raise n.get(k).error(f"'{k}' is only for {' and '.join(owners)} actuators", f"no such key for type '{atype}'")
    n.mapping([*COMMON, *keys])
    name = n.get("name").name()
    jn = n.get("joint")
    jname = jn.name()
    joint = next((j for j in joints if j.name == jname), None)
    if joint is None:
        raise unknown(jn, "joint", jname, {j.name for j in joints})
    if joint.type == "fixed":
        raise jn.error(f"joint '{jname}' is fixed", "a revolute or prismatic joint")
    return parse(n, name, joint)


def ideal(n: Node, name: str, joint: S.Joint) -> S.IdealActuator:
    """A torque or force source (E-36): an optional effort limit and lag."""
    unit = "N m" if joint.type == "revolute" else "N"
    lim = n.get("effort_limit").number(positive=True, unit=unit) if n.has("effort_limit") else None
    lag = n.get("time_constant", default(S.IdealActuator, "time_constant")).number(nonnegative=True, unit="s")
    return S.IdealActuator(name, joint.name, effort_limit=lim, time_constant=lag)


def hydraulic_cylinder(n: Node, name: str, joint: S.Joint) -> S.HydraulicCylinder:
    """A cylinder: its triangle on a revolute joint (E-10), or a prismatic joint driven directly."""
    hyd = hydraulics(n.get("hydraulics"))
    g = None
    if n.has("geometry"):
        g = geometry(n.get("geometry"))
        if joint.type != "revolute":
            raise n.get("geometry").error("a cylinder's geometry needs a revolute joint",
                                          "no 'geometry' for a prismatic joint (the cylinder drives it directly)")
        check_cylinder_range(n, joint, g, hyd)
    elif joint.type == "revolute":
        raise n.get("geometry").error("missing required key",
                                      "the geometry (triangle, pins or four_bar) of a cylinder driving a revolute joint")
    else:   # a prismatic joint driven directly: the joint position is the piston position x
        if joint.lower is None or joint.upper is None:
            raise n.error(f"joint '{joint.name}' has no limits", "joint limits, so that the cylinder stroke can be checked")
        if joint.lower < -1e-9 or joint.upper > hyd.stroke + 1e-9:
            raise n.get("hydraulics").get("stroke").error(
                f"the joint range [{joint.lower:.4g}, {joint.upper:.4g}] m lies outside the stroke [0, {hyd.stroke:g}] m",
                "joint limits within [0, stroke] for a cylinder that drives a prismatic joint directly")
    return S.HydraulicCylinder(name, joint.name, g, hyd, actuator_control(n.get("control", {})))


def hydraulic_motor(n: Node, name: str, joint: S.Joint) -> S.HydraulicMotor:
    """A rotary motor on a revolute joint: its displacement, gear ratio and supply."""
    if joint.type != "revolute":
        raise n.get("joint").error(f"joint '{joint.name}' is {joint.type}", "a revolute joint for a hydraulic_motor")
    h = n.get("hydraulics")
    h.mapping(["displacement", "ratio", "Va0", "Vb0", "beta", "p_supply", "p_return", "leakage", "valve", "p_relief"])
    ps, pr, relief = supply(h)
    hyd = S.MotorHydraulics(
        displacement=h.get("displacement").number(positive=True, unit="m³/rad"),
        ratio=h.get("ratio", default(S.MotorHydraulics, "ratio")).number(positive=True),
        Va0=h.get("Va0").number(positive=True, unit="m³"), Vb0=h.get("Vb0").number(positive=True, unit="m³"),
        beta=h.get("beta").number(positive=True, unit="Pa"), p_supply=ps, p_return=pr,
        leakage=h.get("leakage", default(S.MotorHydraulics, "leakage")).number(nonnegative=True, unit="m³/(s Pa)"),
        valve=valve(h.get("valve")), p_relief=relief)
    return S.HydraulicMotor(name, joint.name, hyd, actuator_control(n.get("control", {})))


# type → (its keys besides name, joint, type; its parser). A new kind adds one entry and one function.
PARSERS = {
    "hydraulic_cylinder": (("geometry", "hydraulics", "control"), hydraulic_cylinder),
    "hydraulic_motor": (("hydraulics", "control"), hydraulic_motor),
    "ideal": (("effort_limit", "time_constant"), ideal),
}


def geometry(n: Node):
    """The cylinder's mount on a revolute joint: the triangle (L1, L11, x0, angle_offset,
    angle_sign) of (E-10), two pins (`pins`), or a four-bar link mechanism (`four_bar`, E-53)."""
    if isinstance(n.value, dict) and ("pins" in n.value or "four_bar" in n.value):
        form = "pins" if "pins" in n.value else "four_bar"
        n.mapping([form, "x0"])
        x0 = n.get("x0").number(positive=True, unit="m")
        f = n.get(form)
        if form == "pins":
            f.mapping(["parent", "child"])
            return S.PinGeometry(point(f.get("parent")), point(f.get("child")), x0)
        f.mapping(["cylinder_pin", "rocker_pivot", "link_pin", "rocker", "coupler", "branch"])
        g = S.FourBarGeometry(point(f.get("cylinder_pin")), point(f.get("rocker_pivot")), point(f.get("link_pin")),
                              f.get("rocker").number(positive=True, unit="m"),
                              f.get("coupler").number(positive=True, unit="m"), x0,
                              f.get("branch", default(S.FourBarGeometry, "branch")).number())
        if g.branch not in (1.0, -1.0):
            raise f.get("branch").error(f"is {g.branch:g}", "+1 or -1 (the side of the line from the rocker's "
                                        "pivot to the coupler's pin where they meet)")
        return g
    n.mapping(["L1", "L11", "x0", "angle_offset", "angle_sign"])
    g = S.CylinderGeometry(
        L1=n.get("L1").number(positive=True, unit="m"),
        L11=n.get("L11").number(positive=True, unit="m"),
        x0=n.get("x0").number(positive=True, unit="m"),
        offset=n.get("angle_offset", default(S.CylinderGeometry, "offset")).number(unit="rad"),
        sign=n.get("angle_sign", default(S.CylinderGeometry, "sign")).number())
    if g.sign not in (1.0, -1.0):
        raise n.get("angle_sign").error(f"is {g.sign:g}", "+1 or -1 (q = angle_offset + angle_sign * joint angle)")
    return g


def point(n: Node) -> tuple[float, float, float]:
    """A point [x, y, z] in m."""
    items = n.items()
    if len(items) != 3:
        raise n.error(f"has {len(items)} entries", "a point [x, y, z] in m")
    return tuple(i.number(unit="m") for i in items)


def hydraulics(n: Node) -> S.Hydraulics:
    n.mapping(["bore", "rod", "stroke", "Va0", "Vb0", "beta", "p_supply", "p_return", "leakage", "valve", "p_relief"])
    bore = n.get("bore").number(positive=True, unit="m")
    rod = n.get("rod").number(positive=True, unit="m")
    if rod >= bore:
        raise n.get("rod").error(f"rod {rod:g} m is not smaller than bore {bore:g} m", "rod < bore")
    ps, pr, relief = supply(n)
    v = valve(n.get("valve"))
    return S.Hydraulics(bore=bore, rod=rod, stroke=n.get("stroke").number(positive=True, unit="m"),
                        Va0=n.get("Va0").number(positive=True, unit="m³"),
                        Vb0=n.get("Vb0").number(positive=True, unit="m³"),
                        beta=n.get("beta").number(positive=True, unit="Pa"),
                        p_supply=ps, p_return=pr,
                        leakage=n.get("leakage", default(S.Hydraulics, "leakage")).number(
                            nonnegative=True, unit="m³/(s Pa)"),
                        valve=v, p_relief=relief)


def supply(n: Node) -> tuple[float, float, float | None]:
    """(p_supply, p_return, p_relief or None) of a hydraulics mapping."""
    ps = n.get("p_supply").number(positive=True, unit="Pa")
    pr = n.get("p_return").number(nonnegative=True, unit="Pa")
    if pr >= ps:
        raise n.get("p_return").error(f"return pressure {pr:g} Pa is not below supply {ps:g} Pa", "p_return < p_supply")
    relief = n.get("p_relief").number(positive=True, unit="Pa") if n.has("p_relief") else None
    if relief is not None and relief < ps:
        raise n.get("p_relief").error(f"relief {relief:g} Pa is below supply {ps:g} Pa", "p_relief >= p_supply")
    return ps, pr, relief


def valve(vn: Node) -> S.Valve:
    """The four edge coefficients of (E-14), one `c` for all or each, and the spool lag (E-15)."""
    vn.mapping(["c", "cp1", "cn1", "cp2", "cn2", "spool_frequency", "spool_damping"])
    c = vn.get("c").number(positive=True, unit="m³/(s √Pa)") if vn.has("c") else None
    coeff = {}
    for k in ("cp1", "cn1", "cp2", "cn2"):
        if vn.has(k):
            coeff[k] = vn.get(k).number(positive=True, unit="m³/(s √Pa)")
        elif c is not None:
            coeff[k] = c
        else:
            raise vn.get(k).error("missing required key", "either 'c' for all four edges or each of cp1, cn1, cp2, cn2")
    return S.Valve(**coeff,
                   spool_frequency=vn.get("spool_frequency", default(S.Valve, "spool_frequency")).number(
                       positive=True, unit="Hz"),
                   spool_damping=vn.get("spool_damping", default(S.Valve, "spool_damping")).number(positive=True))


def actuator_control(n: Node) -> S.ActuatorControl:
    """The gains of (E-19)-(E-21); every key optional."""
    keys = ["k_x", "k_f", "rho_friction", "rho_pressure", "rho_valve", "friction_coulomb", "friction_viscous"]
    n.mapping([*keys, "force_rate_cutoff", "friction_smoothing"])
    cutoff = n.get("force_rate_cutoff", default(S.ActuatorControl, "force_rate_cutoff")).number(positive=True, unit="Hz")
    smoothing = n.get("friction_smoothing", default(S.ActuatorControl, "friction_smoothing")).number(
        positive=True, unit="m/s or rad/s")
    return S.ActuatorControl(**{k: n.get(k, default(S.ActuatorControl, k)).number(nonnegative=True) for k in keys},
                             force_rate_cutoff=cutoff, friction_smoothing=smoothing)


def check_piston_readings(n: Node, actuators) -> None:
    """A piston reading gives the joint angle back by (E-12) for a triangle or pins; a four-bar's
    has no closed-form inverse, so `joint_sensors: pistons` needs none."""
    bars = [a.name for a in actuators if isinstance(getattr(a, "geometry", None), S.FourBarGeometry)]
    if bars:
        raise n.error(f"pistons, but {', '.join(bars)} {'drives its joint' if len(bars) == 1 else 'drive their joints'} "
                      "through a four-bar, whose piston "
                      "position the controller cannot invert", "joint_sensors: angles (encoders on the joints)")


def check_cylinder_range(n: Node, joint: S.Joint, g, h: S.Hydraulics) -> None:
    """The mount closes, the piston stays within [0, stroke] (E-10), (E-53) and the lever J_x of
    (E-11) stays away from zero over the joint range."""
    if joint.lower is None or joint.upper is None:
        raise n.error(f"joint '{joint.name}' has no limits", "joint limits, so that the cylinder stroke can be checked")
    angles = np.linspace(joint.lower, joint.upper, 721)
    if isinstance(g, S.FourBarGeometry):
        fb = four_bar.FourBar.from_geometry(g, joint.axis)
        bad = ~four_bar.closes(fb, angles, CLOSURE_MARGIN * min(fb.rocker, fb.coupler))
        if np.any(bad):
            theta = float(angles[np.argmax(bad)])
            raise n.get("geometry").get("four_bar").error(
                f"the rocker ({fb.rocker:g} m) and the coupler ({fb.coupler:g} m) do not meet (or nearly fold) "
                f"at joint angle {theta:.4g} rad", "a four-bar that closes over the whole joint range")
        xs, levers = four_bar.piston_position(fb, angles), four_bar.lever(fb, angles)
    else:
        link = Linkage.from_geometry(g, joint.axis)
        reach_lo, reach_hi = reach(link)
        if reach_lo > 1e-9 or h.stroke > reach_hi + 1e-9:
            raise n.get("hydraulics").get("stroke").error(
                f"the stroke [0, {h.stroke:g}] m reaches beyond the triangle, which closes only for "
                f"x in [{reach_lo:.4g}, {reach_hi:.4g}] m (|L1 - L11| - x0 <= x <= L1 + L11 - x0)",
                "a stroke, x0, L1 and L11 such that every piston position in [0, stroke] closes the triangle")
        xs, levers = piston_position(link, angles), None                     # (E-10)
    lo, hi = float(np.min(xs)), float(np.max(xs))
    if lo < -1e-9 or hi > h.stroke + 1e-9:
        raise n.get("hydraulics").get("stroke").error(
            f"the joint range [{joint.lower:.4g}, {joint.upper:.4g}] rad needs piston travel "
            f"[{lo:.4g}, {hi:.4g}] m, outside the stroke [0, {h.stroke:g}] m",
            "a stroke, x0 or joint limits such that 0 <= x <= stroke over the whole range")
    if levers is not None:
        worst, best = float(np.min(np.abs(levers))), float(np.max(np.abs(levers)))
        if worst < FOUR_BAR_LEVER_SHARE * best or np.any(np.sign(levers) != np.sign(levers[0])):
            raise n.get("geometry").error(
                f"the four-bar's lever J_x falls to {worst:.3g} m/rad (its largest {best:.3g}) in the joint range",
                f"a mechanism whose |J_x| stays above {FOUR_BAR_LEVER_SHARE:g} of its largest, with one sign")
        return
    qs = link.offset + link.sign * angles
    worst = float(np.min(np.abs(np.sin(qs))))
    if worst < 0.05:
        raise n.get("geometry").error(
            f"the lever J_x = -L1 L11 sin(q)/(x + x0) nearly vanishes in the joint range (|sin q| = {worst:.3g})",
            "a geometry with |sin q| >= 0.05 over the joint limits")
