"""What a spec needs before a controller can be made of it (one place for each rule).

- `refuse_unactuated_joints`: every moving joint needs an actuator. The step commands every
  joint of the tree (the local control of every object and the backward recursion end in one
  command per joint, and `vdcgen simulate`'s plant drives each). Called by the parser, so that
  `validate` and every command refuse such a spec in one line. This is the one place the rule is
  written: a joint the controller may leave passive (e.g. distal to the contact frame {G}) is
  allowed by relaxing it here.
- `require_controller`: a contact and an impedance section, without which `vdcgen compile` and
  `vdcgen export-fmu` would emit no controller step. A spec without them is still a valid
  description of a machine (its dynamics and graph), so the parser accepts it.
"""
from __future__ import annotations


def refuse_unactuated_joints(spec) -> None:
    """A SpecError at `actuators` for the first moving joint without an actuator."""
    from .actuators import PARSERS
    for i, j in enumerate(spec.joints):
        if j.type != "fixed" and spec.actuator_of(j.name) is None:
            raise spec.error("actuators", f"joint '{j.name}' (joints[{i}], {j.type}) has no actuator; the "
                             "controller commands every moving joint and the simulated plant drives each",
                             f"an actuator on '{j.name}': {{name: ..., joint: {j.name}, type: "
                             f"{' | '.join(sorted(PARSERS))}}}")


def require_controller(spec, command: str = "vdcgen compile") -> None:
    """A SpecError at `contact` or `impedance` when the spec gives no controller to emit."""
    for key, expected in (("contact", "contact: {frame: ..., axes: [...]}"), ("impedance", "impedance: {D_d: ..., K_d: ...}")):
        if getattr(spec, key) is None:
            raise spec.error(key, f"the spec has no {key} section, so {command} has no controller step to "
                             "emit", expected)
