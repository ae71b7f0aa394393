"""Plant parameters: everything the simulated machine is, gathered from a Spec plus overrides.

The spec describes the machine the controller is designed for (its nominal model). The plant may
differ: `plant_params_from_spec(spec, overrides)` starts from the spec's numbers and the plant
defaults (friction, contact, sensors, which the spec does not hold) and applies a plain dict of
overrides. Recognised keys (all optional; SI units; unknown keys are errors):

    {
      "payload_mass": 617.5,              # kg, the mass of the payload body in the plant
      "payload_body": "payload",          # which body that is (default: a body named "payload")
      "friction":   {"coulomb": 2000, "viscous": ..., "static": ..., "stribeck_velocity": ...,
                     "smoothing_velocity": ...},                           # every cylinder
      "hydraulics": {"beta": ..., "leakage": ..., "Va0": ..., "Vb0": ..., "p_supply": ...,
                     "p_return": ..., "pressure_margin": ..., "Aa": ..., "Ab": ..., "stroke": ...},
      "valve":      {"c": ... (all four edges), "cp1"/"cn1"/"cp2"/"cn2": ..., "spool_frequency": ...,
                     "spool_damping": ..., "transition_pressure": ...},
      "contact":    {"point": [0, -0.75, 0] or None, "normal": [0, 1, 0], "k": 1e6, "n": ...,
                     "damping": ..., "mu": ..., "slip_velocity": ...},
      "sensors":    {"piston_resolution": ..., "joint_resolution": ..., "pressure_full_scale": ...,
                     "pressure_noise": ..., "pressure_bandwidth": 50.0 (Hz, 0: no lag), "seed": 7},
      "stops":      {"frequency": 200, "damping": 0.7},   # the end stops of the joint limits and strokes
      "cylinders":  {"tilt_cylinder": {"friction": {...}, "hydraulics": {...}, "valve": {...}}},
      "motors":     {"slew_motor": {"friction": {...}, "hydraulics": {"displacement": ..., ...}, "valve": {...}}},
      "scale":      {"payload_mass": 1.3, "friction": 2.0, "valve": 0.8, "beta": 0.7}
    }

Each actuator's parameters are its kind's (vdcgen.plant.actuators: `params`), which names its
override groups and its section. Group keys (friction, hydraulics, valve) apply to every
cylinder; "cylinders" then applies per cylinder (by actuator name) on top, "motors" per hydraulic
motor (its friction at the shaft in N m, N m s/rad, rad/s; its hydraulics with `displacement`).
"scale" (PlantScale) multiplies what results, so a study varies the machine relative to its
nominal values without writing them again: the payload mass; the Coulomb, static and viscous
friction of every hydraulic actuator; the four edge coefficients of every valve; every bulk
modulus (ideal actuators have none of these: on them only payload_mass acts). The payload mass is
only carried here: the rigid-body builder sets the payload body's mass to `payload_mass` (scaling
its inertia by the same ratio keeps the radius of gyration).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field

from ..errors import shown
from ..spec.schema import Spec
from .actuators import KINDS, kind, passive
from .contact import ContactParams
from .overrides import apply, error, mapping, number
from .sensors import SensorParams
from .stops import StopParams


@dataclass(frozen=True)
class PlantScale:
    """Factors on the plant's values after the other overrides (module docstring); 1: as they are."""
    payload_mass: float = 1.0        # the payload body's mass
    friction: float = 1.0            # Coulomb, static and viscous friction of every hydraulic actuator
    valve: float = 1.0               # cp1, cn1, cp2, cn2 of every valve
    beta: float = 1.0                # the bulk modulus of every hydraulic actuator


@dataclass(frozen=True)
class PlantParams:
    spec_name: str
    actuators: tuple                            # every actuator's plant parameters (its kind's), in spec order
    contact: ContactParams
    sensors: SensorParams
    payload_body: str | None                    # body whose mass the plant may change
    payload_mass: float | None                  # its plant mass [kg] (nominal unless overridden)
    nominal_payload_mass: float | None
    overrides: str = "{}"                       # the applied overrides, as canonical JSON
    stops: StopParams = field(default_factory=StopParams)

    def actuator(self, name: str):
        """The actuator of this joint, or with this actuator name (None: none)."""
        return next((a for a in self.actuators if a.joint == name), None) or \
            next((a for a in self.actuators if a.name == name), None)


# ------------------------------------------------------------------ construction
def plant_params_from_spec(spec: Spec, overrides: dict | None = None) -> PlantParams:
    """The plant of `spec`, with `overrides` (format in the module docstring) applied."""
    ov = dict(mapping(overrides if overrides is not None else {}, "<overrides>"))
    sections = {k.SECTION: k for k in KINDS.values() if k.SECTION}
    known = {"payload_mass", "payload_body", "contact", "sensors", "stops", "scale", *sections,
             *(g for k in KINDS.values() for g in k.GROUPS)}
    for key in ov:
        if key not in known:
            raise error(key, "unknown key", "one of: " + ", ".join(sorted(known)))

    sensors = apply(SensorParams(), ov.get("sensors", {}), "sensors")
    contact = apply(ContactParams(), ov.get("contact", {}), "contact")
    scale = apply(PlantScale(), ov.get("scale", {}), "scale")
    stops = apply(StopParams(), ov.get("stops", {}), "stops")
    actuators = _actuators(spec, ov, sections, sensors, scale)

    body_names = {b.name for b in spec.bodies}
    payload_body = ov.get("payload_body", "payload" if "payload" in body_names else None)
    if payload_body is not None and payload_body not in body_names:
        raise error("payload_body", f"unknown body {shown(payload_body)}", "one of: " + ", ".join(sorted(body_names)))
    nominal = spec.body(payload_body).mass if payload_body is not None else None
    payload_mass = nominal
    if "payload_mass" in ov:
        if payload_body is None:
            raise error("payload_mass", "the spec has no body named 'payload'", "also give payload_body")
        payload_mass = number(ov["payload_mass"], "payload_mass", "payload_mass")
    if scale.payload_mass != 1.0:
        if payload_body is None:
            raise error("scale.payload_mass", "the spec has no body named 'payload'", "also give payload_body")
        payload_mass *= scale.payload_mass

    return PlantParams(spec.name, actuators, contact, sensors, payload_body,
                       payload_mass, nominal, json.dumps(ov, sort_keys=True, default=str), stops)


def _actuators(spec: Spec, ov: dict, sections: dict, sensors: SensorParams, scale: PlantScale) -> tuple:
    """Every actuator by its kind's `params`: the kind's group keys, then its own section's entry."""
    own = {name: mapping(ov.get(name, {}), name) for name in sections}
    out = []
    for j in (j for j in spec.joints if j.type != "fixed"):     # joint order
        a = spec.actuator_of(j.name)
        if a is None:                        # a moving joint without an actuator is passive
            out.append(passive.params_of_joint(j))
            continue
        k = kind(a)
        layers = [({g: ov[g] for g in k.GROUPS if g in ov}, "")]
        if k.SECTION and a.name in own[k.SECTION]:
            path = f"{k.SECTION}.{a.name}"
            layers.append((mapping(own[k.SECTION][a.name], path), path))
        out.append(k.params(a, j, sensors, layers, scale))
    for name, k in sections.items():
        names = {a.name for a in spec.actuators if kind(a) is k}
        for n in own[name]:
            if n not in names:
                raise error(f"{name}.{n}", f"unknown {k.NOUN}", "one of: " + ", ".join(sorted(names)))
    for factor in ("friction", "valve", "beta"):
        if getattr(scale, factor) != 1.0 and not any(factor in kind(a).SCALES for a in spec.actuators):
            raise error(f"scale.{factor}", "the spec has no hydraulic cylinder or motor for it to scale",
                        "scale.payload_mass only, for a machine of ideal actuators")
    return tuple(out)
