"""Which vdcgen a process runs: its version and a hash of its sources.

A sweep's workers must compute what a plain `vdcgen simulate` on the client computes, so they must
run the same code: `vdcgen sweep --scheduler` compares `identity()` on every worker with its own,
and the results record it. The version string alone does not say that (it stays 0.1.0 while
the code changes); the hash of every `.py` file of the package does. Standard library only, so
that a worker without vdcgen's dependencies still answers with the import that fails.
"""
from __future__ import annotations

import importlib
import sys

from ..source_hash import PACKAGE, sources_sha256


def identity(check_imports: bool = False) -> dict:
    """{"version", "sources_sha256", "path", "python"}; with `check_imports`, the modules a point
    runs are imported first (an ImportError says what the worker lacks)."""
    from .. import __version__
    if check_imports:
        importlib.import_module("vdcgen.sweep.run")
    return {"version": __version__, "sources_sha256": sources_sha256(), "path": str(PACKAGE),
            "python": sys.version.split()[0]}


def describe(ident: dict) -> str:
    """'vdcgen 0.1.0 (sources 1a2b3c4d5e6f) at /path'."""
    return f"vdcgen {ident['version']} (sources {ident['sources_sha256'][:12]}) at {ident['path']}"
