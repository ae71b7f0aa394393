"""A study's points: every base scenario × every draw × every grid combination, in that order.

A point is a scenario file: the base scenario's YAML tree with the point's values set at their key
paths, named `<base>-<id>`. Its id is a hash of the base scenario's text and the values, so the
same configuration has the same id in any study (resume finds it again). `check` runs what
`vdcgen simulate` checks before it compiles (the scenario on the spec's task axes, the merged
controller spec, the plant overrides, the budgets) and reports a mistake at the sweep file's key and line.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import zlib
from dataclasses import dataclass, field

import numpy as np
import yaml

from ..errors import SpecError, shown
from ..guards import MAX_NAME_CHARS, read_text
from ..sim import preflight
from ..sim.overrides import plain
from ..sim.scenario import load_scenario, parse_scenario
from ..spec import load_spec
from ..spec.yaml_loader import load_yaml
from .spec import Axis, BaseScenario, Sweep

ID_CHARS = 10


@dataclass(frozen=True)
class Point:
    index: int
    id: str
    base: str                          # the base scenario, as the sweep file names it
    values: dict                       # swept key -> value, in the study's key order
    scenario_text: str                 # the point as a scenario file
    origins: dict = field(default_factory=dict, compare=False, repr=False)   # key -> (sweep key path, line, note)

    @property
    def scenario_file(self) -> str:
        return f"scenarios/{self.id}.yaml"


def draws(sweep: Sweep) -> list[dict]:
    """The random part: `samples` dicts {key: value}. Each key has its own stream, seeded by the
    study's seed and the key, so adding a key leaves the other keys' draws as they were."""
    if not sweep.samples:
        return [{}]
    cols = {a.key: _draw(a, sweep.seed, sweep.samples) for a in sweep.random}
    return [{k: float(v[i]) for k, v in cols.items()} for i in range(sweep.samples)]


def _draw(a: Axis, seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng([seed, zlib.crc32(a.key.encode())])
    lo, hi = a.params
    if a.distribution == "uniform":
        return rng.uniform(lo, hi, n)
    if a.distribution == "log-uniform":
        return np.exp(rng.uniform(math.log(lo), math.log(hi), n))
    return rng.normal(lo, hi, n)


def expand(sweep: Sweep) -> list[Point]:
    """Every point of the study, with its scenario text (not yet checked: `check`). The base
    scenarios are loaded first, so that a mistake in one is reported at its own file."""
    combos = list(itertools.product(*(range(len(a.values)) for a in sweep.grid)))
    points = []
    for base in sweep.scenarios:
        load_scenario(base.path)
        text, _ = read_text(base.path, "a scenario YAML file")
        tree, digest = plain(load_yaml(text, str(base.path))), hashlib.sha256(text.encode()).hexdigest()
        for s, drawn in enumerate(draws(sweep)):
            for combo in combos:
                values, origins = dict(drawn), {a.key: (f"random.{a.key}", a.line, f"sample {s} = {drawn[a.key]:.6g}: ")
                                                for a in sweep.random}
                for a, i in zip(sweep.grid, combo):
                    values[a.key] = a.values[i]
                    origins[a.key] = (f"grid.{a.key}[{i}]", a.value_lines[i], "")
                points.append(_point(len(points), base, tree, digest, values, origins, sweep))
    return points


def _point(index, base: BaseScenario, tree: dict, digest: str, values: dict, origins: dict, sweep: Sweep) -> Point:
    doc = {"base": base.label, "scenario": digest, "values": values}
    pid = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:ID_CHARS]
    data = copy.deepcopy(tree)
    for key, value in values.items():
        _set(data, key, copy.deepcopy(value), origins[key], sweep)
    data["name"] = f"{str(data.get('name', 'point'))[:MAX_NAME_CHARS - ID_CHARS - 1]}-{pid}"
    head = (f"# point {index} of the sweep {sweep.file} (vdcgen sweep): {base.label} with "
            + (", ".join(f"{k} = {json.dumps(v)}" for k, v in values.items()) or "nothing changed") + "\n")
    text = head + yaml.safe_dump(data, sort_keys=False, allow_unicode=True, default_flow_style=None, width=100)
    return Point(index, pid, base.label, values, text, origins)


def _set(data: dict, key: str, value, origin: tuple, sweep: Sweep) -> None:
    """data[a][b][c] = value for key 'a.b.c', making the mappings on the way."""
    *parents, last = key.split(".")
    node = data
    for i, part in enumerate(parents):
        child = node.setdefault(part, {})
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            where, line, _ = origin
            raise SpecError(sweep.file, where, f"the base scenario's {'.'.join(parents[:i + 1])} is "
                            f"{shown(child)}, not a mapping", "a key path through mappings", line)
        node = child
    node[last] = value


def check(points: list[Point], spec_path, sweep: Sweep) -> None:
    """What `vdcgen simulate` checks before compiling, for every point; a SpecError at the sweep file."""
    pspec = load_spec(spec_path)
    preflight.check_simulable(pspec)
    merged = {}
    for p in points:
        try:
            sc = preflight.bind(parse_scenario(p.scenario_text, f"{sweep.file} point {p.id}"), pspec)
            key = json.dumps([sc.spec_overrides, sc.force], sort_keys=True)
            if key not in merged:
                merged[key] = preflight.merged_spec(spec_path, sc)
            preflight.plant_params(pspec, sc)
            samples, _ = preflight.run_size(pspec, sc)
            preflight.injections(sc, merged[key][0], samples)
        except SpecError as err:
            raise at_sweep(err, p, sweep) from None


def at_sweep(err: SpecError, p: Point, sweep: Sweep) -> SpecError:
    """A point's error, moved to the sweep key (and value) that caused it."""
    path = err.path or ""
    hits = [k for k in p.values if path == k or path.startswith(k + ".") or path.startswith(k + "[")]
    if hits:
        key = max(hits, key=len)
        where, line, note = p.origins[key]
        return SpecError(sweep.file, where + path[len(key):], note + err.problem, err.expected, line, err.hint)
    near = [k for k in p.values if _shared(k, path)]      # plane.normal swept, the point's plane.point missing
    if near:
        where, line, note = p.origins[max(near, key=lambda k: _shared(k, path))]
        return SpecError(sweep.file, where, f"{note}the point's {path}: {err.problem}", err.expected, line, err.hint)
    base = next(b for b in sweep.scenarios if b.label == p.base)
    values = ", ".join(f"{k} = {shown(v, 40)}" for k, v in p.values.items())
    return SpecError(sweep.file, "scenario", f"{p.base} with {values or 'no change'} (point {p.id}): "
                     f"{path or '<document>'}: {err.problem}", err.expected, base.line, err.hint)


def _shared(key: str, path: str) -> int:
    """How many leading dotted parts `key` and the error's `path` share (plane.normal, plane.point: 1)."""
    n = 0
    for a, b in zip(key.split("."), path.replace("[", ".[").split(".")):
        if a != b:
            break
        n += 1
    return n
