"""A hash of vdcgen's own sources: the version string stays 0.1.0 while the code changes.

Used where a result must be tied to the code that made it: a sweep's workers (vdcgen.sweep.identity)
and the cached generated output of `simulate` (vdcgen.emit.cache). Standard library only.
"""
from __future__ import annotations

import functools
import hashlib
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


@functools.cache
def sources_sha256() -> str:
    """sha256 over the package's .py files and the emitted code's templates (vdcgen/emit/templates/,
    the text vdcgen.emit.render fills in): their paths (relative) and their bytes."""
    h = hashlib.sha256()
    for p in sorted([*PACKAGE.rglob("*.py"), *(PACKAGE / "emit" / "templates").glob("*.in")]):
        rel = p.relative_to(PACKAGE).as_posix().encode()
        data = p.read_bytes()
        h.update(b"%d:%s%d:" % (len(rel), rel, len(data)) + data)
    return h.hexdigest()
