"""Where the shipped specs, named scenarios and design studies are: the package's `_specs`
folder, which in the repository links to specs/ and in a wheel is package data.

A scenario set is a folder of scenarios one level down, such as FAULT_SCENARIOS_DIR: its files
are named `<set>/<name>` (`vdcgen simulate --scenario faults/glitch-force`, a sweep's base
scenario; vdcgen.sim.scenario.named_file) and are package data like the top-level ones."""
from __future__ import annotations

from pathlib import Path

SPECS_DIR = Path(__file__).resolve().parent / "_specs"
SCENARIOS_DIR = SPECS_DIR / "scenarios"
FAULT_SCENARIOS_DIR = SCENARIOS_DIR / "faults"   # issue 20's fault injection set (docs/simulation.md)
SWEEPS_DIR = SPECS_DIR / "sweeps"            # vdcgen sweep's shipped studies (docs/sweep.md)
