"""The generated output kept by content, so a repeated `vdcgen simulate` copies it instead of
deriving it again (symbolic model and CasADi codegen, about 2 s for the rig).

The key covers everything the output is a function of: the spec (every parsed field, its text's
sha256 and its name; not the path it was read from, which the output does not contain), the emit
configuration, vdcgen's version and the hash of its sources (vdcgen.source_hash), and the
versions of Python, numpy, CasADi and sympy (and the target's compiler, when the output states
its footprint). An entry is a directory `<key>/` holding the output
exactly as `write_directory` derived it (manifest.json included); it is written to a temporary
sibling, its content hash recorded (vdcgen.caches), and renamed into place, so a reader never sees
half of one. `lookup` uses an entry only when it matches its recorded hash: an edited, truncated or
incomplete one is discarded with a one-line warning and derived again.
"""
from __future__ import annotations

import dataclasses
import hashlib
import os
import shutil
import sys
import uuid
from pathlib import Path

from .. import caches
from ..errors import VdcgenError

SCHEME = "vdcgen-generated-1"      # bump to invalidate every entry


def default_dir() -> Path:
    """`$VDCGEN_CACHE/generated`, else ~/.cache/vdcgen/generated."""
    return caches.directory("generated")


def key(spec, config) -> str | None:
    """The entry's name for this spec and emit configuration; None for a spec that was not read
    from text (no sha256: nothing to tie the entry to)."""
    if not spec.source_sha256:
        return None
    import casadi
    import numpy

    from .. import __version__
    from ..mathops import sympy_version
    from ..source_hash import sources_sha256
    parts = [SCHEME, __version__, sources_sha256(), sys.version, numpy.__version__, casadi.__version__,
             sympy_version(), repr(config), repr(dataclasses.replace(spec, file=None))]
    if getattr(config, "measures_footprint", False):     # the footprint is its compiler's
        from .footprint import compiler_id
        from .targets import target
        parts.append(compiler_id(target(config.target)))
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:32]


def lookup(root: Path, name: str | None) -> Path | None:
    """The entry's directory, if it is there and matches its recorded content hash."""
    if name is None:
        return None
    d = Path(root) / name
    return d if caches.verified(d, "generated output") and (d / "manifest.json").is_file() else None


def store(root: Path, name: str | None, out: Path) -> None:
    """Keep a copy of the derived output `out` as entry `name` (a concurrent writer may win)."""
    if name is None or lookup(root, name) is not None:
        return
    root = Path(root)
    tmp = root / f".{name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    try:
        root.mkdir(parents=True, exist_ok=True)
        shutil.copytree(out, tmp, symlinks=True)
        sha = caches.digest(tmp)
        if sha is not None:
            caches.seal(root / name, sha)           # the record first: a reader seeing the entry sees it
            os.rename(tmp, root / name)
    except (OSError, VdcgenError):
        pass                            # a cache that cannot be written only costs the next run time
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def copy_into(entry: Path, tmp: Path) -> list[str]:
    """The entry's files into `tmp`; returns their names."""
    names = sorted(p.name for p in entry.iterdir() if p.is_file())
    for n in names:
        shutil.copyfile(entry / n, tmp / n)
    return names
