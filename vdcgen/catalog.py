"""What ships with vdcgen, by name (`vdcgen list`), read from the package's folder
(vdcgen.resources): the specs (specs/*.yaml), the named scenarios (the shared ones in
specs/scenarios/, a spec's own in specs/scenarios/<spec>/, the sets one folder down such as
faults/, named `<set>/<name>`) and the design studies (specs/sweeps/).

A spec is described by the first sentence of its leading comment and by what its file says
(moving joints, actuator types, task axes). A scenario is listed for the shipped specs that find
it by its name (vdcgen.sim.scenario.named_file: the spec's own folder first, then the shared one)
and whose task has as many axes as its `start` (the first check of simulate's preflight,
vdcgen.sim.preflight.bind); the rest of that preflight (the start pose, the actuators' limits) is
not run here. Every file is parsed as its command parses it: a broken one is a SpecError (exit 2)."""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from .guards import read_text
from .resources import SCENARIOS_DIR, SPECS_DIR, SUFFIX, SWEEPS_DIR, shipped_names
from .spec import load_spec
from .spec.yaml_loader import load_yaml

SENTENCE = re.compile(r"(.*?[.!?])(\s|$)")


@dataclass(frozen=True)
class Entry:
    name: str                   # what a command takes
    file: str                   # relative to SPECS_DIR
    description: str
    group: str = ""             # a scenario's folder: "shared", "<spec>" (its own) or "<set>/"
    facts: str = ""             # a spec's joints, actuators and task
    specs: tuple = field(default=())   # a scenario's: the shipped specs it is for

    def data(self) -> dict:
        d = {"name": self.name, "file": self.file, "description": self.description}
        if self.facts:
            d["facts"] = self.facts
        if self.group:
            d |= {"group": self.group, "for": list(self.specs)}
        return d


def first_sentence(text: str) -> str:
    """The first sentence of the comment lines that open a YAML file ('' without any)."""
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    words = " ".join(" ".join(lines).split())
    m = SENTENCE.match(words)
    return m.group(1) if m else words


def _spec_entry(path: Path):
    spec = load_spec(path)
    moving = [j for j in spec.joints if j.type != "fixed"]
    kinds = sorted({a.type.replace("_", " ") for a in spec.actuators})
    axes = tuple(spec.contact.axes) if spec.contact else ()
    task = f"{len(axes)}-D task {', '.join(axes)}" if axes else "no task"
    passive = sum(spec.actuator_of(j.name) is None for j in moving)
    joints = f"{len(moving) - passive} joints" + (f" + {passive} passive" if passive else "")
    facts = f"{joints}, {' + '.join(kinds) or 'no'} actuators, {task}"
    return Entry(path.stem, path.name, first_sentence(read_text(path, "a YAML spec")[0]), facts=facts), axes


def shipped_specs() -> tuple[list[Entry], dict[str, tuple]]:
    """The shipped specs, and each one's task axes by name."""
    pairs = [_spec_entry(SPECS_DIR / f"{n}{SUFFIX}") for n in shipped_names(SPECS_DIR)]
    return [e for e, _ in pairs], {e.name: axes for e, axes in pairs}


def scenario_files() -> list[tuple[str, str, Path]]:
    """(group, name, file) of every named scenario: the shared ones, then each folder one down
    (a spec's own, named `<name>`; a set, named `<set>/<name>`)."""
    spec_names = set(shipped_names(SPECS_DIR))
    out = [("shared", p.stem, p) for p in _by_name(SCENARIOS_DIR)]
    for d in sorted(p for p in SCENARIOS_DIR.iterdir() if p.is_dir()):
        own = d.name in spec_names
        out += [(d.name if own else f"{d.name}/", p.stem if own else f"{d.name}/{p.stem}", p)
                for p in _by_name(d)]
    return out


def _by_name(folder: Path) -> list[Path]:
    return sorted(folder.glob(f"*{SUFFIX}"), key=lambda p: p.stem)


def shipped_scenarios(task_axes: dict[str, tuple]) -> list[Entry]:
    """Every named scenario with the shipped specs it is for (the module docstring)."""
    from .sim.scenario import load_scenario, named_file
    out = []
    for group, name, path in scenario_files():
        scenario = load_scenario(path)
        found = [s for s, axes in task_axes.items() if len(scenario.start) == len(axes)
                 and named_file(name, SPECS_DIR / f"{s}{SUFFIX}") == path]
        out.append(Entry(name, str(path.relative_to(SPECS_DIR)), scenario.description, group, specs=tuple(found)))
    return out


def shipped_studies() -> list[Entry]:
    """The design studies of specs/sweeps/ and their `description`."""
    out = []
    for name in shipped_names(SWEEPS_DIR):
        path = SWEEPS_DIR / f"{name}{SUFFIX}"
        data = load_yaml(read_text(path, "a sweep YAML file")[0], str(path))
        desc = data.get("description", "") if isinstance(data, dict) else ""
        out.append(Entry(name, str(path.relative_to(SPECS_DIR)), " ".join(str(desc).split())))
    return out


def catalog() -> dict:
    """Everything `vdcgen list` shows, as JSON data."""
    specs, axes = shipped_specs()
    return {"folder": str(SPECS_DIR), "specs": [e.data() for e in specs],
            "scenarios": [e.data() for e in shipped_scenarios(axes)],
            "studies": [e.data() for e in shipped_studies()]}
