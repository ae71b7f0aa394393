"""Every cache vdcgen keeps: one root, and each entry checked against its content hash before use.

The root is `$VDCGEN_CACHE`, else ~/.cache/vdcgen; each cache is a directory under it:
`generated/` (vdcgen.emit.cache), `regressor/` (vdcgen.dynamics.rigid_body), `build/`
(vdcgen.harness.build: compiled libraries and executables), `sim-plant/` (vdcgen.plant.compiled)
and `sim-specs/` (vdcgen.sim.preflight); the CLI points matplotlib's MPLCONFIGDIR at
`matplotlib/` when $VDCGEN_CACHE is set (follow_matplotlib). So with $VDCGEN_CACHE set, nothing
is written under HOME.

An entry (a file, or a flat directory of files) has a record beside it, `<entry>.sha256`, that
holds the sha256 of its content (`digest`). A writer writes the record first (`seal`, atomically)
and then renames the entry into place, so a reader that sees an entry sees its record too.
`verified` is the check before use: an entry whose record is missing, that does not match it
(edited, truncated), or that is a symlink is removed with its record and reported in one line on
stderr; the caller then builds it again. A symlink is never followed: it is removed, not its target.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import stat
import sys
from pathlib import Path

from .output_paths import atomic_write

RECORD = ".sha256"


def root() -> Path:
    """`$VDCGEN_CACHE`, else ~/.cache/vdcgen."""
    env = os.environ.get("VDCGEN_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "vdcgen"


def directory(name: str) -> Path:
    """The directory of one cache under the root ('generated', 'regressor', 'build', ...)."""
    return root() / name


def follow_matplotlib() -> None:
    """With $VDCGEN_CACHE set, matplotlib keeps its font cache and config there too (MPLCONFIGDIR,
    unless the user set it), so a command writes nothing under HOME. Called by the CLI."""
    if os.environ.get("VDCGEN_CACHE") and not os.environ.get("MPLCONFIGDIR"):
        os.environ["MPLCONFIGDIR"] = str(directory("matplotlib"))


def record_path(entry: Path) -> Path:
    return Path(entry).with_name(Path(entry).name + RECORD)


def read_bytes(path: Path) -> bytes:
    """The bytes of a regular file, never through a symlink (OSError otherwise)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            raise OSError(f"{path}: not a regular file")
        return f.read()


def digest(entry: Path) -> str | None:
    """sha256 of a file's bytes, or of a flat directory's (name, file sha256) pairs; None for
    anything else (a symlink, a device, a directory holding more than regular files)."""
    entry = Path(entry)
    try:
        mode = os.lstat(entry).st_mode
        if stat.S_ISREG(mode):
            return hashlib.sha256(read_bytes(entry)).hexdigest()
        if not stat.S_ISDIR(mode):
            return None
        h = hashlib.sha256()
        for name in sorted(os.listdir(entry)):
            if not stat.S_ISREG(os.lstat(entry / name).st_mode):
                return None
            h.update(name.encode() + b"\0" + hashlib.sha256(read_bytes(entry / name)).hexdigest().encode() + b"\0")
        return h.hexdigest()
    except OSError:
        return None


def seal(entry: Path, sha256: str) -> None:
    """Record `sha256` as the content hash of `entry` (before `entry` is renamed into place)."""
    atomic_write(record_path(entry), sha256 + "\n", "a cache record")


def discard(entry: Path) -> None:
    """Remove a cache entry and its record; a symlink is unlinked, its target left alone."""
    for p in (record_path(entry), Path(entry)):      # the record first: an entry is never left recorded but gone
        try:
            if stat.S_ISDIR(os.lstat(p).st_mode):
                shutil.rmtree(p, ignore_errors=True)
            else:
                p.unlink()
        except OSError:
            pass


def warning(msg: str) -> None:
    print(f"warning: {msg}", file=sys.stderr)


def verified(entry: Path, what: str, warn=warning) -> bool:
    """True when `entry` is there and matches its recorded content hash. A missing entry is a
    miss (False, silently); a bad one is discarded and reported in one line (False)."""
    entry = Path(entry)
    if not os.path.lexists(entry):
        return False
    reason = None
    if os.path.islink(entry):
        reason = "is a symlink"
    else:
        try:
            recorded = read_bytes(record_path(entry)).decode("ascii").strip()
        except (OSError, UnicodeDecodeError):
            recorded = None
        actual = digest(entry)
        if recorded is None:
            reason = "has no content hash recorded"
        elif actual is None:
            reason = "holds something other than regular files"
        elif actual != recorded:
            reason = "does not match its recorded content hash (edited or truncated)"
    if reason is None:
        return True
    discard(entry)
    warn(f"cached {what} {entry} {reason}; discarded, building it again")
    return False
