"""The sweep file (SWEEP.yaml): a study over scenario variants (docs/sweep.md).

    description: free text
    scenario: impedance-2            # a scenario name (the spec's own, then the shared ones), a path
                                     # (relative to this file), or a list
    grid:                            # the cartesian product of the lists
      contact.k: [2.0e+4, 1.0e+5, 3.0e+5]
      spec_overrides.contact.force_filter: [2.0, 5.0]
    samples: 200                     # with `random`: this many draws, each combined with the whole grid
    seed: 0                          # of the draws
    random:
      plant.scale.payload_mass: {uniform: [0.7, 1.3]}
      plant.scale.friction: {log-uniform: [0.5, 2.0]}
      plant.hydraulics.leakage: {normal: [1.0e-13, 1.0e-14]}    # mean, standard deviation
    metrics: [max_force_deviation_N, max_x_error_m, loop_spectral_radius]   # plotted against the keys
    analysis: true                   # the closed-loop analysis of every point that has one

A key addresses a scenario field: a top-level one (`delay`, `noise`, `seed`, `surface`, `plane`,
`force`, `duration`, ...), `contact.<k|n|damping|mu|slip_velocity>`, `plane.<point|normal>`, or a
path into `plant.…` or `spec_overrides.…`. The file is read by the spec's YAML loader, within the
same input limits; mistakes are SpecErrors at the file's line and key path (exit 2).

A sweep file is named by its path, or by its name for a shipped study: `stiffness-filter` is
specs/sweeps/stiffness-filter.yaml of the installed package, unless a file of that name is there
(vdcgen.resources.shipped_file, the rule of a SPEC argument too).
"""
from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import SpecError, shown
from ..guards import read_text
from ..resources import SWEEPS_DIR, shipped_file
from ..sim import scenario as scenario_format
from ..sim.overrides import plain
from ..sim.summary import METRICS as SUMMARY_METRICS
from ..spec.reader import Node, did_you_mean, key_lines, line_at
from ..spec.yaml_loader import load_yaml

MAX_POINTS = 100_000
KEYS = ["description", "scenario", "grid", "samples", "seed", "random", "metrics", "analysis"]
DISTRIBUTIONS = ("uniform", "log-uniform", "normal")
LOOP_METRICS = ("loop_stable", "loop_spectral_radius", "loop_worst_mode_hz", "loop_least_damped_mode_hz",
                "loop_least_damped_mode_damping")      # vdcgen.sweep.run.closed_loop
METRICS = SUMMARY_METRICS + LOOP_METRICS
DEFAULT_METRICS = ("max_force_deviation_N", "max_x_error_m", "loop_spectral_radius")
SETTABLE = [k for k in scenario_format.KEYS if k not in ("name", "description")]
NESTED = ("plant", "spec_overrides")          # keys that take a path below them
FIELDS = {"contact": scenario_format.CONTACT_KEYS, "plane": ["point", "normal"]}   # keys with fixed fields
_KEY = re.compile(r"[A-Za-z_][\w-]*(\.[A-Za-z_][\w-]*)*")


@dataclass(frozen=True)
class Axis:
    """One swept key: its grid values, or its distribution."""
    key: str
    where: str                   # "grid" or "random"
    line: int | None
    values: tuple = ()           # grid: the values (plain YAML data)
    value_lines: tuple = ()
    distribution: str = ""       # random: uniform | log-uniform | normal
    params: tuple = ()           # (low, high) or (mean, standard deviation)


@dataclass(frozen=True)
class BaseScenario:
    label: str                   # as written in the sweep file
    path: Path
    line: int | None


@dataclass(frozen=True)
class Sweep:
    file: str
    sha256: str
    description: str
    scenarios: tuple[BaseScenario, ...]
    grid: tuple[Axis, ...]
    random: tuple[Axis, ...]
    samples: int                 # 0: no random part
    seed: int
    metrics: tuple[str, ...]
    analysis: bool
    lines: dict

    @property
    def axes(self) -> tuple[Axis, ...]:
        return self.random + self.grid

    @property
    def size(self) -> int:
        return len(self.scenarios) * max(self.samples, 1) * math.prod(len(a.values) for a in self.grid)

    def error(self, path: str, problem: str, expected: str | None = None, hint: str | None = None) -> SpecError:
        return SpecError(self.file, path, problem, expected, line_at(self.lines, path), hint)


def load_sweep(path, spec=None) -> Sweep:
    """The sweep file at `path` (or the shipped study of that name); scenario names are looked up
    for `spec` (the spec's path: its own scenarios first, as `vdcgen simulate` does)."""
    path = shipped_file(path, SWEEPS_DIR, "study")
    text, raw = read_text(path, "a sweep YAML file")
    return parse_sweep(text, str(path), hashlib.sha256(raw).hexdigest(), spec)


def parse_sweep(text: str, file: str, sha256: str = "", spec=None) -> Sweep:
    data = load_yaml(text, file)
    root = Node(data, "", file, 1).mapping(KEYS)
    desc = root.get("description", "").value if root.has("description") else ""
    if not isinstance(desc, str):
        raise root.get("description").error(f"is {shown(desc)}", "free text")
    scenarios = _scenarios(root.get("scenario"), Path(file).parent, spec)
    grid = tuple(_grid_axis(k, n) for k, n in root.get("grid", {}).entries())
    random = tuple(_random_axis(k, n) for k, n in root.get("random", {}).entries())
    samples, seed = _samples(root, bool(random))
    _check_keys(root, grid + random)
    metrics = tuple(_metric(n) for n in root.get("metrics", list(DEFAULT_METRICS)).items())
    analysis = root.get("analysis", True).boolean()
    sweep = Sweep(file, sha256, desc, scenarios, grid, random, samples, seed, metrics, analysis, key_lines(data))
    if sweep.size > MAX_POINTS:
        raise sweep.error("grid" if grid else "samples", f"makes {sweep.size} points", f"at most {MAX_POINTS}")
    return sweep


def _scenarios(node: Node, here: Path, spec=None) -> tuple[BaseScenario, ...]:
    items = node.items() if isinstance(node.value, list) else [node]
    if not items:
        raise node.error("is empty", "a scenario name or path, or a list of them")
    out, seen = [], set()
    for n in items:
        label = n.string()
        path = _scenario_path(n, label, here, spec)
        if path.resolve() in seen:
            raise n.error(f"{shown(label)} is listed twice", "each base scenario once")
        seen.add(path.resolve())
        out.append(BaseScenario(label, path, n.line))
    return tuple(out)


def _scenario_path(n: Node, label: str, here: Path, spec=None) -> Path:
    """A name without a suffix: the spec's own specs/scenarios/<spec>/<name>.yaml, then the shared
    specs/scenarios/<name>.yaml, `<set>/<name>` one folder down (as `vdcgen simulate --scenario`,
    vdcgen.sim.scenario.named_file); else a path relative to the sweep file."""
    if not Path(label).suffix:
        found = scenario_format.named_file(label, spec)
        if found is None:
            dirs = scenario_format.scenario_dirs(spec)
            names = scenario_format.scenario_names(dirs)
            where = " or ".join(str(d.relative_to(scenario_format.SCENARIO_DIR.parent)) + "/" for d in dirs)
            raise n.error(f"no scenario named {shown(label)}" + (f" for {Path(spec).name}" if spec else ""),
                          f"a name in {where} or a path to a scenario file", did_you_mean(label, names))
        return found
    path = Path(label) if Path(label).is_absolute() else here / label
    if not path.is_file():
        raise n.error(f"{path} is not a file", "a scenario YAML file (a path relative to the sweep file)")
    return path


def _grid_axis(key: str, node: Node) -> Axis:
    items = node.items()
    if not items:
        raise node.error("is empty", "a list of at least one value")
    values = tuple(_value(n) for n in items)
    seen = {}
    for i, v in enumerate(values):
        same = repr(float(v)) if isinstance(v, (int, float)) and not isinstance(v, bool) else repr(v)
        if same in seen:
            raise items[i].error(f"repeats {shown(v)} (entry {seen[same]})", "each value once")
        seen[same] = i
    return Axis(key, "grid", node.line, values, tuple(n.line for n in items))


def _value(n: Node):
    """A grid value as plain data; a number written as YAML 1.1 reads it (1e5: a string) is a number."""
    return n.number() if isinstance(n.value, str) and n.is_number() else plain(n.value)


def _random_axis(key: str, node: Node) -> Axis:
    node.mapping(DISTRIBUTIONS)
    if len(node.value) != 1:
        raise node.error(f"has {len(node.value)} keys", "one distribution: " + ", ".join(DISTRIBUTIONS))
    (dist, pn), = node.entries()
    a, b = pn.vector(2)
    if dist == "normal" and not b > 0:
        raise pn.error(f"has the standard deviation {b:g}", "[mean, standard deviation > 0]")
    if dist != "normal" and not a < b:
        raise pn.error(f"is [{a:g}, {b:g}]", "[low, high] with low < high")
    if dist == "log-uniform" and not a > 0:
        raise pn.error(f"is [{a:g}, {b:g}]", "[low, high] with 0 < low < high")
    return Axis(key, "random", node.line, distribution=dist, params=(a, b))


def _samples(root: Node, has_random: bool) -> tuple[int, int]:
    if has_random != root.has("samples"):
        where = "samples" if root.has("samples") else "random"
        raise root.get(where).error("is given without " + ("'random'" if where == "samples" else "'samples'"),
                                    "'samples: N' and 'random: {key: distribution}' together")
    samples = _whole(root.get("samples"), 1, MAX_POINTS) if has_random else 0
    seed = _whole(root.get("seed", 0), 0, 2 ** 32 - 1)
    return samples, seed


def _whole(n: Node, lo: int, hi: int) -> int:
    v = n.number(lo=lo, hi=hi)
    if v != int(v):
        raise n.error(f"is {v:g}", f"a whole number from {lo} to {hi}")
    return int(v)


def _check_keys(root: Node, axes: tuple[Axis, ...]) -> None:
    for a in axes:
        problem = _key_problem(a.key)
        if problem:
            raise SpecError(root.file, f"{a.where}.{a.key}", problem[0], problem[1], a.line, *problem[2:])
    for a in axes:
        for b in axes:
            if a is not b and (a.key == b.key or b.key.startswith(a.key + ".")):
                raise SpecError(root.file, f"{b.where}.{b.key}", f"overlaps {a.where}.{a.key}",
                                "each scenario field swept once, by one key", b.line)


def _key_problem(key) -> tuple | None:
    """(problem, expected[, hint]) of a key that does not address a scenario field, or None."""
    if not (isinstance(key, str) and _KEY.fullmatch(key)):
        return f"{shown(key)} is not a key path", "dotted names such as contact.k"
    parts = key.split(".")
    if parts[0] not in SETTABLE:
        return (f"{shown(parts[0])} is not a scenario field a sweep can set", "one of: " + ", ".join(SETTABLE),
                did_you_mean(parts[0], SETTABLE))
    fields = FIELDS.get(parts[0])
    if fields is not None and len(parts) > 1 and (len(parts) != 2 or parts[1] not in fields):
        return (f"{shown(key)} is not a {parts[0]} field", f"{parts[0]}.<" + "|".join(fields) + ">",
                did_you_mean(".".join(parts[1:]), fields))
    if parts[0] in NESTED and len(parts) < 2:
        return f"sets the whole '{parts[0]}' mapping", f"a key below it, e.g. {parts[0]}.…"
    if parts[0] not in NESTED and fields is None and len(parts) > 1:
        return f"'{parts[0]}' takes one value, not keys below it", f"{parts[0]}: [values]"
    return None


def _metric(n: Node) -> str:
    name = n.string()
    if name not in METRICS:
        raise n.error(f"{shown(name)} is not a number of summary.json or of the closed-loop analysis",
                      "one of: " + ", ".join(METRICS), did_you_mean(name, METRICS))
    return name
