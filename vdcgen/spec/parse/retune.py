"""The `retune:` section: per runtime gain (a params block of vdcgen.controller.params) the range
that `vdcgen compile` verifies and the step enforces, absolute `[lo, hi]` or `{scale: [a, b]}`
about the spec's value. The entry counts and the spec's value inside an absolute range are checked
where the values are known (vdcgen.controller.params.retune_box)."""
from __future__ import annotations

from ...errors import shown
from .. import schema as S
from ..reader import Node

POSITIVE = ("D_d", "K_d", "Lambda_f", "Lambda_chi", "K", "filter_cutoff", "force_filter_cutoff",
            "force_rate_cutoff")   # > 0
# the others (rho, k_x, k_f, jacobian_damping) are >= 0


def gain_names(spec_parts: dict) -> list[str]:
    """The runtime gains of a spec, in params order: the blocks a `retune:` entry may name."""
    contact, imp = spec_parts["contact"], spec_parts["impedance"]
    names = ["D_d", "K_d"] + (["Lambda_f", "Lambda_chi"] if imp.gains == "explicit" else [])
    for s in spec_parts["subsystems"]:
        names += [f"{s.name}.K", f"{s.name}.rho"]
    for a in spec_parts["actuators"]:        # a hydraulic actuator's control has runtime gains
        names += [f"{a.joint}.{g}" for g in getattr(getattr(a, "control", None), "RUNTIME_GAINS", ())]
    names.append("filter_cutoff")
    if contact.force_filter is not None and contact.force_filter.type == "lowpass":
        names.append("force_filter_cutoff")
    return names + ["jacobian_damping"]


def retune(n: Node, spec_parts: dict) -> S.Retune:
    if spec_parts["impedance"] is None:
        raise n.error("needs an 'impedance' section", "the target impedance whose gains are retuned")
    names = gain_names(spec_parts)
    if isinstance(n.value, dict):
        for k in ("Lambda_f", "Lambda_chi"):
            if k in n.value and k not in names:
                raise n.get(k).error("is derived from D_d and K_d by Condition 1 (impedance.gains: condition_1)",
                                     "a range for D_d and K_d, or impedance.gains: explicit")
    n.mapping(names)
    return S.Retune(tuple((name, gain_range(node, name)) for name, node in n.entries()))


def gain_range(n: Node, gain: str) -> S.GainRange:
    expected = "[lo, hi] (each a number or one per entry) or {scale: [a, b]} about the spec's value"
    positive = gain.rsplit(".", 1)[-1] in POSITIVE
    if isinstance(n.value, dict):
        n.mapping(["scale"])
        s = n.get("scale")
        a, b = _ends(s, expected, positive=True)
        if any(x > 1.0 for x in a) or any(x < 1.0 for x in b):
            raise s.error(f"{shown(s.value)} does not contain 1", "[a, b] with 0 < a <= 1 <= b: the box holds the "
                          "spec's own value")
        return S.GainRange("scale", a, b)
    lo, hi = _ends(n, expected, positive=positive, nonnegative=not positive)
    return S.GainRange("absolute", lo, hi)


def _ends(n: Node, expected: str, **sign) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """[lo, hi], each a number or a list; lo <= hi entry by entry."""
    if not isinstance(n.value, list) or len(n.value) != 2:
        raise n.error(f"is {shown(n.value)}", expected)
    ends = [e.vector(**sign) if isinstance(e.value, list) else (e.number(**sign),) for e in n.items()]
    lo, hi = ends
    if len(lo) != len(hi) and 1 not in (len(lo), len(hi)):
        raise n.error(f"has {len(lo)} and {len(hi)} entries", "lo and hi of the same length (or one a number)")
    k = max(len(lo), len(hi))
    if any(a > b for a, b in zip(lo * k if len(lo) == 1 else lo, hi * k if len(hi) == 1 else hi)):
        raise n.error(f"{shown(n.value)} is not in order", "lo <= hi in every entry")
    return lo, hi
