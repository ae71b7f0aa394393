"""Fixtures for the C harness tests: a private build cache and CasADi-generated sources."""
from __future__ import annotations

from pathlib import Path

import casadi as ca
import pytest


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory) -> Path:
    """One build cache for the session (tests never touch ~/.cache)."""
    return tmp_path_factory.mktemp("vdcgen-build-cache")


def generate_c(functions: list[ca.Function], directory: Path, name: str) -> Path:
    """Generate `name`.c with CasADi's code generator (header too) into `directory`."""
    directory.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": True})
    for f in functions:
        cg.add(f)
    return Path(cg.generate(str(directory) + "/"))
