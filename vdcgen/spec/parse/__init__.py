"""Parse and validate a spec file into a frozen `Spec`. Every error names file, key path and line.

One module per section: tree (bodies, joints, frames), actuators (ideal and hydraulic, with the
cylinder's geometry and hydraulics), subsystems, control (contact, impedance, control); common
holds what they share. The defaults of optional keys live in vdcgen.spec.schema.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

from ...guards import read_text
from .. import schema as S
from ..reader import Node, key_lines
from ..schema import default
from ..yaml_loader import load_yaml
from . import actuators as _actuators
from . import control as _control
from . import emit as _emit
from . import retune as _retune
from . import tree as _tree
from .common import BASE, c_name, parts, unique
from .subsystems import subsystems as _subsystems

__all__ = ["BASE", "TOP_KEYS", "load_spec", "parse_spec", "parse_spec_data"]

# the controller's sample time: at most 0.1 s (10 Hz, far below what a manipulator's valves and the
# step's derivative filters need, and a Nyquist frequency above the simulator's 2 Hz oscillation
# band, vdcgen.sim.oscillation); at least 1 µs (the simulator's smallest plant step)
MIN_SAMPLE_TIME, MAX_SAMPLE_TIME = 1e-6, 0.1
TOP_KEYS = ["name", "gravity", "sample_time", "bodies", "joints", "actuators", "frames",
            "subsystems", "contact", "impedance", "control", "retune", "emit"]


def load_spec(path: str | Path, load=None) -> S.Spec:
    """The spec in the file at `path`; `load(text, file)` → its YAML tree (default `load_yaml`; a
    caller that reads the tree again passes its cached loader)."""
    path = Path(path)
    text, raw = read_text(path, "a YAML spec")
    return parse_spec_data((load or load_yaml)(text, str(path)), str(path), default_name=path.stem,
                           sha256=hashlib.sha256(raw).hexdigest())


def parse_spec(text: str, file: str | None = None, default_name: str = "robot",
               sha256: str = "") -> S.Spec:
    return parse_spec_data(load_yaml(text, file), file, default_name, sha256)


def parse_spec_data(data, file: str | None = None, default_name: str = "robot", sha256: str = "") -> S.Spec:
    """A spec from YAML data as `load_yaml` returns it (LineDict/LineList carry the lines)."""
    root = Node(data, "", file, 1)
    if data is None:
        raise root.error("the file is empty", "a YAML mapping with keys " + ", ".join(TOP_KEYS[:5]) + ", ...")
    root.mapping(TOP_KEYS)
    name = root.get("name").name() if root.has("name") else c_name(default_name)
    gravity = root.get("gravity", default(S.Spec, "gravity")).vector(3, unit="m/s²")
    ts = root.get("sample_time").number(positive=True, unit="s", lo=MIN_SAMPLE_TIME, hi=MAX_SAMPLE_TIME)

    bodies = tuple(_tree.body(n) for n in parts(root.get("bodies")))
    if not bodies:
        raise root.get("bodies").error("is empty", "at least one body")
    unique(root.get("bodies"), [b.name for b in bodies], reserved={BASE})
    joints = tuple(_tree.joint(n) for n in parts(root.get("joints")))
    unique(root.get("joints"), [j.name for j in joints])
    _tree.check_tree(root, bodies, joints)

    frames_node = root.get("frames", [])
    frames = tuple(_tree.frame(n, bodies) for n in parts(frames_node))
    unique(frames_node, [f.name for f in frames], reserved={b.name for b in bodies} | {BASE})

    actuators = _actuators.actuators(root.get("actuators", []), joints)

    subsystems = _subsystems(root.get("subsystems", []), bodies, joints)
    contact = _control.contact(root.get("contact"), frames, actuators, joints) if root.has("contact") else None
    if root.has("impedance") and contact is None:
        raise root.get("impedance").error("needs a 'contact' section", "a contact frame and axes")
    impedance = _control.impedance(root.get("impedance"), contact) if root.has("impedance") else None
    _tree.check_passive(root, joints, actuators, frames, contact, bodies)
    moving = [j.name for j in joints if j.type != "fixed"]
    controlled = [j for j in moving if j in {a.joint for a in actuators}] or moving   # passive joints aside
    control = _control.control(root.get("control", {}), subsystems, len(controlled))
    if control.joint_sensors == "pistons":
        _actuators.check_piston_readings(root.get("control").get("joint_sensors"), actuators)
    retune = (_retune.retune(root.get("retune"), {"contact": contact, "impedance": impedance, "subsystems": subsystems,
                                                  "actuators": actuators})
              if root.has("retune") else default(S.Spec, "retune"))
    return S.Spec(name=name, file=file, gravity=gravity, sample_time=ts, bodies=bodies,
                  joints=joints, actuators=actuators, frames=frames, subsystems=subsystems,
                  contact=contact, impedance=impedance, control=control, retune=retune,
                  emit=_emit.emit(root.get("emit")) if root.has("emit") else default(S.Spec, "emit"), source_sha256=sha256,
                  lines=key_lines(data))
