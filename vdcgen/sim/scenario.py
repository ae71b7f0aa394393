"""Simulation scenarios: YAML files in specs/scenarios/ (the paper's experiments, reference-rig.md),
and in specs/scenarios/<spec>/ for the scenarios of one spec (found first for that spec).

Format (SI units; every key but `name` and `path` optional):

    name: collision-1s
    description: free text
    start: [2.0, -0.5]          # χ at t = 0 on the spec's task axes (x, y, z in m; rx, ry, rz: the
                                # rotation vector of the orientation, rad); the plant starts at rest there
    duration: 3.0               # simulated time [s]; default: the path's length + 1 s
    path:                       # quintic (rest-to-rest) segments of the desired χ_d (vdcgen.sim.path)
      - {duration: 1.0, to: [2.0, -1.0]}      # absolute target, or
      - {duration: 3.0, delta: [0.5, 0.0]}    # a displacement (a rotation about the base axes), or
      - {duration: 1.0}                       # a hold
      - {duration: 1.0, f_d: [0.0, -500.0]}   # any segment: Gf_d at its end (P-21), along the quintic
    # or a joint-space path, a Fourier series per controlled joint (vdcgen.sim.joint_path, vdcgen excite):
    # path: {joints: {period: 10.0, cycles: 1, q0: [...], a: [[...], ...], b: [[...], ...]}}
    repeat: 1                   # the path is driven this many times in a row (soak)
    surface: -0.75              # a horizontal plane at this height along −gravity [m]; null: free space
    plane: {point: [0, 0, 0.1], normal: [0, 0, 1]}   # or a plane of any orientation (not both)
    contact: {k: 3.0e5, n: 1.0, damping: 1.5, mu: 0.3, slip_velocity: 1.0e-3}
    force: spec                 # spec | measured | estimated | estimated_dynamic | estimated_friction: how the controller gets Gf
    noise: true                 # pressure-transmitter noise (encoder quantisation is always on)
    seed: 0                     # noise seed
    plant: {payload_mass: 475}  # plant overrides, vdcgen.plant.params format (not contact, nor
                                # sensors.seed/pressure_noise: the keys seed and noise set them)
    spec_overrides: {}          # nested mapping merged into the controller spec (e.g. gains)
    substep: 2.5e-4             # plant integration step [s]
    integrator: rk4             # the plant's scheme: rk4 (explicit, order 4) | ros2 (linearly implicit,
                                # L-stable, order 2: stiff friction and passive joints; docs/simulation.md)
    force_window_delay: 0.5     # (P-40) deviation is measured from this long after first contact
    delay: 1                    # computation delay [samples]: u computed from the samples at t_k
                                # acts from t_{k+delay} (the real controller's one-sample latency)
    sensor_faults: [{at: 4.5, samples: 5, signal: pa, index: 0, value: .nan}]   # vdcgen.sim.injection
    retune: [{at: 4.5, params: {K_d: {scale: [1, 10]}}}]                         # vdcgen.sim.injection

A named scenario is `<name>` (specs/scenarios/<spec>/<name>.yaml, then specs/scenarios/<name>.yaml)
or `<set>/<name>` (the same, one folder down: specs/scenarios/faults/glitch-force.yaml); names are
letters, digits, `-` and `_`. The folders of a set are not a spec's own folder, and `vdcgen demo`
runs only the top-level scenarios.

Errors are vdcgen.errors.SpecError with file, key path, problem, expectation and line. Besides the
input limits of vdcgen.guards (shared with specs and URDFs), a scenario is bounded in what it asks
the simulator to do: `repeat` <= MAX_REPEAT, at most MAX_SEGMENTS path segments in all, a path and
a `duration` of at most MAX_DURATION s, `substep` >= MIN_SUBSTEP s, `name` and `description` of
bounded length; `vdcgen.sim.loop` adds the sample and plant-step budgets, which need the spec's Ts.
"""
from __future__ import annotations

import bisect
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import SpecError, shown
from ..guards import MAX_NAME_CHARS, read_text
from ..plant.contact import horizontal
from ..plant.integrator import INTEGRATORS
from ..resources import SCENARIOS_DIR
from ..spec.reader import Node, did_you_mean, key_lines, line_at
from ..spec.schema import Contact
from ..spec.yaml_loader import load_yaml
from . import injection, joint_path, path as task_path
from .path import Segment

MAX_REPEAT = 1000            # times the path is driven
MAX_SEGMENTS = 10_000        # path segments after `repeat`
MAX_DURATION = 600.0         # s simulated (the time series is kept in memory)
MIN_SUBSTEP = 1e-6           # s, plant integration step
MAX_DESCRIPTION = 1000       # characters

SCENARIO_DIR = SCENARIOS_DIR          # the named scenarios (vdcgen.resources)
KEYS = ["name", "description", "start", "duration", "path", "repeat", "surface", "plane", "contact", "force",
        "noise", "seed", "plant", "spec_overrides", "substep", "force_window_delay", "delay", "sensor_faults",
        "retune", "integrator"]
CONTACT_KEYS = ["k", "n", "damping", "mu", "slip_velocity"]
MAX_TASK = 6                 # components of a task vector


@dataclass(frozen=True)
class Plane:
    """The contact plane of a run: through `point`, with the unit `normal` out of the surface."""
    point: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    start: tuple
    duration: float
    segments: tuple
    surface: float | None
    contact: dict
    force: str
    noise: bool
    seed: int
    plant: dict
    spec_overrides: dict
    substep: float
    force_window_delay: float
    delay: int = 1
    file: str | None = None
    extra: dict = field(default_factory=dict)
    lines: dict = field(default_factory=dict, compare=False, repr=False)   # key path -> line
    steps: tuple = ()                  # the path as written: (duration, 'to' | 'delta' | 'hold', vector)
    plane_spec: dict | None = None     # `plane` as written
    axes: tuple | None = None          # the task axes the path is bound to (None: every component linear)
    gravity: tuple = (0.0, -9.81, 0.0)  # of the spec it is bound to (orients `surface`)
    sensor_faults: tuple = ()          # vdcgen.sim.injection.SensorFault, as written
    retunes: tuple = ()                # vdcgen.sim.injection.Retune, as written
    integrator: str = "rk4"            # the plant's substep scheme (vdcgen.plant.integrator)
    joint_path: joint_path.FourierPath | None = None   # `path: {joints: ...}` instead of segments
    reference: joint_path.TaskReference | None = field(default=None, compare=False, repr=False)  # bound to a plant

    def bind(self, axes, gravity, f_d=None) -> "Scenario":
        """This scenario on a spec's task axes and gravity: the path with rotations on SO(3)
        (vdcgen.sim.path), the force path from the spec's f_d, and the plane of `surface`
        against gravity."""
        import dataclasses
        return dataclasses.replace(self, axes=tuple(axes), gravity=tuple(gravity),
                                   segments=build_segments(self.start, self.steps, tuple(axes), f_d))

    def desired_force(self, t: float, default):
        """Gf_d at time t: the force path, or `default` (the spec's f_d) without one."""
        i = bisect.bisect_right(self._ends, t)
        if not self.segments or self.segments[0].f0 is None:
            return np.asarray(default, float)
        if i < len(self.segments):
            s = self.segments[i]
            return task_path.force(s, max(t - s.t0, 0.0) / s.duration)
        return self.segments[-1].f1.copy()

    @property
    def plane(self) -> Plane | None:
        """The contact plane (None: free space)."""
        if self.plane_spec is not None:
            n = np.asarray(self.plane_spec["normal"], float)
            return Plane(np.asarray(self.plane_spec["point"], float), n / np.linalg.norm(n))
        if self.surface is None:
            return None
        p, n = horizontal(self.surface, self.gravity)
        return Plane(np.array(p), np.array(n))

    def error(self, path: str, problem: str, expected: str | None = None, hint: str | None = None) -> SpecError:
        """A SpecError at `path` of this scenario file (`plant.payload_mass`, `spec_overrides.…`)."""
        return SpecError(self.file, path, problem, expected, line_at(self.lines, path), hint)

    # ------------------------------------------------------------ desired path
    @cached_property
    def _ends(self) -> list[float]:
        return [s.t0 + s.duration for s in self.segments]

    def bind_plant(self, plant, q_rest) -> "Scenario":
        """A joint path's task reference through `plant`'s kinematics (vdcgen.sim.joint_path), the
        passive joints at q_rest; a scenario of segments as it is."""
        if self.joint_path is None:
            return self
        import dataclasses
        return dataclasses.replace(self, reference=joint_path.TaskReference(self.joint_path, plant, q_rest, self.axes))

    def _joint_reference(self, t):
        if self.reference is None:
            raise RuntimeError("a joint-space path is sampled once bound to a plant (Scenario.bind_plant)")
        return self.reference.series(t)

    def desired(self, t: float):
        """χ_d, χ̇_d, χ̈_d at time t (quintic rest-to-rest segments, held after the last)."""
        if self.joint_path is not None:
            return tuple(v[0] for v in self._joint_reference([t]))
        i = bisect.bisect_right(self._ends, t)       # the first segment that ends after t
        if i < len(self.segments):
            s = self.segments[i]
            return task_path.sample(self.axes, s, max(t - s.t0, 0.0) / s.duration)
        end = self.segments[-1].end if self.segments else np.asarray(self.start, float)
        return end.copy(), np.zeros(len(end)), np.zeros(len(end))

    def _segment_taus(self, t: np.ndarray):
        """Per segment, the indices of the times `t` on it and their τ (as `desired` picks them)."""
        t = np.asarray(t, float)
        seg_of = np.searchsorted(np.asarray(self._ends, float), t, side="right")   # = bisect_right per t
        for i, s in enumerate(self.segments):
            on = np.flatnonzero(seg_of == i)
            if len(on):
                yield s, on, np.maximum(t[on] - s.t0, 0.0) / s.duration
        yield None, np.flatnonzero(seg_of >= len(self.segments)), None

    def desired_series(self, t: np.ndarray):
        """`desired` at every time of `t` → χ_d, χ̇_d, χ̈_d of shape (len(t), m), equal to it to
        the last bit (vdcgen.sim.path.sample_series); the loop samples the run's path once."""
        if self.joint_path is not None:
            return self._joint_reference(t)
        m = len(self.segments[-1].end if self.segments else self.start)
        out = tuple(np.zeros((len(t), m)) for _ in range(3))
        for s, on, tau in self._segment_taus(t):
            if s is None:
                out[0][on] = self.segments[-1].end if self.segments else np.asarray(self.start, float)
                continue
            for o, v in zip(out, task_path.sample_series(self.axes, s, tau)):
                o[on] = v
        return out

    def desired_force_series(self, t: np.ndarray, default) -> np.ndarray:
        """`desired_force` at every time of `t` → (len(t), m)."""
        default = np.asarray(default, float)
        if not self.segments or self.segments[0].f0 is None:
            return np.tile(default, (len(t), 1))
        out = np.zeros((len(t), len(default)))
        for s, on, tau in self._segment_taus(t):
            out[on] = self.segments[-1].f1 if s is None else task_path.force_series(s, tau)
        return out

    @property
    def path_length(self) -> float:
        if self.joint_path is not None:
            return self.joint_path.duration
        return sum(s.duration for s in self.segments)

    def plant_overrides(self) -> dict:
        """The vdcgen.plant.params override dict of this scenario."""
        ov = {k: v for k, v in self.plant.items()}
        contact = dict(self.contact)
        plane = self.plane
        contact["point"] = None if plane is None else plane.point.tolist()
        if plane is not None:
            contact["normal"] = plane.normal.tolist()
        ov["contact"] = contact
        sensors = dict(ov.get("sensors", {}))
        sensors["seed"] = self.seed
        if not self.noise:
            sensors["pressure_noise"] = 0.0
        ov["sensors"] = sensors
        return ov


def _task_vector(n: Node, size: int | None = None) -> np.ndarray:
    """A task vector: 1 to MAX_TASK numbers, `size` of them once the start has set it."""
    if size is None and isinstance(n.value, list) and not 1 <= len(n.value) <= MAX_TASK:
        raise n.error(f"has {len(n.value)} entries", f"1 to {MAX_TASK} numbers, one per task axis")
    return np.array(n.vector(size, unit="m or rad"))


def build_segments(start, steps, axes=None, f_d=None) -> tuple:
    """The path's segments from `start` (vdcgen.sim.path); with a force path (any step with an
    `f_d`), Gf_d from `f_d` (the spec's, default zeros) along it."""
    segs, pos, t = [], np.asarray(start, float), 0.0
    forced = any(len(st) > 3 and st[3] is not None for st in steps)
    f = np.asarray(f_d if f_d is not None else np.zeros(len(pos)), float) if forced else None
    for st in steps:
        dur, kind, v = st[:3]
        end = task_path.target(axes, pos, kind, v)
        f1 = None if f is None else (np.asarray(st[3], float) if len(st) > 3 and st[3] is not None else f)
        segs.append(task_path.segment(axes, dur, pos.copy(), end, t, f, f1))
        pos, t, f = end, t + dur, f1
    return tuple(segs)


def _plane(n: Node) -> dict:
    n.mapping(["point", "normal"])
    point, normal = n.get("point").vector(3, unit="m"), n.get("normal").vector(3)
    if sum(v * v for v in normal) < 1e-18:
        raise n.get("normal").error(f"is {shown(list(normal))}", "a non-zero normal")
    return {"point": list(point), "normal": list(normal)}


def _whole(n: Node, lo: int, hi: int, unit: str = "") -> int:
    """A whole number in [lo, hi]."""
    v = n.number(lo=lo, hi=hi, unit=unit)
    if v != int(v):
        raise n.error(f"is {v:g}", f"a whole number from {lo} to {hi}")
    return int(v)


def _text(n: Node, limit: int) -> str:
    v = n.string()
    if len(v) > limit:
        raise n.error(f"{shown(v, 40)} has {len(v)} characters", f"at most {limit}")
    return v


def parse_scenario(text: str, file: str | None = None) -> Scenario:
    data = load_yaml(text, file)
    root = Node(data, "", file, 1).mapping(KEYS)
    head = (_text(root.get("name"), MAX_NAME_CHARS),
            _text(root.get("description"), MAX_DESCRIPTION) if root.has("description") else "")
    start = _task_vector(root.get("start", [2.0, -0.5]))
    repeat = _whole(root.get("repeat", 1), 1, MAX_REPEAT)
    path_node = root.get("path")
    if isinstance(path_node.value, dict):
        return _with_joint_path(root, head, path_node, start, repeat, data, file)
    items = path_node.items()
    if not items:
        raise path_node.error("is empty", "at least one segment")
    if repeat * len(items) > MAX_SEGMENTS:
        raise root.get("repeat").error(f"{repeat} × {len(items)} segments is {repeat * len(items)} segments",
                                       f"at most {MAX_SEGMENTS} segments in all")
    steps, t = [], 0.0
    for _ in range(repeat):
        for it in items:
            it.mapping(["duration", "to", "delta", "f_d"])
            dn = it.get("duration")
            dur = dn.number(positive=True, unit="s")
            if it.has("to") and it.has("delta"):
                raise it.error("has both 'to' and 'delta'", "one of them (or neither, for a hold)")
            kind = "to" if it.has("to") else "delta" if it.has("delta") else "hold"
            v = None if kind == "hold" else _task_vector(it.get(kind), len(start))
            fd = _task_vector(it.get("f_d"), len(start)) if it.has("f_d") else None
            steps.append((dur, kind, v, fd))
            t += dur
            if t > MAX_DURATION:
                raise dn.error(f"the path (× repeat {repeat}) lasts more than {MAX_DURATION:g} s",
                               f"a path of at most {MAX_DURATION:g} s")
    return _scenario(root, head, start, build_segments(start, steps), t, data, file, steps=tuple(steps))


def _with_joint_path(root: Node, head, path_node: Node, start, repeat: int, data, file) -> Scenario:
    """A scenario whose path is `{joints: ...}` (vdcgen.sim.joint_path)."""
    path_node.mapping(["joints"])
    if repeat != 1:
        raise root.get("repeat").error(f"is {repeat} with a joint path", "1 (the joint path's own 'cycles' repeats it)")
    jp = joint_path.parse(path_node.get("joints"), MAX_DURATION)
    return _scenario(root, head, start, (), jp.duration, data, file, joint_path=jp)


def _scenario(root: Node, head, start, segs, t: float, data, file, **path) -> Scenario:
    """The keys besides `path`: the run's length `t` by default 1 s past the path's."""
    duration = root.get("duration", t + 1.0).number(positive=True, unit="s", hi=MAX_DURATION)
    s = root.get("surface", None)
    surface = None if s.value is None else s.number(unit="m")
    plane = _plane(root.get("plane")) if root.has("plane") and root.get("plane").value is not None else None
    if plane is not None and surface is not None:
        raise root.get("plane").error("is given together with 'surface'", "either surface (horizontal) or plane")
    cn = root.get("contact", {}).mapping(CONTACT_KEYS)
    contact = {}
    for k, v in cn.entries():
        contact[k] = v.number(nonnegative=k in ("mu", "damping"), positive=k not in ("mu", "damping"))
    force = root.get("force", "spec").string(("spec",) + Contact.FORCES)
    noise = root.get("noise", True).boolean()
    seed = _whole(root.get("seed", 0), 0, 2 ** 32 - 1)
    plant = root.get("plant", {}).mapping().value
    if "contact" in plant:
        raise root.get("plant").get("contact").error("'contact' is set by the scenario",
                                                     "the scenario keys 'surface'/'contact'")
    sensors = plant.get("sensors")
    for bad in ("seed", "pressure_noise"):
        if isinstance(sensors, dict) and bad in sensors:
            raise root.get("plant").get("sensors").get(bad).error(
                f"'{bad}' is set by the scenario", "the scenario key " + ("'seed'" if bad == "seed" else "'noise'"))
    spec_ov = root.get("spec_overrides", {}).mapping().value
    substep = root.get("substep", 2.5e-4).number(positive=True, unit="s", lo=MIN_SUBSTEP, hi=1e-3)
    integrator = root.get("integrator", "rk4").string(INTEGRATORS)
    window = root.get("force_window_delay", 0.5).number(nonnegative=True, unit="s")
    delay = _whole(root.get("delay", 1), 0, 10, "samples")
    faults = injection.parse_sensor_faults(root.get("sensor_faults"), duration) if root.has("sensor_faults") else ()
    retunes = injection.parse_retunes(root.get("retune"), duration) if root.has("retune") else ()
    return Scenario(*head, tuple(start), duration, segs, surface, contact, force,
                    noise, seed, _plain(plant), _plain(spec_ov), substep, window, delay, file,
                    lines=key_lines(data), plane_spec=plane,
                    sensor_faults=faults, retunes=retunes, integrator=integrator, **path)


def _plain(v):
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_plain(x) for x in v]
    if isinstance(v, str):
        try:
            return float(v) if any(c.isdigit() for c in v) and v.strip()[0] in "+-.0123456789" else v
        except ValueError:
            return v
    return v


def scenario_dirs(spec=None) -> list[Path]:
    """Where scenarios are looked for: specs/scenarios/<spec file stem>/ first (if `spec` is given
    and it exists), then specs/scenarios/."""
    dirs = []
    if spec is not None:
        own = SCENARIO_DIR / Path(spec).stem
        if own.is_dir():
            dirs.append(own)
    return dirs + [SCENARIO_DIR]


def list_scenarios(spec=None) -> list[str]:
    """The scenario names for `spec`: its own directory's if it has one, else the shared ones
    (the top level only: not the sets one folder down, such as faults/)."""
    return sorted(p.stem for p in scenario_dirs(spec)[0].glob("*.yaml"))


def scenario_names(dirs) -> list[str]:
    """Every name a scenario is found by in `dirs`: `<name>` and `<set>/<name>`."""
    return sorted({q.stem for d in dirs for q in d.glob("*.yaml")} |
                  {f"{q.parent.name}/{q.stem}" for d in dirs for q in d.glob("*/*.yaml")
                   if not _is_spec_folder(q.parent)})


def scenario_menu(dirs) -> str:
    """The names of `dirs` for an error: each set as `<set>/<name>` with how many it holds, then every
    top-level name (the sets first: a long menu is cut at the error's length, the sets must show)."""
    names = sorted({q.stem for d in dirs for q in d.glob("*.yaml")})
    sets: dict[str, int] = {}
    for n in scenario_names(dirs):
        if "/" in n:
            sets[n.split("/")[0]] = sets.get(n.split("/")[0], 0) + 1
    return ", ".join([f"{s}/<name> ({k} in {s}/)" for s, k in sorted(sets.items())] + names)


def _is_spec_folder(d: Path) -> bool:
    return (SCENARIO_DIR.parent / f"{d.name}.yaml").is_file() and d.parent == SCENARIO_DIR


_NAME = re.compile(r"[A-Za-z0-9_-]+(/[A-Za-z0-9_-]+)?")


def named_file(name: str, spec=None) -> Path | None:
    """The file of the scenario named `name` (`<name>` or `<set>/<name>`) for `spec`, or None;
    a name with anything but letters, digits, '-', '_' and one '/' (such as '..') is none."""
    if not _NAME.fullmatch(name):
        return None
    found = [d / f"{name}.yaml" for d in scenario_dirs(spec) if (d / f"{name}.yaml").is_file()]
    return found[0] if found else None


def load_scenario(name_or_path, spec=None) -> Scenario:
    """A scenario by name (specs/scenarios/<spec>/<name>.yaml, then specs/scenarios/<name>.yaml;
    `<set>/<name>` one folder down) or by path."""
    p = Path(name_or_path)
    if not p.suffix:
        found = named_file(str(name_or_path), spec)
        if found is None:
            dirs = scenario_dirs(spec)
            raise SpecError(str(dirs[0] / f"{name_or_path}.yaml"), "<file>", f"no scenario named "
                            f"{shown(str(name_or_path))}", "one of: " + scenario_menu(dirs),
                            hint=did_you_mean(str(name_or_path), scenario_names(dirs)))
        p = found
    text, _ = read_text(p, "a scenario YAML file")
    return parse_scenario(text, str(p))
