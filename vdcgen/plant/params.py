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
                     "pressure_noise": ..., "seed": 7},
      "stops":      {"frequency": 200, "damping": 0.7},   # the end stops of the joint limits and strokes
      "cylinders":  {"tilt_cylinder": {"friction": {...}, "hydraulics": {...}, "valve": {...}}},
      "scale":      {"payload_mass": 1.3, "friction": 2.0, "valve": 0.8, "beta": 0.7}
    }

Group keys apply to every cylinder; "cylinders" then applies per cylinder (by actuator name) on
top. "scale" (PlantScale) multiplies what results, so a study varies the machine relative to its
nominal values without writing them again: the payload mass; the Coulomb, static and viscous
friction of every cylinder; the four edge coefficients of every valve; every bulk modulus (ideal
actuators have none of these: on them only payload_mass acts). The payload mass is only carried
here: the rigid-body builder sets the payload body's mass to `payload_mass` (scaling its inertia by the same ratio keeps the radius of gyration).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from ..errors import SpecError, shown
from ..guards import MAX_MAGNITUDE, magnitude_problem
from ..spec.schema import Spec
from .chambers import ChamberParams
from .contact import ContactParams
from .friction import PlantFriction
from .ideal_actuator import IdealParams
from .linkage import CylinderMounts, mounts_from_geometry, prismatic_mounts
from .sensors import SensorParams, encoder_step
from .stops import StopParams
from .valve import ValveParams

_SOURCE = "plant overrides"
_GROUPS = ("friction", "hydraulics", "valve")
_POSITIVE = {"smoothing_velocity", "stribeck_velocity", "slip_velocity", "beta", "Va0", "Vb0",
             "Aa", "Ab", "stroke", "spool_frequency", "spool_damping", "transition_pressure",
             "pressure_full_scale", "p_supply", "k", "n", "piston_resolution", "joint_resolution", "payload_mass",
             "frequency", "valve"}
_VECTORS = {"point", "normal"}


@dataclass(frozen=True)
class CylinderParams:
    """One hydraulic cylinder of the plant."""
    name: str
    joint: str
    linkage: CylinderMounts          # the pins of the cylinder (E-38)
    chambers: ChamberParams
    valve: ValveParams
    friction: PlantFriction = field(default_factory=PlantFriction)
    encoder_step: float = 0.0        # joint-angle quantum [rad] (or m, prismatic); 0: ideal


@dataclass(frozen=True)
class PlantScale:
    """Factors on the plant's values after the other overrides (module docstring); 1: as they are."""
    payload_mass: float = 1.0        # the payload body's mass
    friction: float = 1.0            # Coulomb, static and viscous friction of every cylinder
    valve: float = 1.0               # cp1, cn1, cp2, cn2 of every valve
    beta: float = 1.0                # the bulk modulus of every cylinder

    def cylinder(self, c: CylinderParams) -> CylinderParams:
        f, v = c.friction, c.valve
        friction = replace(f, coulomb=f.coulomb * self.friction, static=f.static * self.friction,
                           viscous=f.viscous * self.friction)
        valve = replace(v, cp1=v.cp1 * self.valve, cn1=v.cn1 * self.valve, cp2=v.cp2 * self.valve,
                        cn2=v.cn2 * self.valve)
        return replace(c, friction=friction, valve=valve, chambers=replace(c.chambers, beta=c.chambers.beta * self.beta))


@dataclass(frozen=True)
class PlantParams:
    spec_name: str
    cylinders: tuple[CylinderParams, ...]
    ideals: tuple[IdealParams, ...]             # the ideal actuators (torque or force sources)
    contact: ContactParams
    sensors: SensorParams
    payload_body: str | None                    # body whose mass the plant may change
    payload_mass: float | None                  # its plant mass [kg] (nominal unless overridden)
    nominal_payload_mass: float | None
    overrides: str = "{}"                       # the applied overrides, as canonical JSON
    stops: StopParams = field(default_factory=StopParams)

    def actuator(self, joint: str):
        """The cylinder or ideal actuator of this joint (None: unactuated)."""
        return next((a for a in (*self.cylinders, *self.ideals) if a.joint == joint), None)

    def cylinder(self, name: str) -> CylinderParams:
        """The cylinder with this actuator name or joint name."""
        for c in self.cylinders:
            if name in (c.name, c.joint):
                return c
        raise KeyError(name)


# ------------------------------------------------------------------ overrides
def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _error(path: str, problem: str, expected: str | None = None) -> SpecError:
    return SpecError(_SOURCE, path, problem, expected)


def _mapping(value: Any, path: str) -> dict:
    if not isinstance(value, dict):
        raise _error(path, f"is {shown(value)}", "a mapping")
    return value


def _number(value: Any, path: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _error(path, f"is {shown(value)}", "a finite number")
    if magnitude_problem(value):
        raise _error(path, magnitude_problem(value), f"a number within ±{MAX_MAGNITUDE:g}")
    if key in _POSITIVE and value <= 0:
        raise _error(path, f"is {value:g}", "a positive number")
    if key not in _POSITIVE and value < 0:
        raise _error(path, f"is {value:g}", "a non-negative number")
    return float(value)


def _apply(obj, d: Any, path: str, aliases: dict[str, tuple[str, ...]] | None = None):
    """dataclasses.replace(obj, **d) after checking keys and values."""
    d = _mapping(d, path)
    aliases = aliases or {}
    names = [f.name for f in fields(obj)]
    changes: dict[str, Any] = {}
    for key, value in d.items():
        p = _join(path, key)
        if key in aliases:
            for target in aliases[key]:
                changes[target] = _number(value, p, key)
        elif key not in names:
            raise _error(p, "unknown key", "one of: " + ", ".join(sorted([*names, *aliases])))
        elif key in _VECTORS:
            changes[key] = _vector(value, p, key)
        elif key == "seed":
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise _error(p, f"is {shown(value)}", "a non-negative integer")
            changes[key] = value
        else:
            changes[key] = _number(value, p, key)
    return replace(obj, **changes)


def _vector(value: Any, path: str, key: str):
    """A 3-vector of finite numbers (`point` may be None: no surface); `normal` is made unit."""
    if value is None and key == "point":
        return None
    ok = isinstance(value, (list, tuple)) and len(value) == 3 and all(
        not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) for v in value)
    if not ok:
        raise _error(path, f"is {shown(value)}", "three finite numbers" + (" or null" if key == "point" else ""))
    v = tuple(float(x) for x in value)
    if key == "normal":
        norm = math.sqrt(sum(x * x for x in v))
        if norm < 1e-9:
            raise _error(path, f"is {shown(value)}", "a non-zero normal")
        v = tuple(x / norm for x in v)
    return v


def _cylinder_overrides(c: CylinderParams, d: dict, path: str) -> CylinderParams:
    for key in d:
        if key not in _GROUPS:
            raise _error(_join(path, key), "unknown key", "one of: " + ", ".join(_GROUPS))
    friction = _apply(c.friction, d.get("friction", {}), _join(path, "friction"))
    chambers = _apply(c.chambers, d.get("hydraulics", {}), _join(path, "hydraulics"))
    if chambers.p_return >= chambers.p_supply:
        raise _error(_join(path, "hydraulics"), f"p_return {chambers.p_return:g} Pa is not below "
                     f"p_supply {chambers.p_supply:g} Pa", "p_return < p_supply")
    valve = _apply(c.valve, d.get("valve", {}), _join(path, "valve"), {"c": ("cp1", "cn1", "cp2", "cn2")})
    return replace(c, friction=friction, chambers=chambers, valve=valve)


# ------------------------------------------------------------------ construction
def plant_params_from_spec(spec: Spec, overrides: dict | None = None) -> PlantParams:
    """The plant of `spec`, with `overrides` (format in the module docstring) applied."""
    ov = dict(_mapping(overrides if overrides is not None else {}, "<overrides>"))
    known = {"payload_mass", "payload_body", "contact", "sensors", "cylinders", "stops", "scale", *_GROUPS}
    for key in ov:
        if key not in known:
            raise _error(key, "unknown key", "one of: " + ", ".join(sorted(known)))

    sensors = _apply(SensorParams(), ov.get("sensors", {}), "sensors")
    contact = _apply(ContactParams(), ov.get("contact", {}), "contact")
    scale = _apply(PlantScale(), ov.get("scale", {}), "scale")
    stops = _apply(StopParams(), ov.get("stops", {}), "stops")

    group = {k: ov[k] for k in _GROUPS if k in ov}
    per_cyl = _mapping(ov.get("cylinders", {}), "cylinders")
    cylinders, ideal = [], []
    for a in spec.actuators:
        joint = spec.joint(a.joint)
        if a.type != "hydraulic_cylinder":
            step = sensors.joint_resolution if joint.type == "revolute" else sensors.piston_resolution
            ideal.append(IdealParams(a.name, a.joint, a.effort_limit, a.time_constant, step))
            continue
        linkage = mounts_from_geometry(a.geometry, joint.axis) if joint.type == "revolute" else prismatic_mounts()
        c = CylinderParams(a.name, a.joint, linkage, ChamberParams.from_spec(a.hydraulics),
                           ValveParams.from_spec(a.hydraulics.valve))
        c = _cylinder_overrides(c, group, "")  # group keys: path without a cylinder prefix
        if a.name in per_cyl:
            c = _cylinder_overrides(c, _mapping(per_cyl[a.name], f"cylinders.{a.name}"), f"cylinders.{a.name}")
        step = 0.0
        if joint.lower is not None and joint.upper is not None:
            step = encoder_step(linkage, joint.lower, joint.upper, sensors.piston_resolution)
        cylinders.append(replace(scale.cylinder(c), encoder_step=step))
    names = {a.name for a in spec.actuators if a.type == "hydraulic_cylinder"}
    for name in ("friction", "valve", "beta"):
        if getattr(scale, name) != 1.0 and not names:
            raise _error(f"scale.{name}", "the spec has no hydraulic cylinder for it to scale",
                         "scale.payload_mass only, for a machine of ideal actuators")
    for name in per_cyl:
        if name not in names:
            raise _error(f"cylinders.{name}", "unknown cylinder", "one of: " + ", ".join(sorted(names)))

    body_names = {b.name for b in spec.bodies}
    payload_body = ov.get("payload_body", "payload" if "payload" in body_names else None)
    if payload_body is not None and payload_body not in body_names:
        raise _error("payload_body", f"unknown body {shown(payload_body)}", "one of: " + ", ".join(sorted(body_names)))
    nominal = spec.body(payload_body).mass if payload_body is not None else None
    payload_mass = nominal
    if "payload_mass" in ov:
        if payload_body is None:
            raise _error("payload_mass", "the spec has no body named 'payload'", "also give payload_body")
        payload_mass = _number(ov["payload_mass"], "payload_mass", "payload_mass")
    if scale.payload_mass != 1.0:
        if payload_body is None:
            raise _error("scale.payload_mass", "the spec has no body named 'payload'", "also give payload_body")
        payload_mass *= scale.payload_mass

    return PlantParams(spec.name, tuple(cylinders), tuple(ideal), contact, sensors, payload_body,
                       payload_mass, nominal, json.dumps(ov, sort_keys=True, default=str), stops)
