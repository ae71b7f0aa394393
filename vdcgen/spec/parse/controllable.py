"""What a spec needs before `vdcgen compile` or `vdcgen export-fmu` can emit a controller of it.

A contact and an impedance section: without them there is no controller step to emit (the spec
is still a valid description of a machine, its dynamics and graph, so the parser accepts it). The
actuators a controller needs are the parser's rule, `tree.check_passive`: an actuator on every
moving joint between the base and {G}, unactuated (passive) joints only below {G}.
"""
from __future__ import annotations


def require_controller(spec, command: str = "vdcgen compile") -> None:
    """A SpecError at `contact` or `impedance` when the spec gives no controller to emit."""
    for key, expected in (("contact", "contact: {frame: ..., axes: [...]}"), ("impedance", "impedance: {D_d: ..., K_d: ...}")):
        if getattr(spec, key) is None:
            raise spec.error(key, f"the spec has no {key} section, so {command} has no controller step to "
                             "emit", expected)
