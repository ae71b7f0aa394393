"""Simulation scenarios: YAML files in specs/scenarios/ (the paper's experiments, reference-rig.md).

Format (SI units; every key but `name` and `path` optional):

    name: collision-1s
    description: free text
    start: [2.0, -0.5]          # tool point (X, Y) in {B} at t = 0, elbow up; the plant starts at rest there
    duration: 3.0               # simulated time [s]; default: the path's length + 1 s
    path:                       # quintic (rest-to-rest) segments of the desired tool point χ_d
      - {duration: 1.0, to: [2.0, -1.0]}      # absolute target, or
      - {duration: 3.0, delta: [0.5, 0.0]}    # a displacement, or
      - {duration: 1.0}                       # a hold
    repeat: 1                   # the path is driven this many times in a row (soak)
    surface: -0.75              # Y of the horizontal surface [m]; null: free space
    contact: {k: 3.0e5, n: 1.0, damping: 1.5, mu: 0.3, slip_velocity: 1.0e-3}
    force: spec                 # spec | measured | estimated: how the controller gets Gf
    noise: true                 # pressure-transmitter noise (encoder quantisation is always on)
    seed: 0                     # noise seed
    plant: {payload_mass: 475}  # plant overrides, vdcgen.plant.params format (not contact/sensors)
    spec_overrides: {}          # nested mapping merged into the controller spec (e.g. gains)
    substep: 2.5e-4             # plant integration step [s]
    force_window_delay: 0.5     # (P-40) deviation is measured from this long after first contact
    delay: 1                    # computation delay [samples]: u computed from the samples at t_k
                                # acts from t_{k+delay} (the real controller's one-sample latency)

Errors are vdcgen.errors.SpecError with file, key path, problem, expectation and line. Besides the
input limits of vdcgen.guards (shared with specs and URDFs), a scenario is bounded in what it asks
the simulator to do: `repeat` <= MAX_REPEAT, at most MAX_SEGMENTS path segments in all, a path and
a `duration` of at most MAX_DURATION s, `substep` >= MIN_SUBSTEP s, `name` and `description` of
bounded length; `vdcgen.sim.loop` adds the sample and plant-step budgets, which need the spec's Ts.
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import SpecError, shown
from ..guards import MAX_NAME_CHARS, read_text
from ..resources import SCENARIOS_DIR
from ..spec.reader import Node, key_lines, line_at
from ..spec.yaml_loader import load_yaml

MAX_REPEAT = 1000            # times the path is driven
MAX_SEGMENTS = 10_000        # path segments after `repeat`
MAX_DURATION = 600.0         # s simulated (the time series is kept in memory)
MIN_SUBSTEP = 1e-6           # s, plant integration step
MAX_DESCRIPTION = 1000       # characters

SCENARIO_DIR = SCENARIOS_DIR          # the named scenarios (vdcgen.resources)
KEYS = ["name", "description", "start", "duration", "path", "repeat", "surface", "contact", "force",
        "noise", "seed", "plant", "spec_overrides", "substep", "force_window_delay", "delay"]
CONTACT_KEYS = ["k", "n", "damping", "mu", "slip_velocity"]


@dataclass(frozen=True)
class Segment:
    duration: float
    start: np.ndarray
    end: np.ndarray
    t0: float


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

    def error(self, path: str, problem: str, expected: str | None = None, hint: str | None = None) -> SpecError:
        """A SpecError at `path` of this scenario file (`plant.payload_mass`, `spec_overrides.…`)."""
        return SpecError(self.file, path, problem, expected, line_at(self.lines, path), hint)

    # ------------------------------------------------------------ desired path
    @cached_property
    def _ends(self) -> list[float]:
        return [s.t0 + s.duration for s in self.segments]

    def desired(self, t: float):
        """χ_d, χ̇_d, χ̈_d at time t (quintic rest-to-rest segments, held after the last)."""
        i = bisect.bisect_right(self._ends, t)       # the first segment that ends after t
        if i < len(self.segments):
            s = self.segments[i]
            tau = max(t - s.t0, 0.0) / s.duration
            p = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
            dp = (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4) / s.duration
            ddp = (60 * tau - 180 * tau ** 2 + 120 * tau ** 3) / s.duration ** 2
            d = s.end - s.start
            return s.start + p * d, dp * d, ddp * d
        end = self.segments[-1].end if self.segments else np.asarray(self.start, float)
        return end.copy(), np.zeros(2), np.zeros(2)

    @property
    def path_length(self) -> float:
        return sum(s.duration for s in self.segments)

    def plant_overrides(self) -> dict:
        """The vdcgen.plant.params override dict of this scenario."""
        ov = {k: v for k, v in self.plant.items()}
        contact = dict(self.contact)
        contact["y_surface"] = self.surface
        ov["contact"] = contact
        sensors = dict(ov.get("sensors", {}))
        sensors["seed"] = self.seed
        if not self.noise:
            sensors["pressure_noise"] = 0.0
        ov["sensors"] = sensors
        return ov


def _vec2(n: Node) -> np.ndarray:
    return np.array(n.vector(2, unit="m"))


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
    name = _text(root.get("name"), MAX_NAME_CHARS)
    desc = _text(root.get("description"), MAX_DESCRIPTION) if root.has("description") else ""
    start = _vec2(root.get("start", [2.0, -0.5]))
    repeat = _whole(root.get("repeat", 1), 1, MAX_REPEAT)
    path_node = root.get("path")
    items = path_node.items()
    if not items:
        raise path_node.error("is empty", "at least one segment")
    if repeat * len(items) > MAX_SEGMENTS:
        raise root.get("repeat").error(f"{repeat} × {len(items)} segments is {repeat * len(items)} segments",
                                       f"at most {MAX_SEGMENTS} segments in all")
    segs, pos, t = [], start.copy(), 0.0
    for _ in range(repeat):
        for it in items:
            it.mapping(["duration", "to", "delta"])
            dn = it.get("duration")
            dur = dn.number(positive=True, unit="s")
            if it.has("to") and it.has("delta"):
                raise it.error("has both 'to' and 'delta'", "one of them (or neither, for a hold)")
            if it.has("to"):
                end = _vec2(it.get("to"))
            elif it.has("delta"):
                end = pos + _vec2(it.get("delta"))
            else:
                end = pos.copy()
            segs.append(Segment(dur, pos.copy(), end, t))
            pos, t = end, t + dur
            if t > MAX_DURATION:
                raise dn.error(f"the path (× repeat {repeat}) lasts more than {MAX_DURATION:g} s",
                               f"a path of at most {MAX_DURATION:g} s")
    duration = root.get("duration", t + 1.0).number(positive=True, unit="s", hi=MAX_DURATION)
    s = root.get("surface", None)
    surface = None if s.value is None else s.number(unit="m")
    cn = root.get("contact", {}).mapping(CONTACT_KEYS)
    contact = {}
    for k, v in cn.entries():
        contact[k] = v.number(nonnegative=k in ("mu", "damping"), positive=k not in ("mu", "damping"))
    force = root.get("force", "spec").string(["spec", "measured", "estimated", "estimated_dynamic"])
    noise = root.get("noise", True).boolean()
    seed = _whole(root.get("seed", 0), 0, 2 ** 32 - 1)
    plant = root.get("plant", {}).mapping().value
    for bad in ("contact", "sensors"):
        if bad in plant:
            raise root.get("plant").get(bad).error(f"'{bad}' is set by the scenario",
                                                    "the scenario keys 'surface'/'contact'/'noise'/'seed'")
    spec_ov = root.get("spec_overrides", {}).mapping().value
    substep = root.get("substep", 2.5e-4).number(positive=True, unit="s", lo=MIN_SUBSTEP, hi=1e-3)
    window = root.get("force_window_delay", 0.5).number(nonnegative=True, unit="s")
    delay = _whole(root.get("delay", 1), 0, 10, "samples")
    return Scenario(name, desc, tuple(start), duration, tuple(segs), surface, contact, force,
                    noise, seed, _plain(plant), _plain(spec_ov), substep, window, delay, file,
                    lines=key_lines(data))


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


def list_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(name_or_path) -> Scenario:
    """A scenario by name (specs/scenarios/<name>.yaml) or by path."""
    p = Path(name_or_path)
    if not p.suffix:
        cand = SCENARIO_DIR / f"{name_or_path}.yaml"
        if not cand.exists():
            raise SpecError(str(cand), "<file>", f"no scenario named '{name_or_path}'",
                            "one of: " + ", ".join(list_scenarios()))
        p = cand
    text, _ = read_text(p, "a scenario YAML file")
    return parse_scenario(text, str(p))
