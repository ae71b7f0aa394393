"""Where the shipped specs, named scenarios and design studies are: the package's `_specs`
folder, which in the repository links to specs/ and in a wheel is package data."""
from __future__ import annotations

from pathlib import Path

SPECS_DIR = Path(__file__).resolve().parent / "_specs"
SCENARIOS_DIR = SPECS_DIR / "scenarios"
SWEEPS_DIR = SPECS_DIR / "sweeps"            # vdcgen sweep's shipped studies (docs/sweep.md)
