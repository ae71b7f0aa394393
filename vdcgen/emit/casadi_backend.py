"""CasADi backend: serialized Functions that casadi.Function.load reads back."""
from __future__ import annotations

from pathlib import Path

from .function_set import EmittedFunction


def write_casadi(directory: Path, functions: list[EmittedFunction]) -> list[str]:
    names = []
    for e in functions:
        fname = f"{e.function.name()}.casadi"
        e.function.save(str(directory / fname))
        names.append(fname)
    return names
