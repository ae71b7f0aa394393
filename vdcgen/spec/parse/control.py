"""The task sections: contact (P-14), the target impedance (P-30) with the gains of (P-31), and
the control section (local control (P-22), (P-25), θ bounds (P-3), redundancy (E-23))."""
from __future__ import annotations

from ...errors import shown
from .. import schema as S
from ..reader import Node, did_you_mean
from ..schema import default
from .common import check_spd, unknown

AXES = ("x", "y", "z", "rx", "ry", "rz")   # linear, then rotational task axes (about base x, y, z)
NO_FILTER = "none"          # force_filter: none (also null or 0): no low-pass on the contact force


def contact(n: Node, frames, actuators, joints) -> S.Contact:
    n.mapping(["frame", "axes", "force", "force_filter", "stiffness_range", "touch_frame", "dither"])
    frame = n.get("frame").name()
    if frame not in {f.name for f in frames}:
        raise unknown(n.get("frame"), "frame", frame, {f.name for f in frames})
    touch = n.get("touch_frame").name() if n.has("touch_frame") else None
    if touch is not None and touch not in {f.name for f in frames}:
        raise unknown(n.get("touch_frame"), "frame", touch, {f.name for f in frames})
    axes_node = n.get("axes", default(S.Contact, "axes"))
    axes = tuple(a.string(AXES) for a in axes_node.items())
    if not axes or len(set(axes)) != len(axes):
        raise axes_node.error(f"{shown(list(axes))} is not a set of distinct axes",
                              "distinct axes among x, y, z, rx, ry, rz")
    force = n.get("force", default(S.Contact, "force")).string(S.Contact.FORCES)
    cutoff = force_filter(n.get("force_filter", default(S.Contact, "force_filter")))
    if force.startswith("estimated"):
        bare = [a.joint for a in actuators if not a.pressures]      # passive joints carry no actuator
        if bare:
            raise n.get("force").error(
                f"'{force}' needs chamber pressures, but joints {', '.join(bare)} have no hydraulic actuator",
                "force: measured, or a hydraulic actuator (cylinder or motor) on every moving joint")
    if force == "estimated_friction" and all(a.startswith("r") for a in axes):
        raise n.get("force").error(f"'{force}' dithers the tool along a linear task axis, but axes {shown(list(axes))} "
                                   "has none", "an axis x, y or z among contact.axes, or another force (E-63)")
    return S.Contact(frame, axes, force, cutoff, stiffness_range(
        n.get("stiffness_range", default(S.Contact, "stiffness_range"))), touch,
        dither(n.get("dither"), axes) if n.has("dither") else S.Dither())


def dither(n: Node, axes) -> S.Dither:
    """{amplitude, period_samples, axis}: the valve dither of force: estimated_friction (E-63)."""
    n.mapping(["amplitude", "period_samples", "axis", "speed"])
    linear = [a for a in axes if not a.startswith("r")]
    axis = n.get("axis").string(linear) if n.has("axis") else None
    a = n.get("amplitude", default(S.Dither, "amplitude")).number(positive=True, hi=S.Dither.AMPLITUDE_MAX)
    p = n.get("period_samples", default(S.Dither, "period_samples"))
    N = p.number(lo=4, hi=1000, unit="samples")
    if N != int(N):
        raise p.error(f"is {N:g}", "a whole number of samples from 4 to 1000 (the dither's period N Ts)")
    speed = n.get("speed", default(S.Dither, "speed")).number(positive=True, unit="m/s")
    return S.Dither(a, int(N), axis, speed)


def stiffness_range(n: Node) -> tuple[float, float]:
    """[k_min, k_max], N/m: the contact stiffnesses the design is for (plausibility of the force
    rate, the verified retune box)."""
    k = n.vector(2, positive=True, unit="N/m")
    if k[0] > k[1]:
        raise n.error(f"{shown(list(k))} is not in order", "[k_min, k_max] with 0 < k_min <= k_max")
    return k


def force_filter(n: Node) -> S.ForceFilter | None:
    """The force filter: a cutoff in Hz (a first-order low-pass (E-25)), a mapping
    {cutoff, type: lowpass | ramp, damping} ((E-25) or (E-30)), or None for none / null / 0."""
    if isinstance(n.value, dict):
        n.mapping(["cutoff", "type", "damping"])
        return S.ForceFilter(cutoff=n.get("cutoff").number(positive=True, unit="Hz"),
                             type=n.get("type", default(S.ForceFilter, "type")).string(["lowpass", "ramp"]),
                             damping=n.get("damping", default(S.ForceFilter, "damping")).number(positive=True))
    expected = f"a positive number of Hz, a mapping {{cutoff, type, damping}}, or {NO_FILTER} (also null or 0) for no filter"
    if n.value is None or n.value == NO_FILTER:
        return None
    if isinstance(n.value, bool) or not n.is_number():
        hint = (f"YAML reads off / no / false as a boolean: write {NO_FILTER}" if n.value is False else
                did_you_mean(n.value, [NO_FILTER]) if isinstance(n.value, str) else None)
        raise n.error(f"{shown(n.value)} is not allowed", expected, hint)
    fc = n.number(unit="Hz")
    if fc < 0:
        raise n.error(f"must be > 0, got {fc:g}", expected)
    return S.ForceFilter(fc) if fc > 0 else None


def impedance(n: Node, contact: S.Contact | None) -> S.Impedance:
    n.mapping(["D_d", "K_d", "f_d", "gains", "Lambda_f", "Lambda_chi"])
    dim = len(contact.axes) if contact else 2
    D = n.get("D_d").matrix(dim, unit="N s/m")
    K = n.get("K_d").matrix(dim, unit="N/m")
    for key, M in (("D_d", D), ("K_d", K)):
        check_spd(n.get(key), M, "a symmetric positive-definite matrix (diagonal in the paper)")
    fd = n.get("f_d", [S.Impedance.F_D_PER_AXIS] * dim).vector(dim, unit="N")
    gains = n.get("gains", default(S.Impedance, "gains")).string(["condition_1", "explicit"])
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


def object_control(n: Node, base: S.ObjectControl | None) -> S.ObjectControl:
    """One object's local control; `base` is the `default` entry (None while reading it)."""
    n.mapping(["K", "rho", "lower", "upper", "bandwidth"])
    if n.has("K") and n.has("bandwidth"):
        raise n.get("bandwidth").error("is given together with 'K'", "either K or bandwidth (K_A = bandwidth · M_A)")
    if base is None and not n.has("K"):
        K = default(S.ObjectControl, "K")
    else:
        K = n.get("K").matrix(6) if n.has("K") else base.K
    check_spd(n.get("K"), K, "a symmetric positive-definite 6x6 K_A (P-22)")
    if n.has("bandwidth"):
        bandwidth = n.get("bandwidth").number(positive=True, unit="1/s")
    else:
        bandwidth = None if (base is None or n.has("K")) else base.bandwidth
    if n.has("rho"):
        r = n.get("rho")
        rho = (r.number(positive=True),) * 13 if r.is_number() else r.vector(13, positive=True)
    else:
        rho = base.rho if base else default(S.ObjectControl, "rho")
    lower = n.get("lower").vector(13) if n.has("lower") else None
    upper = n.get("upper").vector(13) if n.has("upper") else None
    if (lower is None) != (upper is None):
        raise n.error("gives only one of 'lower' and 'upper'", "both θ bounds or neither")
    if lower is not None and any(lo > hi for lo, hi in zip(lower, upper)):
        raise n.get("upper").error("has an entry below 'lower'", "lower <= upper for each of the 13 parameters")
    return S.ObjectControl(K, rho, lower, upper, bandwidth)


def redundancy(n: Node, n_joints: int) -> S.Redundancy:
    n.mapping(["weights", "null_space_gain", "posture"])
    return S.Redundancy(weights=n.get("weights", [S.Redundancy.WEIGHT_PER_JOINT] * n_joints).vector(
                            n_joints, positive=True),
                        null_space_gain=n.get("null_space_gain").number(nonnegative=True, unit="1/s"),
                        posture=n.get("posture").vector(n_joints, unit="rad or m"))


def control(n: Node, subsystems, n_joints: int) -> S.Control:
    n.mapping(["default", "objects", "theta_bounds", "derivative", "filter_cutoff",
               "jacobian_damping", "joint_velocity", "joint_sensors", "redundancy", "supervision"])
    base = object_control(n.get("default", {}), None)
    objects = []
    on = n.get("objects", {})
    for name, sub in on.entries():
        if name not in {s.name for s in subsystems}:
            raise unknown(sub, "subsystem", name, {s.name for s in subsystems})
        objects.append((name, object_control(sub, base)))
    bn = n.get("theta_bounds", {}).mapping(["relative", "absolute"])
    bounds = S.ThetaBounds(bn.get("relative", default(S.ThetaBounds, "relative")).number(nonnegative=True),
                           bn.get("absolute", default(S.ThetaBounds, "absolute")).number(nonnegative=True))

    def key(k: str) -> Node:
        return n.get(k, default(S.Control, k))
    return S.Control(default=base, objects=tuple(objects), bounds=bounds,
                     derivative=key("derivative").string(["analytic", "filtered"]),
                     filter_cutoff=key("filter_cutoff").number(positive=True, unit="Hz"),
                     jacobian_damping=key("jacobian_damping").number(nonnegative=True),
                     joint_velocity=key("joint_velocity").string(["measured", "estimated"]),
                     joint_sensors=key("joint_sensors").string(["angles", "pistons"]),
                     redundancy=redundancy(n.get("redundancy"), n_joints) if n.has("redundancy") else None,
                     supervision=supervision(n.get("supervision", {})))


def supervision(n: Node) -> S.Supervision:
    """Glitch holding, recovery ramp and gain blending (E-44)-(E-46)."""
    n.mapping(["hold_samples", "recovery_time", "blend_time"])

    def key(k: str) -> Node:
        return n.get(k, default(S.Supervision, k))
    hold = key("hold_samples").number(nonnegative=True, unit="samples")
    if hold != int(hold) or hold > 1e6:
        raise key("hold_samples").error(f"{hold:g} is not a whole number of samples up to 1e6",
                                        "a whole number >= 0 (0: every bad sample faults)")
    return S.Supervision(hold_samples=int(hold),
                         recovery_time=key("recovery_time").number(nonnegative=True, unit="s"),
                         blend_time=key("blend_time").number(nonnegative=True, unit="s"))
