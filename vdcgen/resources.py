"""Where the shipped specs, named scenarios and design studies are: the package's `_specs`
folder, which in the repository links to specs/ and in a wheel is package data.

A scenario set is a folder of scenarios one level down, such as FAULT_SCENARIOS_DIR: its files
are named `<set>/<name>` (`vdcgen simulate --scenario faults/glitch-force`, a sweep's base
scenario; vdcgen.sim.scenario.named_file) and are package data like the top-level ones.

A command's SPEC (and `vdcgen sweep`'s SWEEP) is a path or a shipped file's name: `shipped_file`
is the one rule, `vdcgen list` (vdcgen.catalog) shows the names."""
from __future__ import annotations

from pathlib import Path

SPECS_DIR = Path(__file__).resolve().parent / "_specs"
SCENARIOS_DIR = SPECS_DIR / "scenarios"
FAULT_SCENARIOS_DIR = SCENARIOS_DIR / "faults"   # issue 20's fault injection set (docs/simulation.md)
SWEEPS_DIR = SPECS_DIR / "sweeps"            # vdcgen sweep's shipped studies (docs/sweep.md)
SUFFIX = ".yaml"


def shipped_names(folder: Path = SPECS_DIR) -> list[str]:
    """The names of the files `folder` ships: the stems of its *.yaml (not those further down)."""
    return sorted(p.stem for p in folder.glob(f"*{SUFFIX}"))


def shipped_file(arg, folder: Path = SPECS_DIR, kind: str = "spec") -> Path:
    """The file a command's argument names: an existing path wins; else a bare name (no '/', the
    '.yaml' optional) of a file `folder` ships; else a SpecError (exit 2): the argument, "no such
    file and no shipped <kind> of that name", and the shipped names."""
    path = Path(arg)
    try:
        if path.exists():
            return path
    except OSError:                  # a name too long for the file system is no file
        pass
    text = str(arg)
    name = text[:-len(SUFFIX)] if text.endswith(SUFFIX) else text
    names = shipped_names(folder)
    if "/" not in text and name in names:
        return folder / f"{name}{SUFFIX}"
    from .errors import SpecError
    from .spec.reader import did_you_mean
    if "/" in text:                  # a path, not a name: it names no file
        raise SpecError(text, "<file>", "file not found", f"a path to a YAML file, or a shipped {kind}'s name: "
                        + ", ".join(names))
    raise SpecError(text, "<file>", f"no such file and no shipped {kind} of that name",
                    f"a path to a YAML file, or a shipped {kind}'s name: " + ", ".join(names),
                    hint=did_you_mean(name, names))


def spec_file(arg) -> Path:
    """A SPEC argument (a path, or a shipped spec's name such as `hydraulic_2dof`): shipped_file."""
    return shipped_file(arg, SPECS_DIR, "spec")
